//! A bounded run of the `messages` fuzz target's check (the same code,
//! `fuzz/checks/messages.rs`) over real messages, their postcard records
//! and 50,000 seeded mutations of both: every bit pattern a rogue publisher
//! or the other host can send is judged without a panic.

#[path = "../../fuzz/checks/messages.rs"]
mod checks;
#[path = "../../fuzz/checks/mutate.rs"]
mod mutate;

use swarm_msgs::{Assignment, Command, Pose, wire};

/// The bytes of a `#[repr(C)]` message as a subscriber finds them.
fn bytes_of<T: Copy>(v: &T) -> Vec<u8> {
    // SAFETY: reading size_of::<T>() bytes of a live, initialised T; the
    // messages are #[repr(C)] of integers and floats (no padding is read
    // as anything but bytes).
    unsafe { std::slice::from_raw_parts((v as *const T).cast::<u8>(), size_of::<T>()).to_vec() }
}

#[test]
fn damaged_messages_are_judged_never_a_panic() {
    let mut a = Assignment::idle(3);
    a.epoch = 7;
    a.neighbour_count = 2;
    a.route_len = 1;
    let pose = Pose {
        x: 0.5,
        y: -0.25,
        theta: 1.0,
        ..Pose::default()
    };
    let command = Command::default();
    let mut seeds = vec![
        bytes_of(&a),
        bytes_of(&pose),
        bytes_of(&command),
        wire::encode(&a).unwrap(),
        wire::encode(&pose).unwrap(),
    ];
    seeds.push(vec![0xff; 64]);
    for input in mutate::mutations(&seeds, 50_000, 3) {
        checks::check(&input);
    }
}
