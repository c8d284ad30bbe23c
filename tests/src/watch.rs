//! Watching a running swarm from outside, the way the supervisor does: a
//! tool node subscribed to `sim/snapshot` (every pose plus the step's
//! status), so a test waits on what the robots do instead of sleeping.

use iceoryx2::port::subscriber::Subscriber;
use iceoryx2::prelude::*;
use std::time::{Duration, Instant};
use swarm_msgs::ipc::{self, Svc};
use swarm_msgs::{Assignment, Names, Pose, SimStatus};

/// One snapshot: the step's status and every robot's pose.
#[derive(Debug, Clone)]
pub struct Snapshot {
    pub status: SimStatus,
    pub poses: Vec<Pose>,
}

impl Snapshot {
    /// How far robot `k` is from where it is in `other`, metres.
    pub fn moved_from(&self, other: &Snapshot, k: usize) -> f64 {
        let (a, b) = (&self.poses[k], &other.poses[k]);
        (a.x - b.x).hypot(a.y - b.y)
    }

    /// The largest distance any robot is from where it is in `other`.
    pub fn max_moved_from(&self, other: &Snapshot) -> f64 {
        (0..self.poses.len().min(other.poses.len()))
            .map(|k| self.moved_from(other, k))
            .fold(0.0, f64::max)
    }
}

/// A subscriber to a swarm's snapshots (a `SWARM-tool-e2e-PID` node,
/// which `coordinator inspect` shows as a tool). Drop it before waiting
/// for a sim to exit by itself: the sim counts tool nodes as company.
pub struct Snapshots {
    sub: Subscriber<Svc, [Pose], SimStatus>,
    _node: Node<Svc>,
    /// The newest snapshot received.
    newest: Option<Snapshot>,
}

impl Snapshots {
    /// Subscribes to `swarm`'s snapshots, waiting up to `limit` for the
    /// service to exist (the sim creates it).
    pub fn open(swarm: &str, limit: Duration) -> Self {
        let names = Names::new(swarm).expect("a valid swarm name");
        let node = ipc::create_node(&format!("{swarm}-tool-e2e-{}", std::process::id()), None)
            .expect("a tool node");
        let start = Instant::now();
        let sub = loop {
            if let Ok(service) = ipc::snapshot(&node, &names)
                && let Ok(sub) = service.subscriber_builder().create()
            {
                break sub;
            }
            assert!(
                start.elapsed() < limit,
                "no snapshot service of {swarm} within {limit:?}"
            );
            std::thread::sleep(Duration::from_millis(50));
        };
        Self {
            sub,
            _node: node,
            newest: None,
        }
    }

    /// Takes every snapshot that came in; the newest one (also kept as
    /// [`Snapshots::newest`]), None if none came.
    pub fn poll(&mut self) -> Option<&Snapshot> {
        let mut got = false;
        while let Ok(Some(s)) = self.sub.receive() {
            self.newest = Some(Snapshot {
                status: *s.user_header(),
                poses: s.payload().to_vec(),
            });
            got = true;
        }
        if got { self.newest.as_ref() } else { None }
    }

    /// The newest snapshot received so far.
    pub fn newest(&self) -> Option<&Snapshot> {
        self.newest.as_ref()
    }

    /// Waits up to `limit` for a snapshot for which `cond` holds; it, or
    /// None on time-out.
    pub fn wait_for(
        &mut self,
        limit: Duration,
        mut cond: impl FnMut(&Snapshot) -> bool,
    ) -> Option<Snapshot> {
        let start = Instant::now();
        loop {
            if let Some(s) = self.poll()
                && cond(s)
            {
                return Some(s.clone());
            }
            if start.elapsed() >= limit {
                return None;
            }
            std::thread::sleep(Duration::from_millis(10));
        }
    }

    /// Waits up to `limit` until the sim runs (not paused) and some robot
    /// has moved at least `metres` from where it stood in the first
    /// running snapshot; panics otherwise. That snapshot.
    #[track_caller]
    pub fn wait_moving(&mut self, metres: f64, limit: Duration) -> Snapshot {
        let mut first: Option<Snapshot> = None;
        let moving = self.wait_for(limit, |s| {
            if s.status.paused == 1 {
                return false;
            }
            let f = first.get_or_insert_with(|| s.clone());
            s.max_moved_from(f) >= metres
        });
        moving.unwrap_or_else(|| {
            panic!(
                "the robots did not move {metres} m within {limit:?}; newest: {:?}",
                self.newest.as_ref().map(|s| s.status)
            )
        })
    }
}

/// A subscriber to one robot's assignment service (what the coordinator
/// sends its agent, re-sent every second), so a test sees the epochs, roles
/// and routes the real coordinator hands out.
pub struct Assignments {
    sub: Subscriber<Svc, Assignment, ()>,
    _node: Node<Svc>,
}

impl Assignments {
    /// Subscribes to robot `robot`'s assignments in `swarm`, waiting up to
    /// `limit` for the service to exist (the coordinator creates it).
    pub fn open(swarm: &str, robot: u32, limit: Duration) -> Self {
        let names = Names::new(swarm).expect("a valid swarm name");
        let node = ipc::create_node(
            &format!("{swarm}-tool-e2e-a{robot}-{}", std::process::id()),
            None,
        )
        .expect("a tool node");
        let start = Instant::now();
        let sub = loop {
            if let Ok(service) = ipc::assignment(&node, &names, robot)
                && let Ok(sub) = service.subscriber_builder().create()
            {
                break sub;
            }
            assert!(
                start.elapsed() < limit,
                "no assignment service for robot {robot} of {swarm} within {limit:?}"
            );
            std::thread::sleep(Duration::from_millis(50));
        };
        Self { sub, _node: node }
    }

    /// Waits up to `limit` for an assignment for which `cond` holds; it,
    /// or None on time-out.
    pub fn wait_for(
        &mut self,
        limit: Duration,
        mut cond: impl FnMut(&Assignment) -> bool,
    ) -> Option<Assignment> {
        let start = Instant::now();
        loop {
            while let Ok(Some(a)) = self.sub.receive() {
                if cond(&a) {
                    return Some(*a);
                }
            }
            if start.elapsed() >= limit {
                return None;
            }
            std::thread::sleep(Duration::from_millis(10));
        }
    }
}
