//! The flags of `coordinator run` (and `demo`) for hosts that join over
//! Zenoh: `--listen`, `--hosts`, `--keys`, `--insecure`, `--host-timeout`,
//! `--host-wait`; and the rule they share with `coordinator host`: off the
//! loopback, mutual TLS or an explicit `--insecure`.

use super::values;
use crate::runtime::hosts::{HostsConfig, Wanted};
use bridge::TlsFiles;
use bridge::security::{is_loopback, is_tls};
use clap::Args;
use planner::formation::FormationParams;
use std::path::PathBuf;
use std::time::Duration;
use swarm_msgs::Vec2;

/// Hosts that run some robots' agents (`coordinator host` on each).
#[derive(Debug, Clone, Default, Args)]
pub struct HostArgs {
    /// Listen for hosts on this Zenoh endpoint: tcp/127.0.0.1:7447 (this
    /// machine only), tls/0.0.0.0:7447 with --keys (other machines).
    #[arg(long, value_name = "ENDPOINT", requires = "hosts")]
    pub listen: Option<String>,
    /// Wait for this many hosts (2), or for these by name (b,c), and
    /// spread the robots over them and this machine.
    #[arg(long, value_name = "N|NAME,...", requires = "listen")]
    pub hosts: Option<String>,
    /// Mutual TLS with this keys directory (`coordinator keys init DIR`
    /// makes DIR/coordinator for here, DIR/host or DIR/host-NAME for the
    /// hosts).
    #[arg(long, value_name = "DIR", requires = "listen")]
    pub keys: Option<PathBuf>,
    /// Listen off the loopback without TLS: anyone who reaches the port
    /// can command the robots. Only on a network you trust.
    #[arg(long, requires = "listen")]
    pub insecure: bool,
    /// A host silent this long is lost: its robots stop, the rest re-form.
    #[arg(long, default_value_t = 10.0, value_parser = values::seconds, allow_negative_numbers = true)]
    pub host_timeout: f64,
    /// How long to wait for the hosts at the start, seconds.
    #[arg(long, default_value_t = 60.0, value_parser = values::seconds, allow_negative_numbers = true)]
    pub host_wait: f64,
}

/// Refuses an endpoint other machines can reach without TLS, unless
/// `insecure`; refuses keys on a plain TCP endpoint (they would secure
/// nothing). `flag` names the flag for the message.
pub fn check_security(
    flag: &str,
    endpoint: &str,
    keys: Option<&TlsFiles>,
    insecure: bool,
) -> anyhow::Result<()> {
    let tls = is_tls(endpoint);
    anyhow::ensure!(
        !tls || keys.is_some(),
        "{flag} {endpoint} is TLS: give the keys too, --keys DIR (made by `coordinator keys init DIR`)"
    );
    anyhow::ensure!(
        tls || keys.is_none(),
        "--keys secures tls/ endpoints only: write {flag} {}",
        endpoint.replacen("tcp/", "tls/", 1)
    );
    anyhow::ensure!(
        tls || insecure || is_loopback(endpoint),
        "{flag} {endpoint} can be reached from other machines, and plain TCP lets anyone who reaches the port command the robots. \
         Make keys with `coordinator keys init DIR` and use {flag} {} --keys DIR/..., or add --insecure on a network you trust",
        endpoint.replacen("tcp/", "tls/", 1)
    );
    Ok(())
}

/// Checks a `--hosts` list of names: each a host name, none twice.
pub fn check_host_list(names: &[String]) -> anyhow::Result<()> {
    for n in names {
        bridge::check_host_name(n)?;
    }
    let mut unique = names.to_vec();
    unique.sort();
    unique.dedup();
    anyhow::ensure!(
        unique.len() == names.len(),
        "--hosts {}: a host is named twice",
        names.join(",")
    );
    Ok(())
}

/// With per-host keys (`keys init DIR --hosts b,c`) only the hosts named
/// there can join: `--hosts` may not name or count more.
fn check_keyed_hosts(wanted: &Wanted, tls: Option<&TlsFiles>) -> anyhow::Result<()> {
    let Some(keyed) = tls.and_then(|t| t.hosts.as_ref()) else {
        return Ok(());
    };
    let dir = tls.map(|t| t.dir.display().to_string()).unwrap_or_default();
    match wanted {
        Wanted::Names(names) => {
            let unknown: Vec<&str> = names
                .iter()
                .filter(|n| !keyed.contains(n))
                .map(String::as_str)
                .collect();
            anyhow::ensure!(
                unknown.is_empty(),
                "--hosts {}: the keys in {dir} were made for hosts {} only. Make keys for all of them (coordinator keys init DIR --hosts {})",
                unknown.join(","),
                keyed.join(", "),
                keyed
                    .iter()
                    .map(String::as_str)
                    .chain(unknown.iter().copied())
                    .collect::<Vec<_>>()
                    .join(",")
            );
        }
        Wanted::Count(n) => anyhow::ensure!(
            *n <= keyed.len(),
            "--hosts {n}: the keys in {dir} were made for {} host(s) ({}). Give --hosts {} or fewer, or make keys for more",
            keyed.len(),
            keyed.join(", "),
            keyed.len()
        ),
    }
    Ok(())
}

