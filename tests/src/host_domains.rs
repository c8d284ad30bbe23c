//! The iceoryx2 domains that hosts leave behind in `/dev/shm`. A host
//! (`coordinator host`) runs each swarm's agents in a domain of its own,
//! `<swarm>-h-<host>`: a root directory `/dev/shm/sketchswarm/d/<domain>/`
//! and shared-memory files `/dev/shm/ioxd_<domain>_*`. A host removes them
//! when it lets a swarm go, but the tests end their hosts with SIGKILL (a
//! [`crate::Guard`] kills its process group), which leaves them: a hundred
//! files or so per host per test, thousands after a few runs.
//!
//! [`remove_dead`] removes every host domain that nothing uses any more:
//! no process names it (`--domain DOMAIN`, as the host's agents and bridge
//! are started) and none of its iceoryx2 nodes lives. A domain in use by a
//! run still alive (another test binary's, or a user's host) is left
//! alone. [`crate::netns::Net`] calls it when it is made (the leftovers of
//! earlier runs) and when it is dropped (the test's own, after its guards
//! killed its processes).

use iceoryx2::prelude::*;
use std::time::Duration;
use swarm_msgs::ipc::{self, Svc};

/// The directory of the named domains' roots.
const ROOTS: &str = "/dev/shm/sketchswarm/d";

/// Whether `domain` is one a host makes (`<swarm>-h-<host>`).
pub fn is_host_domain(domain: &str) -> bool {
    domain
        .split_once("-h-")
        .is_some_and(|(swarm, host)| !swarm.is_empty() && !host.is_empty())
}

/// The domain a shared-memory file `ioxd_<domain>_<40 hex>...` belongs to.
fn domain_of_file(name: &str) -> Option<&str> {
    let rest = name.strip_prefix("ioxd_")?;
    // iceoryx2 follows the prefix with a 40-digit hex hash, then `_`/`.`.
    (0..rest.len())
        .filter(|&i| rest.as_bytes()[i] == b'_')
        .find_map(|i| {
            let hash = rest.get(i + 1..i + 41)?;
            hash.bytes()
                .all(|b| b.is_ascii_hexdigit())
                .then(|| &rest[..i])
        })
}

/// Every host domain with files in `/dev/shm`, by name.
pub fn host_domains() -> Vec<String> {
    let mut out: Vec<String> = Vec::new();
    if let Ok(dir) = std::fs::read_dir(ROOTS) {
        out.extend(
            dir.flatten()
                .map(|e| e.file_name().to_string_lossy().into_owned()),
        );
    }
    if let Ok(dir) = std::fs::read_dir("/dev/shm") {
        out.extend(
            dir.flatten().filter_map(|e| {
                domain_of_file(&e.file_name().to_string_lossy()).map(str::to_string)
            }),
        );
    }
    out.retain(|d| is_host_domain(d));
    out.sort();
    out.dedup();
    out
}

/// The files of `domain` in `/dev/shm` (its root directory counts as one).
pub fn files_of(domain: &str) -> usize {
    let root = std::path::Path::new(ROOTS).join(domain).exists() as usize;
    let prefix = ipc::domain_prefix(Some(domain));
    let shm = std::fs::read_dir("/dev/shm").map_or(0, |dir| {
        dir.flatten()
            .filter(|e| e.file_name().to_string_lossy().starts_with(&prefix))
            .count()
    });
    root + shm
}

/// Whether anything uses `domain`: a process started with `--domain
/// DOMAIN`, or an iceoryx2 node of it that is not dead (alive, or one whose
/// state cannot be told, as while it is being made).
pub fn in_use(domain: &str) -> bool {
    if crate::procs::processes()
        .iter()
        .any(|p| p.has("--domain", domain))
    {
        return true;
    }
    let mut used = false;
    let _ = Node::<Svc>::list(&ipc::config(Some(domain)), |state| {
        if !matches!(state, NodeState::Dead(_)) {
            used = true;
            return CallbackProgression::Stop;
        }
        CallbackProgression::Continue
    });
    used
}

/// Removes every host domain nothing uses (see the module); first waits up
/// to `wait` for those whose name holds `owner` (this test process's id,
/// which the tests' swarm names carry) to fall out of use, as the processes
/// a guard killed finish dying. Returns the domains removed.
pub fn remove_dead(owner: Option<&str>, wait: Duration) -> Vec<String> {
    if let Some(owner) = owner {
        crate::wait_until(wait, || {
            host_domains()
                .iter()
                .filter(|d| d.contains(owner))
                .all(|d| !in_use(d))
        });
    }
    let mut removed = Vec::new();
    for d in host_domains() {
        if !in_use(&d) && ipc::remove_domain(&d).is_ok() {
            removed.push(d);
        }
    }
    removed
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn host_domains_and_their_files_are_told_apart() {
        assert!(is_host_domain("hla123-h-b"));
        assert!(!is_host_domain("run-b") && !is_host_domain("-h-b"));
        let hash = "9204dd183d1c4d8e1ff592a30766ffa6765aa8b5";
        assert_eq!(
            domain_of_file(&format!("ioxd_a_b-h-c_{hash}_node.0_10_0.global_mgmt")),
            Some("a_b-h-c")
        );
        assert_eq!(domain_of_file(&format!("iox2_{hash}_x")), None);
        assert_eq!(domain_of_file("ioxd_short_abc"), None);
    }
}
