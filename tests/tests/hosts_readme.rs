//! The README's "Two machines" section, word for word, between two
//! network namespaces (as in `hosts.rs`): the commands it gives for
//! machine A run in namespace A, whose address is the README's, and
//! machine B's in namespace B; only `scp` becomes a copy. So the section
//! cannot drift from what works.
//!
//! Root is needed (CI runs as root): without it this test fails.

use e2e::hosts::{robots_of, wait_line};
use e2e::netns::Net;
use e2e::{Guard, serial};
use std::process::{Command, Stdio};
use std::time::Duration;

/// The shell commands of one README section: each ```sh block of the
/// section headed `heading`, its lines joined where they end in `\`.
fn readme_blocks(heading: &str) -> Vec<Vec<String>> {
    let readme = std::fs::read_to_string(e2e::repo_root().join("README.md")).unwrap();
    let start = readme
        .find(heading)
        .unwrap_or_else(|| panic!("README.md has no {heading:?}"));
    let section = &readme[start + heading.len()..];
    let section = &section[..section.find("\n#").unwrap_or(section.len())];
    let mut blocks = Vec::new();
    let mut rest = section;
    while let Some(open) = rest.find("```sh\n") {
        let body = &rest[open + 6..];
        let close = body.find("```").expect("a closed block");
        let joined = body[..close].replace("\\\n", " ");
        blocks.push(
            joined
                .lines()
                .map(|l| l.split_whitespace().collect::<Vec<_>>().join(" "))
                .filter(|l| !l.is_empty())
                .collect(),
        );
        rest = &body[close + 3..];
    }
    blocks
}

/// The README's "Two machines", word for word, between two namespaces:
/// machine A's block in namespace A (192.0.2.1, the README's address
/// for A), machine B's in namespace B, each in a directory of its own
/// with `target/release` pointing at the binaries under test. Only `scp`
/// becomes a copy into B's directory. The run forms the letter and ends
/// with status 0, and the host took 3 of the 7 robots.
#[test]
fn the_readme_two_machines_commands_work_between_namespaces() {
    let _serial = serial();
    let blocks = readme_blocks("### Two machines");
    assert_eq!(blocks.len(), 2, "machine A's and B's: {blocks:?}");
    let net = Net::new(2);
    net.wait_linked();
    let (a_dir, b_dir) = (e2e::scratch("readme_a"), e2e::scratch("readme_b"));
    for dir in [&a_dir, &b_dir] {
        std::fs::create_dir_all(dir.join("target")).unwrap();
        std::os::unix::fs::symlink(e2e::bin_dir(), dir.join("target/release")).unwrap();
        std::os::unix::fs::symlink(e2e::repo_root().join("examples"), dir.join("examples"))
            .unwrap();
    }
    let sh = |ns: &e2e::netns::Ns, dir: &std::path::Path, line: &str| {
        let mut c = ns.command("/bin/sh");
        c.args(["-c", line]).current_dir(dir);
        c
    };
    let mut run = None;
    for line in &blocks[0] {
        if let Some(copy) = line.strip_prefix("scp -r ") {
            let (from, to) = copy.split_once(' ').expect("scp FROM HOST:TO");
            let to = to.split_once(':').expect("HOST:TO").1;
            let ok = Command::new("cp")
                .args(["-r", from])
                .arg(b_dir.join(to))
                .current_dir(&a_dir)
                .status()
                .unwrap();
            assert!(ok.success(), "{line}");
        } else if line.contains(" run ") {
            let mut c = sh(net.hub(), &a_dir, &format!("exec {line}"));
            c.stdout(Stdio::piped()).stderr(Stdio::piped());
            run = Some(Guard::spawn(&mut c));
        } else {
            let out = sh(net.hub(), &a_dir, line).output().unwrap();
            assert!(out.status.success(), "{line}: {out:?}");
        }
    }
    let run = run.expect("machine A's block starts a run");
    assert_eq!(blocks[1].len(), 1, "machine B's block: {:?}", blocks[1]);
    let mut host_cmd = sh(&net.spaces[1], &b_dir, &format!("exec {}", blocks[1][0]));
    host_cmd.stdout(Stdio::null()).stderr(Stdio::piped());
    let b = Guard::spawn(&mut host_cmd);
    let line = wait_line(&b.stderr_lines(), ", robots", Duration::from_secs(60));
    assert!(line.starts_with("host b:"), "{line}");
    assert_eq!(robots_of(&line).len(), 3, "{line}");
    let out = run.wait_output(Duration::from_secs(150));
    let said = format!(
        "{}{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    assert_eq!(out.status.code(), Some(0), "{said}");
    assert!(said.contains("converged: 7 robots"), "{said}");
    assert!(said.contains("graph edges cross hosts"), "{said}");
}
