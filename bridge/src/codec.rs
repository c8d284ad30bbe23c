//! What crosses the link, and the checks on what arrives. Payloads are the
//! shared message types encoded with postcard (`swarm_msgs::wire`), which
//! is independent of either host's memory layout; a sensor sample and a
//! motion cross as their valid entries only ([`WireSensor`],
//! [`WireMotion`]). Whatever arrives is checked before it is published into
//! the local iceoryx2 swarm ([`accept`]): the key, the robot (a remote
//! one), size, the robot id against the key, counts within their arrays,
//! finite numbers, a valid assignment. A refused message is dropped and
//! logged with a running count.

use crate::keyspace::Kind;
use crate::shared::Shared;
use serde::{Deserialize, Serialize};
use std::sync::atomic::{AtomicU64, Ordering};
use swarm_msgs::limits::{MAX_MOTION_SAMPLES, MAX_NEIGHBOURS, MAX_PROXIMITY, MAX_ROBOTS};
use swarm_msgs::{
    Assignment, Command, Motion, MotionSample, Pose, Proximity, ProximityReading, Sensor, wire,
};

/// Largest payload accepted from the link, bytes (an encoded sensor
/// sample with 16 neighbours is about 1 KiB, an assignment well under
/// 1 KiB, a motion of 64 samples about 2 KiB).
pub const MAX_PAYLOAD: usize = 4096;

/// One decoded, checked message. Each names its robot but the motion
/// (one for the swarm, sent under each remote robot's key) and the tick
/// (one for the swarm). (A motion makes it 2 KiB; one message is decoded
/// at a time, on the stack, so it is not boxed.)
#[allow(clippy::large_enum_variant)]
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Message {
    Sensor(Sensor),
    /// The sim's tick for a step (the step number).
    Tick(u64),
    Command(Command),
    Assignment(Assignment),
    Held(Assignment),
    Motion(Motion),
}

/// A [`Sensor`] sample as it crosses the link: its valid neighbour poses
/// and proximity readings only (`(dx, dy)` each), so an agent with few
/// neighbours costs few bytes.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct WireSensor {
    pub step: u64,
    pub robot: u32,
    pub own: Pose,
    pub proximity_step: u64,
    pub proximity_robot: u32,
    pub readings: Vec<(f64, f64)>,
    pub neighbours: Vec<Pose>,
}

impl From<&Sensor> for WireSensor {
    fn from(s: &Sensor) -> Self {
        Self {
            step: s.step,
            robot: s.robot,
            own: s.own,
            proximity_step: s.proximity.step,
            proximity_robot: s.proximity.robot,
            readings: (s.proximity.readings().iter())
                .map(|r| (r.dx, r.dy))
                .collect(),
            neighbours: s.neighbours().to_vec(),
        }
    }
}

impl WireSensor {
    /// The sample again; None with more neighbours or readings than a
    /// sample carries.
    pub fn sensor(&self) -> Option<Sensor> {
        if self.neighbours.len() > MAX_NEIGHBOURS || self.readings.len() > MAX_PROXIMITY {
            return None;
        }
        let mut proximity = Proximity {
            step: self.proximity_step,
            robot: self.proximity_robot,
            count: self.readings.len() as u32,
            ..Proximity::default()
        };
        for (slot, &(dx, dy)) in proximity.readings.iter_mut().zip(&self.readings) {
            *slot = ProximityReading { dx, dy };
        }
        let mut sensor = Sensor {
            step: self.step,
            robot: self.robot,
            neighbour_count: self.neighbours.len() as u32,
            own: self.own,
            proximity,
            ..Sensor::default()
        };
        sensor.neighbours[..self.neighbours.len()].copy_from_slice(&self.neighbours);
        Some(sensor)
    }
}

/// A [`Motion`] as it crosses the link: its valid samples only (serde
/// has no array of 64), each `(t, offset, turn)`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct WireMotion {
    pub epoch: u64,
    pub start_s: f64,
    pub pivot: [f64; 2],
    pub flags: u32,
    pub samples: Vec<(f64, [f64; 2], f64)>,
}

