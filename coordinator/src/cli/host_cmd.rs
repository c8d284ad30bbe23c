//! `coordinator host --connect ENDPOINT`: this machine joins a
//! coordinator's swarm as a host and runs the agents it is handed (see
//! runtime/hosts/member.rs and docs/hosts.md).

use super::Ending;
use super::host_args::check_security;
use crate::runtime::hosts::member::{self, HostOptions};
use bridge::TlsFiles;
use clap::Args;
use std::path::PathBuf;

#[derive(Debug, Clone, Args)]
#[command(
    after_help = "Examples:\n  coordinator host --connect tcp/127.0.0.1:7447 --name b\n  coordinator host --connect tls/192.0.2.1:7447 --keys keys/host-lab2 --max-robots 10"
)]
pub struct HostArgs {
    /// The coordinator's endpoint (its `run --listen`): tcp/ADDR:PORT, or
    /// tls/ADDR:PORT with --keys.
    #[arg(long, value_name = "ENDPOINT")]
    pub connect: String,
    /// This host's name (letters, digits, '-', '_'): default, the name its
    /// keys were made for (`keys init --hosts`), else the machine's host
    /// name.
    #[arg(long)]
    pub name: Option<String>,
    /// The most robots this host runs.
    #[arg(long, default_value_t = 50, value_parser = clap::value_parser!(u32).range(1..=10000))]
    pub max_robots: u32,
    /// Mutual TLS with this keys directory (a copy of DIR/host-NAME, or of
    /// DIR/host, made by `coordinator keys init DIR` on the coordinator's
    /// machine).
    #[arg(long, value_name = "DIR")]
    pub keys: Option<PathBuf>,
    /// Connect off the loopback without TLS (only on a network you trust).
    #[arg(long)]
    pub insecure: bool,
}

/// The machine's host name as a host name of the protocol: what is not a
/// letter, digit, '-' or '_' becomes '-', at most 32 characters.
fn machine_name() -> String {
    let raw = std::fs::read_to_string("/proc/sys/kernel/hostname").unwrap_or_default();
    let name: String = raw
        .trim()
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '-' || c == '_' {
                c
            } else {
                '-'
            }
        })
        .take(32)
        .collect();
    if name.is_empty() { "host".into() } else { name }
}

/// The host's name: `--name`, which must be the one its keys were made
/// for when they were made for one; else that one; else the machine's.
fn host_name(asked: Option<&str>, tls: Option<&TlsFiles>) -> anyhow::Result<String> {
    let keyed = tls.and_then(|t| t.name.as_deref());
    let name = match (asked, keyed) {
        (Some(a), Some(k)) => {
            anyhow::ensure!(
                a == k,
                "--name {a}: these keys ({}) were made for host {k}, and the coordinator lets them act only as {k}. \
                 Leave out --name (or give --name {k}), or use the keys made for {a} (coordinator keys init DIR --hosts ...,{a})",
                tls.map(|t| t.dir.display().to_string()).unwrap_or_default()
            );
            a.to_string()
        }
        (Some(a), None) => a.to_string(),
        (None, Some(k)) => k.to_string(),
        (None, None) => machine_name(),
    };
    bridge::check_host_name(&name)?;
    Ok(name)
}

pub fn run(args: &HostArgs) -> anyhow::Result<Ending> {
    let tls = args.keys.as_deref().map(TlsFiles::open).transpose()?;
    let name = host_name(args.name.as_deref(), tls.as_ref())?;
    check_security("--connect", &args.connect, tls.as_ref(), args.insecure)?;
    member::run(HostOptions {
        connect: args.connect.clone(),
        name,
        max_robots: args.max_robots,
        tls,
    })?;
    Ok(Ending::Interrupted)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn keyed(name: Option<&str>) -> TlsFiles {
        TlsFiles {
            dir: PathBuf::from("/keys/host-b"),
            hosts: None,
            name: name.map(String::from),
        }
    }

    #[test]
    fn the_name_comes_from_the_keys_and_must_agree_with_them() {
        let b = keyed(Some("b"));
        assert_eq!(host_name(None, Some(&b)).unwrap(), "b");
        assert_eq!(host_name(Some("b"), Some(&b)).unwrap(), "b");
        let e = host_name(Some("c"), Some(&b)).unwrap_err().to_string();
        assert!(
            e.contains("made for host b") && e.contains("--name b"),
            "{e}"
        );
        let shared = keyed(None);
        assert_eq!(host_name(Some("c"), Some(&shared)).unwrap(), "c");
        assert!(host_name(Some("a b"), None).is_err());
    }
}
