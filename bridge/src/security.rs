//! TLS between hosts, with Zenoh's own TLS transport: both ends show a
//! certificate signed by the swarm's own certificate authority (mutual
//! TLS), so a peer without one is refused during the handshake, before it
//! can declare or publish anything, and everything that crosses is
//! encrypted. `coordinator keys init DIR` makes the files; a keys
//! directory holds:
//!
//! - `ca.pem`: the authority's certificate (its private key is not kept:
//!   no one can sign another certificate later, `keys init` again makes a
//!   new set);
//! - `cert.pem`, `key.pem`: this end's certificate and private key;
//! - with per-host certificates (`keys init DIR --hosts b,c`): `hosts` in
//!   the coordinator's directory, the names of the hosts certificates were
//!   made for (one a line), and `name` in each host's, its own name (the
//!   common name of its certificate). The coordinator's router then lets
//!   each certificate use only its own host's keys (see the coordinator's
//!   `runtime/hosts/access.rs`).
//!
//! Names are not checked against the address (the same files work for
//! any address a host is reached at): a certificate signed by the swarm's
//! authority is what is trusted.

use std::path::{Path, PathBuf};

/// The files of a keys directory, in order: authority, certificate, key.
pub const FILES: [&str; 3] = ["ca.pem", "cert.pem", "key.pem"];
/// In a coordinator's keys directory made with `--hosts`: the hosts named.
pub const HOSTS_FILE: &str = "hosts";
/// In a host's keys directory made with `--hosts`: the host's name.
pub const NAME_FILE: &str = "name";

/// Why a keys directory cannot be used.
#[derive(Debug, thiserror::Error)]
pub enum KeysError {
    #[error(
        "--keys {dir}: {file} is missing or unreadable ({why}). Make the keys with `coordinator keys init DIR` and give --keys DIR/coordinator on the coordinator's machine, a copy of DIR/host on a host's"
    )]
    Missing {
        dir: String,
        file: &'static str,
        why: String,
    },
    #[error(
        "--keys {dir}: {file} names {name:?}, which is not a host name (letters, digits, '-', '_'). It was not written by `coordinator keys init`: make the keys again"
    )]
    BadName {
        dir: String,
        file: &'static str,
        name: String,
    },
}

/// A checked keys directory.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct TlsFiles {
    pub dir: PathBuf,
    /// A coordinator's keys with per-host certificates: the hosts named.
    pub hosts: Option<Vec<String>>,
    /// A host's own certificate: the host's name.
    pub name: Option<String>,
}

impl TlsFiles {
    /// Checks that `dir` holds the three files, readable.
    pub fn open(dir: &Path) -> Result<Self, KeysError> {
        for file in FILES {
            if let Err(e) = std::fs::File::open(dir.join(file)) {
                return Err(KeysError::Missing {
                    dir: dir.display().to_string(),
                    file,
                    why: e.to_string(),
                });
            }
        }
        let names = |file: &'static str| -> Result<Option<Vec<String>>, KeysError> {
            let Ok(text) = std::fs::read_to_string(dir.join(file)) else {
                return Ok(None);
            };
            let names: Vec<String> = text
                .lines()
                .map(str::trim)
                .filter(|l| !l.is_empty())
                .map(String::from)
                .collect();
            for name in &names {
                if crate::check_host_name(name).is_err() {
                    return Err(KeysError::BadName {
                        dir: dir.display().to_string(),
                        file,
                        name: name.clone(),
                    });
                }
            }
            Ok(Some(names))
        };
        Ok(Self {
            dir: dir.to_path_buf(),
            hosts: names(HOSTS_FILE)?,
            name: names(NAME_FILE)?.and_then(|n| n.into_iter().next()),
        })
    }

    fn path(&self, file: &str) -> String {
        self.dir.join(file).display().to_string()
    }

    /// The Zenoh configuration entries (key, JSON5 value) that turn on
    /// mutual TLS with these files, for listening and connecting alike.
    pub fn zenoh_entries(&self) -> Vec<(&'static str, String)> {
        let quoted = |f: &str| format!("{:?}", self.path(f));
        vec![
            ("transport/link/tls/root_ca_certificate", quoted("ca.pem")),
            ("transport/link/tls/listen_certificate", quoted("cert.pem")),
            ("transport/link/tls/listen_private_key", quoted("key.pem")),
            ("transport/link/tls/connect_certificate", quoted("cert.pem")),
            ("transport/link/tls/connect_private_key", quoted("key.pem")),
            ("transport/link/tls/enable_mtls", "true".into()),
            ("transport/link/tls/verify_name_on_connect", "false".into()),
        ]
    }
}

/// Whether a Zenoh endpoint (`tcp/HOST:PORT`, `tls/HOST:PORT`) is on the
/// loopback: 127.0.0.0/8, `[::1]` or `localhost`. Anything else is
/// reachable by other machines.
pub fn is_loopback(endpoint: &str) -> bool {
    let addr = endpoint.split_once('/').map_or(endpoint, |(_, a)| a);
    let host = match addr.rsplit_once(':') {
        Some((h, _)) => h,
        None => addr,
    };
    let host = host.trim_start_matches('[').trim_end_matches(']');
    if host == "localhost" {
        return true;
    }
    host.parse::<std::net::IpAddr>()
        .is_ok_and(|ip| ip.is_loopback())
}

/// Whether the endpoint is TLS (`tls/...`).
pub fn is_tls(endpoint: &str) -> bool {
    endpoint.starts_with("tls/")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn loopback_endpoints() {
        assert!(is_loopback("tcp/127.0.0.1:7447"));
        assert!(is_loopback("tls/127.3.0.1:7447"));
        assert!(is_loopback("tcp/[::1]:7447"));
        assert!(is_loopback("tcp/localhost:7447"));
        assert!(!is_loopback("tcp/0.0.0.0:7447"));
        assert!(!is_loopback("tls/192.0.2.1:7447"));
        assert!(!is_loopback("tcp/[::]:7447"));
        assert!(!is_loopback("tcp/robots.example:7447"));
    }

    #[test]
    fn a_keys_directory_needs_its_three_files() {
        let dir = std::env::temp_dir().join(format!("bridge-keys-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let e = TlsFiles::open(&dir).unwrap_err().to_string();
        assert!(e.contains("ca.pem") && e.contains("keys init"), "{e}");
        for f in FILES {
            std::fs::write(dir.join(f), "x").unwrap();
        }
        let tls = TlsFiles::open(&dir).unwrap();
        assert_eq!((tls.hosts.as_ref(), tls.name.as_ref()), (None, None));
        std::fs::write(dir.join(HOSTS_FILE), "b\nc\n").unwrap();
        std::fs::write(dir.join(NAME_FILE), "b\n").unwrap();
        let named = TlsFiles::open(&dir).unwrap();
        assert_eq!(named.hosts, Some(vec!["b".to_string(), "c".to_string()]));
        assert_eq!(named.name.as_deref(), Some("b"));
        std::fs::write(dir.join(HOSTS_FILE), "b\n../x\n").unwrap();
        let e = TlsFiles::open(&dir).unwrap_err().to_string();
        assert!(e.contains("\"../x\"") && e.contains("keys init"), "{e}");
        std::fs::remove_file(dir.join(HOSTS_FILE)).unwrap();
        std::fs::remove_file(dir.join(NAME_FILE)).unwrap();
        assert!(
            tls.zenoh_entries()
                .iter()
                .any(|(k, v)| *k == "transport/link/tls/enable_mtls" && v == "true")
        );
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