impl From<&Motion> for WireMotion {
    fn from(m: &Motion) -> Self {
        Self {
            epoch: m.epoch,
            start_s: m.start_s,
            pivot: m.pivot,
            flags: m.flags,
            samples: m
                .samples()
                .iter()
                .map(|s| (s.t, s.offset, s.turn))
                .collect(),
        }
    }
}

impl WireMotion {
    /// The motion again; None with more samples than a motion carries.
    pub fn motion(&self) -> Option<Motion> {
        if self.samples.len() > MAX_MOTION_SAMPLES {
            return None;
        }
        let samples: Vec<MotionSample> = (self.samples.iter())
            .map(|&(t, offset, turn)| MotionSample { t, offset, turn })
            .collect();
        Some(Motion::new(
            self.epoch,
            self.start_s,
            self.pivot,
            self.flags,
            &samples,
        ))
    }
}

/// Encodes a message for the link. The shared types always encode.
pub fn encode<T: Serialize>(value: &T) -> Vec<u8> {
    wire::encode(value).unwrap_or_default()
}

/// Takes a sample from the other side: its checked message, or None for
/// a key of no service of this bridge pair, this side's own traffic (a
/// kind that travels to the other side), or a refused message. Anything
/// of this pair's keys that is for this side counts as the other side
/// heard.
pub fn accept(shared: &Shared, sample: &zenoh::sample::Sample) -> Option<Message> {
    let key = sample.key_expr().as_str();
    let (robot, kind) = shared.keys.parse(key)?;
    if kind.destination() != shared.side {
        return None;
    }
    if let Some(k) = robot
        && !shared.is_remote(k)
    {
        shared
            .refusals
            .refuse(key, "not a remote robot of this bridge (see --remote)");
        return None;
    }
    shared.heard();
    match decode(kind, robot, &sample.payload().to_bytes()) {
        Ok(msg) => Some(msg),
        Err(why) => {
            shared.refusals.refuse(key, &why);
            None
        }
    }
}

/// Decodes `bytes` as the message `kind` of robot `robot` (None: of the
/// swarm) says it is, and checks it.
pub fn decode(kind: Kind, robot: Option<u32>, bytes: &[u8]) -> Result<Message, String> {
    if bytes.len() > MAX_PAYLOAD {
        return Err(format!(
            "{} bytes, more than the {MAX_PAYLOAD}-byte limit",
            bytes.len()
        ));
    }
    let bad = |e: wire::DecodeError| e.to_string();
    let msg = match kind {
        Kind::Sensor => {
            let w: WireSensor = wire::decode(bytes).map_err(bad)?;
            Message::Sensor(w.sensor().ok_or(format!(
                "a sensor sample of more than {MAX_NEIGHBOURS} neighbours or {MAX_PROXIMITY} proximity readings"
            ))?)
        }
        Kind::Tick => Message::Tick(wire::decode(bytes).map_err(bad)?),
        Kind::Command => Message::Command(wire::decode(bytes).map_err(bad)?),
        Kind::Assignment => Message::Assignment(wire::decode(bytes).map_err(bad)?),
        Kind::Held => Message::Held(wire::decode(bytes).map_err(bad)?),
        Kind::Motion => {
            let w: WireMotion = wire::decode(bytes).map_err(bad)?;
            Message::Motion(w.motion().ok_or("a motion of more than 64 samples")?)
        }
    };
    check(&msg, robot)?;
    Ok(msg)
}

