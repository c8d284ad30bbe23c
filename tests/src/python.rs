//! Python agents for the tests: the venv's Python (checked to import
//! iceoryx2 0.10.0; a test without it fails, never skips), the `--agent-cmd`
//! of an example, and the processes a command started.

use crate::repo_root;
use std::path::PathBuf;
use std::process::Command;

/// The Python that runs the agents, checked to import iceoryx2 0.10.0.
pub fn python() -> PathBuf {
    let path = std::env::var_os("SKETCHSWARM_PYTHON")
        .map(PathBuf::from)
        .unwrap_or_else(|| repo_root().join(".venv/bin/python"));
    assert!(
        path.is_file(),
        "no Python for the Python agents at {}: run examples/python/setup_venv.sh (scripts/test.sh \
         does; it needs python3-venv and PyPI), or set SKETCHSWARM_PYTHON to a python with \
         iceoryx2==0.10.0 installed",
        path.display()
    );
    let out = Command::new(&path)
        .args([
            "-c",
            "import importlib.metadata as m; import iceoryx2; print(m.version('iceoryx2'))",
        ])
        .output()
        .expect("the Python starts");
    let version = String::from_utf8_lossy(&out.stdout).trim().to_string();
    assert!(
        out.status.success() && version == "0.10.0",
        "{} cannot import iceoryx2 0.10.0 (found {version:?}; {}): run examples/python/setup_venv.sh",
        path.display(),
        String::from_utf8_lossy(&out.stderr)
    );
    path
}

/// `--agent-cmd` for the example `examples/python/NAME`.
pub fn agent_cmd(name: &str) -> String {
    format!(
        "{} {}",
        python().display(),
        repo_root().join("examples/python").join(name).display()
    )
}

/// Pids of the live processes whose environment holds
/// `SKETCHSWARM_SWARM=swarm` (and `SKETCHSWARM_ROBOT=k` when given): the
/// processes `--agent-cmd` started.
pub fn command_agents(swarm: &str, k: Option<usize>) -> Vec<u32> {
    let mut out = Vec::new();
    for entry in std::fs::read_dir("/proc").unwrap().flatten() {
        let Ok(pid) = entry.file_name().to_string_lossy().parse::<u32>() else {
            continue;
        };
        let Ok(env) = std::fs::read(entry.path().join("environ")) else {
            continue;
        };
        let vars: Vec<&[u8]> = env.split(|b| *b == 0).collect();
        let has = |s: &str| vars.contains(&s.as_bytes());
        let zombie = std::fs::read_to_string(entry.path().join("stat"))
            .is_ok_and(|s| s.split(") ").nth(1).is_some_and(|s| s.starts_with('Z')));
        if !zombie
            && has(&format!("SKETCHSWARM_SWARM={swarm}"))
            && k.is_none_or(|k| has(&format!("SKETCHSWARM_ROBOT={k}")))
        {
            out.push(pid);
        }
    }
    out
}

/// The program a pid runs, as its command line says.
pub fn cmdline(pid: u64) -> String {
    String::from_utf8_lossy(&std::fs::read(format!("/proc/{pid}/cmdline")).unwrap_or_default())
        .replace('\0', " ")
}
