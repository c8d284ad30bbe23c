//! What crosses the link, and the checks on what arrives. Payloads are the
//! shared message types encoded with postcard (`swarm_msgs::wire`), which
//! is independent of either host's memory layout. Whatever arrives is
//! checked before it is published into the local iceoryx2 swarm ([`accept`]):
//! the key, the robot (a remote one, but for a pose), size, the robot id
//! against the key, finite numbers, a valid assignment. A refused message
//! is dropped and logged with a running count.

use crate::keyspace::Kind;
use crate::shared::Shared;
use serde::{Deserialize, Serialize};
use std::sync::atomic::{AtomicU64, Ordering};
use swarm_msgs::limits::{MAX_MOTION_SAMPLES, MAX_PROXIMITY};
use swarm_msgs::{Assignment, Command, Motion, MotionSample, Pose, Proximity, wire};

/// Largest payload accepted from the link, bytes (an encoded assignment
/// is well under 1 KiB, a motion of 64 samples about 2 KiB).
pub const MAX_PAYLOAD: usize = 4096;

/// One decoded, checked message. (A motion makes it 2 KiB; one message
/// is decoded at a time, on the stack, so it is not boxed.)
#[allow(clippy::large_enum_variant)]
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Message {
    Pose(Pose),
    Proximity(Proximity),
    /// The sim's tick for a step (the step number).
    Tick(u64),
    Command(Command),
    Assignment(Assignment),
    Held(Assignment),
    Motion(Motion),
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

/// Takes a sample from the other side: its robot and checked message, or
/// None for a key of no robot service of this swarm, this side's own
/// traffic (a kind that travels to the other side), or a refused message.
/// Anything of a robot service that is for this side counts as the other
/// side heard.
pub fn accept(shared: &Shared, sample: &zenoh::sample::Sample) -> Option<(u32, Message)> {
    let key = sample.key_expr().as_str();
    let (k, kind) = shared.keys.parse(key)?;
    if kind.destination() != shared.side {
        return None;
    }
    // A pose may be a neighbour's; everything else is a remote robot's.
    if kind != Kind::Pose && !shared.is_remote(k) {
        shared
            .refusals
            .refuse(key, "not a remote robot of this bridge (see --remote)");
        return None;
    }
    shared.heard();
    match decode(kind, k, &sample.payload().to_bytes()) {
        Ok(msg) => Some((k, msg)),
        Err(why) => {
            shared.refusals.refuse(key, &why);
            None
        }
    }
}

/// Decodes `bytes` as the message `kind` of robot `robot` says it is, and
/// checks it.
pub fn decode(kind: Kind, robot: u32, bytes: &[u8]) -> Result<Message, String> {
    if bytes.len() > MAX_PAYLOAD {
        return Err(format!(
            "{} bytes, more than the {MAX_PAYLOAD}-byte limit",
            bytes.len()
        ));
    }
    let bad = |e: wire::DecodeError| e.to_string();
    let msg = match kind {
        Kind::Pose => Message::Pose(wire::decode(bytes).map_err(bad)?),
        Kind::Proximity => Message::Proximity(wire::decode(bytes).map_err(bad)?),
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

fn check(msg: &Message, robot: u32) -> Result<(), String> {
    let claims = |r: u32| {
        if r == robot {
            Ok(())
        } else {
            Err(format!("it claims robot {r}"))
        }
    };
    match msg {
        Message::Pose(p) => {
            claims(p.robot)?;
            if !p.is_finite() {
                return Err("a pose with a NaN or infinite number".into());
            }
        }
        Message::Proximity(p) => {
            claims(p.robot)?;
            if p.count as usize > MAX_PROXIMITY {
                return Err(format!("{} proximity readings", p.count));
            }
            if !p
                .readings()
                .iter()
                .all(|r| r.dx.is_finite() && r.dy.is_finite())
            {
                return Err("a proximity reading with a NaN or infinite number".into());
            }
        }
        Message::Tick(_) => {}
        Message::Command(c) => {
            claims(c.robot)?;
            if !(c.v.is_finite() && c.w.is_finite()) {
                return Err("a command with a NaN or infinite speed".into());
            }
        }
        Message::Assignment(a) | Message::Held(a) => {
            claims(a.robot)?;
            a.validate()?;
        }
        Message::Motion(m) => m.validate()?,
    }
    Ok(())
}

/// Counts the messages refused from the link and logs each one.
#[derive(Debug, Default)]
pub struct Refusals(AtomicU64);

impl Refusals {
    /// Logs why the message on `key` was refused, with the running count.
    pub fn refuse(&self, key: &str, why: &str) {
        let n = self.0.fetch_add(1, Ordering::Relaxed) + 1;
        tracing::warn!("bridge: refused {key} from the link: {why} ({n} refused so far)");
    }

    pub fn count(&self) -> u64 {
        self.0.load(Ordering::Relaxed)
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

    #[test]
    fn round_trip_and_checks() {
        let bytes = encode(&pose(3));
        assert_eq!(
            decode(Kind::Pose, 3, &bytes).unwrap(),
            Message::Pose(pose(3))
        );
        assert!(
            decode(Kind::Pose, 4, &bytes)
                .unwrap_err()
                .contains("claims")
        );
        let mut nan = pose(3);
        nan.x = f64::NAN;
        assert!(
            decode(Kind::Pose, 3, &encode(&nan))
                .unwrap_err()
                .contains("NaN")
        );
        assert!(decode(Kind::Pose, 3, &bytes[..bytes.len() - 2]).is_err());
        assert!(decode(Kind::Pose, 3, &vec![0u8; MAX_PAYLOAD + 1]).is_err());
    }

    #[test]
    fn commands_and_assignments_are_checked() {
        let cmd = Command {
            step: 1,
            v: f64::INFINITY,
            robot: 2,
            ..Command::default()
        };
        assert!(decode(Kind::Command, 2, &encode(&cmd)).is_err());
        let a = Assignment::idle(5);
        assert_eq!(
            decode(Kind::Assignment, 5, &encode(&a)).unwrap(),
            Message::Assignment(a)
        );
        let mut bad = a;
        bad.role = 99;
        assert!(decode(Kind::Held, 5, &encode(&bad)).is_err());
        assert_eq!(
            decode(Kind::Tick, 5, &encode(&42u64)).unwrap(),
            Message::Tick(42)
        );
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
        assert_eq!(decode(Kind::Motion, 3, &bytes).unwrap(), Message::Motion(m));
        let mut bad = WireMotion::from(&m);
        bad.samples[1].0 = -1.0;
        assert!(decode(Kind::Motion, 3, &encode(&bad)).is_err());
        bad.samples = vec![(0.0, [0.0; 2], 0.0); MAX_MOTION_SAMPLES + 1];
        assert!(decode(Kind::Motion, 3, &encode(&bad)).is_err());
    }

    #[test]
    fn refusals_are_counted() {
        let r = Refusals::default();
        r.refuse("k", "why");
        r.refuse("k", "why");
        assert_eq!(r.count(), 2);
    }
}
