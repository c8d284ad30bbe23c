//! Nothing of a run is left on the machine afterwards: a run whose agents
//! sit partly in a second iceoryx2 domain (`--remote`) removes that
//! domain's shared memory and its root directory when it ends.

use e2e::{assert_success, letter_a, run_report, serial};
use std::time::Duration;

/// Files under /dev/shm belonging to `domain`: its shared memory and its
/// iceoryx2 root directory.
fn domain_files(domain: &str) -> Vec<String> {
    let prefix = format!("ioxd_{domain}_");
    let mut files: Vec<String> = std::fs::read_dir("/dev/shm")
        .expect("/dev/shm is readable")
        .flatten()
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .filter(|n| n.starts_with(&prefix))
        .collect();
    let root = swarm_msgs::ipc::domain_root(domain);
    if std::path::Path::new(&root).exists() {
        files.push(root);
    }
    files
}

#[test]
fn a_run_with_remote_agents_leaves_no_file_of_its_second_domain() {
    let _serial = serial();
    let swarm = format!("leftover{}", std::process::id());
    let domain = format!("{swarm}-b");
    let (r, out) = run_report(
        "leftovers",
        &[
            "--sketch",
            &letter_a(),
            "--robots",
            "7",
            "--remote",
            "1,4,5",
            "--swarm",
            &swarm,
        ],
        Duration::from_secs(120),
    );
    assert_success(&out);
    assert_eq!(r["converged"], true, "{r:#}");
    let left = domain_files(&domain);
    assert!(left.is_empty(), "the run left {left:?} behind");
}
