//! The runtime side of the coordinator: start the swarm's processes, hand
//! out assignments, supervise, report.

pub mod attach;
pub mod children;
pub mod convergence;
pub mod cost;
pub mod faults;
pub mod fd_limit;
pub mod flush_ticker;
pub mod hosts;
pub mod inspect;
pub mod launch;
pub mod mcap_recorder;
pub mod mcap_schemas;
pub mod ports;
pub mod procstat;
pub mod recorder;
pub mod recording;
pub mod recovery;
pub mod remote;
pub mod report;
pub mod run;
pub mod schedule;
pub mod session;
pub mod storyboard;
pub mod swarms;
pub mod topic;
pub mod travel;
pub mod writer_thread;
