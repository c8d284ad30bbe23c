//! Fuzzes every `#[repr(C)]` message as a receiver meets it: the bytes a
//! rogue publisher put in shared memory, read as the message (every field
//! is an integer or a float, so any bytes are a value), and the postcard
//! record the bridge decodes from the other host (`swarm_msgs::wire`).
//! Every check (`Assignment::validate`, `Pose::is_finite`, the count-bounded
//! accessors of `Sensor`, `Command`, `Proximity` and `Assignment`, and
//! `Sensor::neighbour`) must answer without a panic, and what `validate` accepts must
//! hold what it promises.
//!
//! RUSTC_BOOTSTRAP=1 cargo fuzz run messages -- -max_total_time=60
//!
//! Shared by the fuzz target (`fuzz/fuzz_targets/messages.rs`) and a
//! bounded run in the test suite over the bundled inputs and seeded
//! mutations of them, so the suite keeps the target compiling and its
//! checks true on the stable toolchain.

use swarm_msgs::limits::{MAX_NEIGHBOURS, MAX_PROXIMITY, MAX_ROUTE};
use swarm_msgs::{Assignment, Command, Pose, Proximity, Sensor, SimControl, SimStatus, wire};

/// Types for which every bit pattern is a value.
///
/// # Safety
/// Implement only for `#[repr(C)]` types whose fields are all integers,
/// floats, or arrays and structs of those (no bool, enum, reference,
/// pointer or `char`).
unsafe trait Pod: Copy {}
// SAFETY: each is #[repr(C)] with only u32/u64/f64 fields (arrays of them,
// and Neighbour / ProximityReading / Pose / Proximity, themselves only
// u32/u64/f64 fields).
unsafe impl Pod for Assignment {}
unsafe impl Pod for Command {}
unsafe impl Pod for Pose {}
unsafe impl Pod for Proximity {}
unsafe impl Pod for Sensor {}
unsafe impl Pod for SimControl {}
unsafe impl Pod for SimStatus {}

/// The message the first bytes of `data` make (zeros past its end), as a
/// subscriber's view of a sample would.
fn view<T: Pod>(data: &[u8]) -> T {
    let mut buf = vec![0u8; size_of::<T>()];
    let n = data.len().min(buf.len());
    buf[..n].copy_from_slice(&data[..n]);
    // SAFETY: `buf` holds size_of::<T>() initialised bytes, T: Pod makes
    // any of them a valid T, and read_unaligned needs no alignment.
    unsafe { std::ptr::read_unaligned(buf.as_ptr().cast::<T>()) }
}

fn check_assignment(a: &Assignment) {
    let role = a.role();
    let law = a.law();
    let neighbours = a.neighbours();
    let route = a.route();
    assert!(neighbours.len() <= MAX_NEIGHBOURS);
    assert!(route.len() <= MAX_ROUTE);
    if a.validate().is_ok() {
        assert!(role.is_some() && law.is_some());
        assert_eq!(neighbours.len(), a.neighbour_count as usize);
        assert_eq!(route.len(), a.route_len as usize);
        assert!(a.gain.is_finite() && a.gain >= 0.0);
        assert!(a.max_speed.is_finite() && a.max_speed >= 0.0);
        assert!(a.target.iter().all(|v| v.is_finite()));
        assert!(route.iter().flatten().all(|v| v.is_finite()));
        for n in neighbours {
            assert_ne!(n.robot, a.robot);
            assert!(n.desired_distance.is_finite() && n.desired_distance > 0.0);
        }
    }
}

fn check_pose(p: &Pose) {
    if p.is_finite() {
        assert!(p.x.is_finite() && p.y.is_finite() && p.theta.is_finite());
    }
}

fn check_proximity(p: &Proximity) {
    assert!(p.readings().len() <= MAX_PROXIMITY);
}

fn check_sensor(s: &Sensor) {
    check_pose(&s.own);
    check_proximity(&s.proximity);
    let carried = s.neighbours();
    assert!(carried.len() <= MAX_NEIGHBOURS);
    assert_eq!(
        carried.len(),
        (s.neighbour_count as usize).min(MAX_NEIGHBOURS)
    );
    for p in carried {
        check_pose(p);
        // The lookup an agent makes finds a pose of the robot asked for.
        assert_eq!(s.neighbour(p.robot).map(|q| q.robot), Some(p.robot));
    }
}

fn check_command(c: &Command) {
    let asked = c.neighbours();
    assert!(asked.len() <= MAX_NEIGHBOURS);
    assert_eq!(
        asked.len(),
        (c.neighbour_count as usize).min(MAX_NEIGHBOURS)
    );
    // Asking again for what was asked keeps the list.
    assert_eq!(
        Command::default()
            .with_neighbours(asked.iter().copied())
            .neighbours(),
        asked
    );
}

/// The check every input must pass: a value or an error, never a panic.
pub fn check(data: &[u8]) {
    // Shared memory: the raw layout.
    check_assignment(&view::<Assignment>(data));
    check_pose(&view::<Pose>(data));
    check_proximity(&view::<Proximity>(data));
    check_sensor(&view::<Sensor>(data));
    check_command(&view::<Command>(data));
    let _ = view::<SimControl>(data).command();
    let _ = view::<SimStatus>(data);
    // The bridge: postcard records from the other host.
    if let Ok(a) = wire::decode::<Assignment>(data) {
        check_assignment(&a);
    }
    if let Ok(p) = wire::decode::<Pose>(data) {
        check_pose(&p);
    }
    if let Ok(p) = wire::decode::<Proximity>(data) {
        check_proximity(&p);
    }
    if let Ok(s) = wire::decode::<Sensor>(data) {
        check_sensor(&s);
    }
    if let Ok(c) = wire::decode::<Command>(data) {
        check_command(&c);
    }
    let _ = wire::decode::<u64>(data);
}
