//! Whether the sim still has company: a coordinator, an agent or a tool of
//! its swarm alive in its domain. With nobody left for several looks in a
//! row, the sim exits (nobody to serve).
//!
//! A look lists the domain's nodes, reading a record per node: at N = 500
//! about 10-20 ms of a step's 33 ms. Done in the step loop, that stretched
//! one realtime period in sixty (a look every 2 s) by as much, which was
//! the realtime period's 99th percentile. So a thread of its own looks,
//! and the loop reads one atomic counter.

use iceoryx2::config::Config;
use iceoryx2::node::NodeView;
use iceoryx2::prelude::*;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicU32, Ordering};
use std::thread::JoinHandle;
use std::time::Duration;
use swarm_msgs::ipc::Svc;

/// Looks in a row that must find nobody before the sim is orphaned.
pub const ORPHAN_LOOKS: u32 = 3;

/// The watching thread; stops when dropped.
pub struct OrphanWatch {
    /// Looks in a row that found nobody.
    lonely_looks: Arc<AtomicU32>,
    stop: Arc<AtomicBool>,
    thread: Option<JoinHandle<()>>,
}

impl OrphanWatch {
    /// Looks every `every` for company of the sim whose node is `sim_node`
    /// (`<swarm>-sim`) in the domain of `config`.
    pub fn start(config: &Config, sim_node: &str, every: Duration) -> Self {
        let swarm = sim_node.trim_end_matches("-sim").to_string();
        let company = Company {
            coordinator: format!("{swarm}-coordinator"),
            agent: format!("{swarm}-agent-"),
            tool: format!("{swarm}-tool-"),
        };
        let lonely_looks = Arc::new(AtomicU32::new(0));
        let stop = Arc::new(AtomicBool::new(false));
        let config = config.clone();
        let (looks, stopping) = (Arc::clone(&lonely_looks), Arc::clone(&stop));
        let thread = std::thread::Builder::new()
            .name("orphan-watch".into())
            .spawn(move || {
                loop {
                    if !sleep_unless_stopped(every, &stopping) {
                        return;
                    }
                    if company.present(&config) {
                        looks.store(0, Ordering::Relaxed);
                    } else {
                        looks.fetch_add(1, Ordering::Relaxed);
                    }
                }
            })
            .ok();
        Self {
            lonely_looks,
            stop,
            thread,
        }
    }

    /// Whether the last [`ORPHAN_LOOKS`] looks in a row found nobody.
    pub fn orphaned(&self) -> bool {
        self.lonely_looks.load(Ordering::Relaxed) >= ORPHAN_LOOKS
    }
}

impl Drop for OrphanWatch {
    fn drop(&mut self) {
        self.stop.store(true, Ordering::Relaxed);
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}

/// Sleeps `time` in short naps; false if told to stop meanwhile.
fn sleep_unless_stopped(time: Duration, stop: &AtomicBool) -> bool {
    let nap = Duration::from_millis(50);
    let mut left = time;
    while !left.is_zero() {
        if stop.load(Ordering::Relaxed) {
            return false;
        }
        let d = left.min(nap);
        std::thread::sleep(d);
        left -= d;
    }
    !stop.load(Ordering::Relaxed)
}

/// The node names that count as company.
struct Company {
    coordinator: String,
    agent: String,
    tool: String,
}

impl Company {
    /// Whether a node of the swarm's coordinator, an agent or a tool is
    /// alive.
    fn present(&self, config: &Config) -> bool {
        let mut found = false;
        let _ = Node::<Svc>::list(config, |state| {
            if let NodeState::Alive(view) = &state
                && let Some(d) = view.details()
            {
                let name = d.name().as_str();
                if name == self.coordinator
                    || name.starts_with(&self.agent)
                    || name.starts_with(&self.tool)
                {
                    found = true;
                    return CallbackProgression::Stop;
                }
            }
            CallbackProgression::Continue
        });
        found
    }
}
