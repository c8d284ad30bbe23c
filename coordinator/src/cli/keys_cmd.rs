//! `coordinator keys init DIR [--hosts b,c]`: the files mutual TLS between
//! a coordinator and its hosts needs (runtime hosts,
//! `bridge/src/security.rs`). A fresh certificate authority signs the
//! certificates, then its private key is dropped: no one can sign another
//! one later, and `keys init` again makes a new, unrelated set.
//!
//! - `DIR/coordinator/`: for `run --listen tls/... --keys DIR/coordinator`;
//! - `DIR/host/`: one certificate all hosts share, to copy to each host
//!   (`host --keys DIR`);
//! - or, with `--hosts b,c`, `DIR/host-b/`, `DIR/host-c/`: a certificate
//!   per host, whose common name is the host's name (written in its
//!   `name` file; the coordinator's `hosts` file lists them all). The
//!   coordinator's router then lets each certificate use only its own
//!   host's keys (`runtime/hosts/access.rs`), and a host takes its name
//!   from its keys.
//!
//! Each holds `ca.pem`, `cert.pem` and `key.pem` (mode 0600). ECDSA P-256
//! keys, made with `rcgen`.

use bridge::security::{HOSTS_FILE, NAME_FILE};
use clap::{Args, Subcommand};
use rcgen::{
    BasicConstraints, CertificateParams, DnType, ExtendedKeyUsagePurpose, IsCa, Issuer, KeyPair,
    KeyUsagePurpose,
};
use std::os::unix::fs::{OpenOptionsExt, PermissionsExt};
use std::path::{Path, PathBuf};

#[derive(Debug, Clone, Args)]
pub struct KeysArgs {
    #[command(subcommand)]
    pub command: KeysCommand,
}

#[derive(Debug, Clone, Subcommand)]
pub enum KeysCommand {
    /// Make DIR/coordinator and DIR/host (or DIR/host-NAME for each of
    /// --hosts): a new authority and a certificate for each side.
    Init {
        /// Where to write them (created; must not hold keys already).
        dir: PathBuf,
        /// A certificate per host, named (b,c): each host's key then acts
        /// only as that host. Without it, one certificate all hosts share.
        #[arg(long, value_name = "NAME,...", value_delimiter = ',')]
        hosts: Vec<String>,
        /// Replace keys already in DIR (hosts with the old ones are then
        /// refused).
        #[arg(long)]
        force: bool,
    },
}

pub fn run(args: &KeysArgs) -> anyhow::Result<()> {
    match &args.command {
        KeysCommand::Init { dir, hosts, force } => init(dir, hosts, *force),
    }
}

/// Makes the keys directories under `dir`: the coordinator's, and the
/// shared `host` one or, with `hosts`, one per host.
pub fn init(dir: &Path, hosts: &[String], force: bool) -> anyhow::Result<()> {
    super::host_args::check_host_list(hosts)?;
    let sides: Vec<(String, Option<&str>)> = if hosts.is_empty() {
        vec![("host".into(), None)]
    } else {
        hosts
            .iter()
            .map(|h| (format!("host-{h}"), Some(h.as_str())))
            .collect()
    };
    for side in std::iter::once("coordinator").chain(sides.iter().map(|(d, _)| d.as_str())) {
        let existing = dir.join(side).join("key.pem");
        anyhow::ensure!(
            force || !existing.exists(),
            "{} already holds keys: hosts may use them. Give another DIR, or --force to replace them",
            dir.display()
        );
    }
    let ca_key = KeyPair::generate()?;
    let mut ca = CertificateParams::new(Vec::<String>::new())?;
    ca.is_ca = IsCa::Ca(BasicConstraints::Constrained(0));
    ca.key_usages = vec![KeyUsagePurpose::KeyCertSign, KeyUsagePurpose::CrlSign];
    ca.distinguished_name
        .push(DnType::CommonName, "sketchswarm swarm authority");
    let ca_pem = ca.self_signed(&ca_key)?.pem();
    let issuer = Issuer::new(ca, ca_key);
    // The coordinator's common name has a space: no host is named so.
    let mut all = vec![(
        "coordinator".to_string(),
        "sketchswarm coordinator".to_string(),
    )];
    for (side, name) in &sides {
        let common = match name {
            Some(h) => h.to_string(),
            None => "sketchswarm host".into(),
        };
        all.push((side.clone(), common));
    }
    for (side, common_name) in &all {
        let key = KeyPair::generate()?;
        let mut p = CertificateParams::new(vec!["sketchswarm".to_string()])?;
        p.distinguished_name
            .push(DnType::CommonName, common_name.as_str());
        p.key_usages = vec![KeyUsagePurpose::DigitalSignature];
        // Each end is a TLS server when it listens and a client when it
        // connects.
        p.extended_key_usages = vec![
            ExtendedKeyUsagePurpose::ServerAuth,
            ExtendedKeyUsagePurpose::ClientAuth,
        ];
        let cert = p.signed_by(&key, &issuer)?;
        let out = dir.join(side);
        std::fs::create_dir_all(&out)?;
        std::fs::set_permissions(&out, std::fs::Permissions::from_mode(0o700))?;
        write_secret(&out.join("ca.pem"), ca_pem.as_bytes())?;
        write_secret(&out.join("cert.pem"), cert.pem().as_bytes())?;
        write_secret(&out.join("key.pem"), key.serialize_pem().as_bytes())?;
        let _ = std::fs::remove_file(out.join(HOSTS_FILE));
        let _ = std::fs::remove_file(out.join(NAME_FILE));
    }
    if !hosts.is_empty() {
        let list: String = hosts.iter().map(|h| format!("{h}\n")).collect();
        write_secret(&dir.join("coordinator").join(HOSTS_FILE), list.as_bytes())?;
        for h in hosts {
            let out = dir.join(format!("host-{h}"));
            write_secret(&out.join(NAME_FILE), format!("{h}\n").as_bytes())?;
        }
    }
    let d = dir.display();
    if hosts.is_empty() {
        println!(
            "keys written: {d}/coordinator (keep on this machine: run --listen tls/0.0.0.0:7447 --keys {d}/coordinator) \
             and {d}/host (copy to each host: host --connect tls/THIS-MACHINE:7447 --keys DIR)"
        );
    } else {
        let each: Vec<String> = hosts.iter().map(|h| format!("{d}/host-{h}")).collect();
        println!(
            "keys written: {d}/coordinator (keep on this machine: run --listen tls/0.0.0.0:7447 --keys {d}/coordinator) \
             and one directory per host, {} (copy each to its host only: host --connect tls/THIS-MACHINE:7447 --keys DIR; \
             the host's name comes with its keys)",
            each.join(", ")
        );
    }
    Ok(())
}