impl HostArgs {
    /// The hosts configuration, checked, for a run that first forms
    /// `targets` with `params`; None without `--listen`.
    pub fn config(
        &self,
        targets: &[Vec2],
        params: &FormationParams,
    ) -> anyhow::Result<Option<HostsConfig>> {
        let (Some(listen), Some(hosts)) = (&self.listen, &self.hosts) else {
            return Ok(None);
        };
        let wanted = match hosts.trim().parse::<usize>() {
            Ok(0) => anyhow::bail!("--hosts 0: give at least one host, or leave out --listen"),
            Ok(n) => Wanted::Count(n),
            Err(_) => {
                let names: Vec<String> = hosts.split(',').map(|s| s.trim().to_string()).collect();
                check_host_list(&names)?;
                Wanted::Names(names)
            }
        };
        let tls = self.keys.as_deref().map(TlsFiles::open).transpose()?;
        check_security("--listen", listen, tls.as_ref(), self.insecure)?;
        check_keyed_hosts(&wanted, tls.as_ref())?;
        Ok(Some(HostsConfig {
            listen: listen.clone(),
            wanted,
            tls,
            timeout: Duration::from_secs_f64(self.host_timeout),
            wait: Duration::from_secs_f64(self.host_wait),
            shape: Some((targets.to_vec(), *params)),
        }))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn per_host_keys_admit_only_their_hosts() {
        let keyed = TlsFiles {
            dir: PathBuf::from("/keys/coordinator"),
            hosts: Some(vec!["b".into(), "c".into()]),
            name: None,
        };
        let names = |v: &[&str]| Wanted::Names(v.iter().map(|s| s.to_string()).collect());
        assert!(check_keyed_hosts(&names(&["c", "b"]), Some(&keyed)).is_ok());
        let e = check_keyed_hosts(&names(&["b", "d"]), Some(&keyed))
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("--hosts d") && e.contains("--hosts b,c,d"),
            "{e}"
        );
        assert!(check_keyed_hosts(&Wanted::Count(2), Some(&keyed)).is_ok());
        let e = check_keyed_hosts(&Wanted::Count(3), Some(&keyed))
            .unwrap_err()
            .to_string();
        assert!(e.contains("2 host(s)"), "{e}");
        let shared = TlsFiles {
            hosts: None,
            ..keyed
        };
        assert!(check_keyed_hosts(&Wanted::Count(9), Some(&shared)).is_ok());
    }

    #[test]
    fn off_the_loopback_needs_tls_or_insecure() {
        assert!(check_security("--listen", "tcp/127.0.0.1:7447", None, false).is_ok());
        let e = check_security("--listen", "tcp/0.0.0.0:7447", None, false)
            .unwrap_err()
            .to_string();
        assert!(e.contains("keys init") && e.contains("--insecure"), "{e}");
        assert!(check_security("--listen", "tcp/0.0.0.0:7447", None, true).is_ok());
        assert!(check_security("--listen", "tls/0.0.0.0:7447", None, false).is_err());
    }

    #[test]
    fn hosts_by_count_or_name() {
        let args = |hosts: &str| HostArgs {
            listen: Some("tcp/127.0.0.1:7447".into()),
            hosts: Some(hosts.into()),
            host_timeout: 10.0,
            host_wait: 60.0,
            ..HostArgs::default()
        };
        let p = FormationParams::default();
        let c = args("2").config(&[], &p).unwrap().unwrap();
        assert_eq!(c.wanted, Wanted::Count(2));
        let c = args("b,c").config(&[], &p).unwrap().unwrap();
        assert_eq!(c.wanted, Wanted::Names(vec!["b".into(), "c".into()]));
        assert!(args("b,b").config(&[], &p).is_err());
        assert!(args("0").config(&[], &p).is_err());
        assert!(args("b/c").config(&[], &p).is_err());
    }
}