fn check(msg: &Message, robot: Option<u32>) -> Result<(), String> {
    let claims = |r: u32| {
        if Some(r) == robot {
            Ok(())
        } else {
            Err(format!("it claims robot {r}"))
        }
    };
    match msg {
        Message::Sensor(s) => {
            claims(s.robot)?;
            claims(s.own.robot)?;
            if !(s.own.is_finite() && s.neighbours().iter().all(Pose::is_finite)) {
                return Err("a sensor sample with a NaN or infinite pose".into());
            }
            if !(s.proximity.readings().iter()).all(|r| r.dx.is_finite() && r.dy.is_finite()) {
                return Err("a proximity reading with a NaN or infinite number".into());
            }
            if let Some(p) = s
                .neighbours()
                .iter()
                .find(|p| p.robot as usize >= MAX_ROBOTS)
            {
                return Err(format!("a neighbour pose of robot {}", p.robot));
            }
        }
        Message::Tick(_) => {}
        Message::Command(c) => {
            claims(c.robot)?;
            if !(c.v.is_finite() && c.w.is_finite()) {
                return Err("a command with a NaN or infinite speed".into());
            }
            if c.neighbour_count as usize > MAX_NEIGHBOURS {
                return Err(format!(
                    "a command asking for {} neighbours",
                    c.neighbour_count
                ));
            }
            if let Some(r) = c.neighbours().iter().find(|&&r| r as usize >= MAX_ROBOTS) {
                return Err(format!("a command asking for robot {r}"));
            }
        }
        Message::Assignment(a) | Message::Held(a) => {
            claims(a.robot)?;
            a.validate()?;
        }
        Message::Motion(m) => m.validate()?,
    }
    // A swarm-wide message under a robot's key is no key `parse` accepts;
    // this is the other way round.
    if robot.is_none() && !matches!(msg, Message::Tick(_) | Message::Motion(_)) {
        return Err("a robot's message under the swarm's key".into());
    }
    Ok(())
}

/// Counts the messages refused from the link and logs them: the first,
/// then at most one line a second (with the running count), so a peer
/// that sends many refused messages (a stranger's flood, or a host's
/// commands in the moment before its robots' assignments arrive) cannot
/// flood the log.
#[derive(Debug)]
pub struct Refusals {
    count: AtomicU64,
    /// Milliseconds after `since` of the last line logged (0: none yet).
    logged_ms: AtomicU64,
    since: std::time::Instant,
}

impl Default for Refusals {
    fn default() -> Self {
        Self {
            count: AtomicU64::new(0),
            logged_ms: AtomicU64::new(0),
            since: std::time::Instant::now(),
        }
    }
}

/// At most one refusal line in this many milliseconds.
const REFUSAL_LOG_MS: u64 = 1000;

impl Refusals {
    /// Counts a refusal of the message on `key`, and logs why when the
    /// last line is more than a second old.
    pub fn refuse(&self, key: &str, why: &str) {
        let n = self.count.fetch_add(1, Ordering::Relaxed) + 1;
        let now = (self.since.elapsed().as_millis() as u64).max(1);
        let last = self.logged_ms.load(Ordering::Relaxed);
        let due = last == 0 || now.saturating_sub(last) >= REFUSAL_LOG_MS;
        if due
            && self
                .logged_ms
                .compare_exchange(last, now, Ordering::Relaxed, Ordering::Relaxed)
                .is_ok()
        {
            tracing::warn!(
                "bridge: refused {key} from the link: {why} ({n} refused so far; at most one such line a second)"
            );
        }
    }

