//! `coordinator keys init DIR`: the files mutual TLS between a coordinator
//! and its hosts needs (runtime hosts, `bridge/src/security.rs`). A fresh
//! certificate authority signs two certificates, then its private key is
//! dropped: no one can sign another one later, and `keys init` again makes
//! a new, unrelated set.
//!
//! - `DIR/coordinator/`: for `run --listen tls/... --keys DIR/coordinator`;
//! - `DIR/host/`: to copy to each host, `host --keys DIR`.
//!
//! Each holds `ca.pem`, `cert.pem` and `key.pem` (mode 0600). ECDSA P-256
//! keys, made with `rcgen`.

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
    /// Make DIR/coordinator and DIR/host: a new authority and a
    /// certificate for each side.
    Init {
        /// Where to write them (created; must not hold keys already).
        dir: PathBuf,
        /// Replace keys already in DIR (hosts with the old ones are then
        /// refused).
        #[arg(long)]
        force: bool,
    },
}

pub fn run(args: &KeysArgs) -> anyhow::Result<()> {
    match &args.command {
        KeysCommand::Init { dir, force } => init(dir, *force),
    }
}

/// Makes the two keys directories under `dir`.
pub fn init(dir: &Path, force: bool) -> anyhow::Result<()> {
    for side in ["coordinator", "host"] {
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
    for side in ["coordinator", "host"] {
        let key = KeyPair::generate()?;
        let mut p = CertificateParams::new(vec!["sketchswarm".to_string()])?;
        p.distinguished_name
            .push(DnType::CommonName, format!("sketchswarm {side}"));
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
    }
    println!(
        "keys written: {0}/coordinator (keep on this machine: run --listen tls/0.0.0.0:7447 --keys {0}/coordinator) \
         and {0}/host (copy to each host: host --connect tls/THIS-MACHINE:7447 --keys DIR)",
        dir.display()
    );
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
        init(dir.path(), false).unwrap();
        for side in ["coordinator", "host"] {
            let tls = bridge::TlsFiles::open(&dir.path().join(side)).unwrap();
            let key = std::fs::metadata(tls.dir.join("key.pem")).unwrap();
            assert_eq!(key.permissions().mode() & 0o777, 0o600);
        }
        let ca = |s: &str| std::fs::read_to_string(dir.path().join(s).join("ca.pem")).unwrap();
        assert_eq!(ca("coordinator"), ca("host"), "one authority for both");
        let e = init(dir.path(), false).unwrap_err().to_string();
        assert!(e.contains("--force"), "{e}");
        let old = ca("host");
        init(dir.path(), true).unwrap();
        assert_ne!(ca("host"), old, "--force makes a new authority");
    }
}