/// Writes `bytes` to `path`, readable by its owner only.
fn write_secret(path: &Path, bytes: &[u8]) -> anyhow::Result<()> {
    use std::io::Write;
    let _ = std::fs::remove_file(path);
    let mut f = std::fs::OpenOptions::new()
        .write(true)
        .create_new(true)
        .mode(0o600)
        .open(path)
        .map_err(|e| anyhow::anyhow!("cannot write {}: {e}", path.display()))?;
    f.write_all(bytes)?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn init_makes_both_sides_and_refuses_to_overwrite() {
        let dir = tempfile::tempdir().unwrap();
        init(dir.path(), &[], false).unwrap();
        for side in ["coordinator", "host"] {
            let tls = bridge::TlsFiles::open(&dir.path().join(side)).unwrap();
            let key = std::fs::metadata(tls.dir.join("key.pem")).unwrap();
            assert_eq!(key.permissions().mode() & 0o777, 0o600);
        }
        let ca = |s: &str| std::fs::read_to_string(dir.path().join(s).join("ca.pem")).unwrap();
        assert_eq!(ca("coordinator"), ca("host"), "one authority for both");
        let e = init(dir.path(), &[], false).unwrap_err().to_string();
        assert!(e.contains("--force"), "{e}");
        let old = ca("host");
        init(dir.path(), &[], true).unwrap();
        assert_ne!(ca("host"), old, "--force makes a new authority");
        let coordinator = bridge::TlsFiles::open(&dir.path().join("coordinator")).unwrap();
        assert_eq!(coordinator.hosts, None, "one shared host certificate");
    }

    /// The common name of the certificate in `dir`/cert.pem.
    fn common_name(dir: &Path) -> String {
        let pem = std::fs::read(dir.join("cert.pem")).unwrap();
        let (_, pem) = x509_parser::pem::parse_x509_pem(&pem).unwrap();
        let cert = pem.parse_x509().unwrap();
        let cn = cert.subject().iter_common_name().next().unwrap();
        cn.as_str().unwrap().to_string()
    }

    #[test]
    fn init_with_hosts_makes_a_certificate_per_host_named_for_it() {
        let dir = tempfile::tempdir().unwrap();
        let hosts = vec!["b".to_string(), "lab-2".to_string()];
        init(dir.path(), &hosts, false).unwrap();
        let coordinator = bridge::TlsFiles::open(&dir.path().join("coordinator")).unwrap();
        assert_eq!(coordinator.hosts.as_ref(), Some(&hosts));
        for h in &hosts {
            let d = dir.path().join(format!("host-{h}"));
            let tls = bridge::TlsFiles::open(&d).unwrap();
            assert_eq!(tls.name.as_ref(), Some(h));
            assert_eq!(common_name(&d), *h, "the certificate names its host");
        }
        assert!(!dir.path().join("host").exists(), "no shared certificate");
        let e = init(dir.path(), &["x y".into()], true)
            .unwrap_err()
            .to_string();
        assert!(e.contains("x y"), "{e}");
        let e = init(dir.path(), &["b".into(), "b".into()], true)
            .unwrap_err()
            .to_string();
        assert!(e.contains("twice"), "{e}");
    }
}