    pub fn count(&self) -> u64 {
        self.count.load(Ordering::Relaxed)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn pose(robot: u32) -> Pose {
        Pose {
            step: 7,
            x: 0.5,
            y: -0.25,
            robot,
            ..Pose::default()
        }
    }

    fn sensor(robot: u32, neighbours: &[u32]) -> Sensor {
        let poses: Vec<Pose> = (0..8).map(pose).collect();
        let mut proximity = Proximity {
            step: 7,
            robot,
            count: 2,
            ..Proximity::default()
        };
        proximity.readings[0] = ProximityReading { dx: 0.1, dy: 0.2 };
        proximity.readings[1] = ProximityReading { dx: -0.3, dy: 0.0 };
        Sensor::compose(&poses[robot as usize], &proximity, neighbours, &poses)
    }

    fn sensor_bytes(s: &Sensor) -> Vec<u8> {
        encode(&WireSensor::from(s))
    }

    #[test]
    fn round_trip_and_checks() {
        let s = sensor(3, &[1, 4, 6]);
        let bytes = sensor_bytes(&s);
        assert_eq!(
            decode(Kind::Sensor, Some(3), &bytes).unwrap(),
            Message::Sensor(s)
        );
        assert!(
            decode(Kind::Sensor, Some(4), &bytes)
                .unwrap_err()
                .contains("claims")
        );
        let mut nan = s;
        nan.own.x = f64::NAN;
        assert!(
            decode(Kind::Sensor, Some(3), &sensor_bytes(&nan))
                .unwrap_err()
                .contains("NaN")
        );
        assert!(decode(Kind::Sensor, Some(3), &bytes[..bytes.len() - 2]).is_err());
        assert!(decode(Kind::Sensor, Some(3), &vec![0u8; MAX_PAYLOAD + 1]).is_err());
        assert!(decode(Kind::Sensor, None, &bytes).is_err());
    }

    #[test]
    fn a_sensor_sample_crosses_whole_and_is_checked() {
        // Every neighbour it may carry, and every proximity reading.
        let poses: Vec<Pose> = (0..20).map(pose).collect();
        let mut proximity = Proximity {
            step: 7,
            robot: 0,
            count: MAX_PROXIMITY as u32,
            ..Proximity::default()
        };
        for (i, r) in proximity.readings.iter_mut().enumerate() {
            *r = ProximityReading {
                dx: i as f64,
                dy: -(i as f64),
            };
        }
        let asked: Vec<u32> = (1..20).collect();
        let full = Sensor::compose(&poses[0], &proximity, &asked, &poses);
        assert_eq!(full.neighbours().len(), MAX_NEIGHBOURS);
        let bytes = sensor_bytes(&full);
        assert!(bytes.len() < MAX_PAYLOAD / 2, "{} bytes", bytes.len());
        let Message::Sensor(back) = decode(Kind::Sensor, Some(0), &bytes).unwrap() else {
            panic!("not a sensor sample");
        };
        assert_eq!(back, full);
        assert_eq!(back.neighbour(16).map(|p| p.robot), Some(16));
        // An empty one: no neighbours asked for yet.
        let empty = sensor(2, &[]);
        assert_eq!(
            decode(Kind::Sensor, Some(2), &sensor_bytes(&empty)).unwrap(),
            Message::Sensor(empty)
        );
        // A neighbour with a NaN, a reading with an infinity, too many
        // neighbours or readings, an own pose of another robot, a
        // neighbour of no robot.
        let mut bad = WireSensor::from(&sensor(3, &[1, 4]));
        bad.neighbours[1].theta = f64::NAN;
        assert!(decode(Kind::Sensor, Some(3), &encode(&bad)).is_err());
        let mut bad = WireSensor::from(&sensor(3, &[1, 4]));
        bad.readings[0].1 = f64::INFINITY;
        assert!(decode(Kind::Sensor, Some(3), &encode(&bad)).is_err());
        let mut bad = WireSensor::from(&sensor(3, &[1, 4]));
        bad.neighbours = vec![pose(1); MAX_NEIGHBOURS + 1];
        assert!(decode(Kind::Sensor, Some(3), &encode(&bad)).is_err());
        let mut bad = WireSensor::from(&sensor(3, &[1, 4]));
        bad.readings = vec![(0.0, 0.0); MAX_PROXIMITY + 1];
        assert!(decode(Kind::Sensor, Some(3), &encode(&bad)).is_err());
        let mut bad = WireSensor::from(&sensor(3, &[1, 4]));
        bad.own.robot = 4;
        assert!(decode(Kind::Sensor, Some(3), &encode(&bad)).is_err());
        let mut bad = WireSensor::from(&sensor(3, &[1, 4]));
        bad.neighbours[0].robot = MAX_ROBOTS as u32;
        assert!(decode(Kind::Sensor, Some(3), &encode(&bad)).is_err());
    }

    #[test]
    fn a_command_crosses_with_its_neighbours() {
        let cmd = Command {
            step: 9,
            epoch: 2,
            v: 0.1,
            w: -0.2,
            robot: 2,
            ..Command::default()
        }
        .with_neighbours([5, 0, 7]);
        let Message::Command(back) = decode(Kind::Command, Some(2), &encode(&cmd)).unwrap() else {
            panic!("not a command");
        };
        assert_eq!(back, cmd);
        assert_eq!(back.neighbour_count, 3);
        assert_eq!(back.neighbours(), &[5, 0, 7]);
        let full = cmd.with_neighbours(0..MAX_NEIGHBOURS as u32);
        assert_eq!(
            decode(Kind::Command, Some(2), &encode(&full)).unwrap(),
            Message::Command(full)
        );
        let mut bad = cmd;
        bad.neighbour_count = MAX_NEIGHBOURS as u32 + 1;
        assert!(decode(Kind::Command, Some(2), &encode(&bad)).is_err());
        let bad = cmd.with_neighbours([MAX_ROBOTS as u32]);
        assert!(decode(Kind::Command, Some(2), &encode(&bad)).is_err());
        assert!(decode(Kind::Command, Some(3), &encode(&cmd)).is_err());
    }

    #[test]
    fn commands_and_assignments_are_checked() {
        let cmd = Command {
            step: 1,
            v: f64::INFINITY,
            robot: 2,
            ..Command::default()
        };
        assert!(decode(Kind::Command, Some(2), &encode(&cmd)).is_err());
        let a = Assignment::idle(5);
        assert_eq!(
            decode(Kind::Assignment, Some(5), &encode(&a)).unwrap(),
            Message::Assignment(a)
        );
        let mut bad = a;
        bad.role = 99;
        assert!(decode(Kind::Held, Some(5), &encode(&bad)).is_err());
        assert_eq!(
            decode(Kind::Tick, None, &encode(&42u64)).unwrap(),
            Message::Tick(42)
        );
        assert!(decode(Kind::Assignment, None, &encode(&a)).is_err());
    }

    #[test]
    fn a_motion_crosses_whole_and_is_checked() {
        let s = |t, x| MotionSample {
            t,
            offset: [x, 0.0],
            turn: 0.1 * t,
        };
        let m = Motion::new(4, 2.0, [0.1, -0.2], 0, &[s(0.0, 0.0), s(2.0, 0.3)]);
        let bytes = encode(&WireMotion::from(&m));
        assert_eq!(
            decode(Kind::Motion, Some(3), &bytes).unwrap(),
            Message::Motion(m)
        );
        let mut bad = WireMotion::from(&m);
        bad.samples[1].0 = -1.0;
        assert!(decode(Kind::Motion, Some(3), &encode(&bad)).is_err());
        bad.samples = vec![(0.0, [0.0; 2], 0.0); MAX_MOTION_SAMPLES + 1];
        assert!(decode(Kind::Motion, Some(3), &encode(&bad)).is_err());
    }

    /// Whatever bytes arrive, decoding returns (never panics), and what
    /// it accepts passes the checks.
    #[test]
    fn arbitrary_bytes_never_panic() {
        let kinds = [
            Kind::Sensor,
            Kind::Tick,
            Kind::Command,
            Kind::Assignment,
            Kind::Held,
            Kind::Motion,
        ];
        let seeds = [
            sensor_bytes(&sensor(3, &[1, 4, 6])),
            encode(&Command::default().with_neighbours([1, 2])),
            encode(&Assignment::idle(3)),
            encode(&7u64),
        ];
        let mut x: u64 = 0x9e37_79b9_7f4a_7c15;
        let mut next = || {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            x
        };
        for round in 0..4000 {
            let mut bytes = seeds[round % seeds.len()].clone();
            for _ in 0..(next() % 6) {
                let i = next() as usize % bytes.len().max(1);
                if let Some(b) = bytes.get_mut(i) {
                    *b = next() as u8;
                }
            }
            if next() % 4 == 0 {
                bytes.truncate(next() as usize % (bytes.len() + 1));
            }
            for kind in kinds {
                let robot = (!kind.swarm_wide()).then_some(3);
                if let Ok(msg) = decode(kind, robot, &bytes) {
                    assert!(check(&msg, robot).is_ok());
                }
            }
        }
    }

    #[test]
    fn refusals_are_counted() {
        let r = Refusals::default();
        r.refuse("k", "why");
        r.refuse("k", "why");
        assert_eq!(r.count(), 2);
    }
}
