//! Hosts that join a swarm over Zenoh: other machines (or network
//! namespaces) that run some robots' agents. `coordinator run --listen
//! ENDPOINT --hosts N` opens a Zenoh router and waits for N hosts;
//! `coordinator host --connect ENDPOINT` is one. Between them, the
//! bridges of `bridge/` carry the robots' traffic (one pair per host, each
//! under its own keys), and the host protocol says who runs what.
//!
//! - `config.rs`: what the run asks for (`--listen`, `--hosts`, `--keys`);
//! - `access.rs`: which keys each host's certificate may use;
//! - `protocol.rs`: the hello and plan messages, checked on arrival;
//! - `placement.rs`: which robots go to which host (a spatial partition);
//! - `swarm_hosts.rs`: the coordinator's side ([`HostSet`]);
//! - `member.rs`: the host's side (`coordinator host`).

pub mod access;
pub mod config;
pub mod member;
pub mod placement;
pub mod protocol;
pub mod swarm_hosts;

pub use config::{HostsConfig, Wanted};
pub use swarm_hosts::{HostSet, HostsError};
