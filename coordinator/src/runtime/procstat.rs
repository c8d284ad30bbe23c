//! What the swarm's processes cost, read from Linux's `/proc`: CPU time
//! (for CPU seconds per step) and private memory (for memory per agent).
//!
//! Written by hand: the fields needed are two numbers in `/proc/PID/stat`
//! and a sum over `/proc/PID/smaps`, less code than a dependency such as
//! `procfs` would bring in. On a system without `/proc` every reading is
//! `None` and the report leaves the figure out.

use std::path::Path;

/// CPU time (user + system) of process `pid` so far, seconds.
pub fn cpu_seconds(pid: u32) -> Option<f64> {
    let stat = std::fs::read_to_string(format!("/proc/{pid}/stat")).ok()?;
    parse_cpu_ticks(&stat).map(|ticks| ticks as f64 / clock_ticks_per_second())
}

/// CPU time of several processes together, seconds (those already gone
/// count as zero).
pub fn cpu_seconds_of(pids: &[u32]) -> f64 {
    pids.iter().filter_map(|&p| cpu_seconds(p)).sum()
}

/// utime + stime, in clock ticks, from the text of `/proc/PID/stat`. The
/// command name (field 2) may contain spaces and parentheses, so fields are
/// counted from the last `)`.
fn parse_cpu_ticks(stat: &str) -> Option<u64> {
    let rest = &stat[stat.rfind(')')? + 1..];
    let fields: Vec<&str> = rest.split_whitespace().collect();
    // After the name: state is field 3, so utime (14) and stime (15) are at
    // indices 11 and 12 here.
    let utime: u64 = fields.get(11)?.parse().ok()?;
    let stime: u64 = fields.get(12)?.parse().ok()?;
    Some(utime + stime)
}

fn clock_ticks_per_second() -> f64 {
    // SAFETY: sysconf has no preconditions; it returns -1 on error.
    let hz = unsafe { libc::sysconf(libc::_SC_CLK_TCK) };
    if hz > 0 { hz as f64 } else { 100.0 }
}

/// Private memory of process `pid`, bytes: the resident pages only this
/// process maps (`Private_Clean` + `Private_Dirty` in `/proc/PID/smaps`),
/// not counting shared memory (iceoryx2's segments under `/dev/shm`, SysV
/// segments), which belongs to the swarm and not to one process.
pub fn private_bytes(pid: u32) -> Option<u64> {
    let smaps = std::fs::read_to_string(format!("/proc/{pid}/smaps")).ok()?;
    Some(parse_private_bytes(&smaps))
}

fn parse_private_bytes(smaps: &str) -> u64 {
    let mut total_kib = 0u64;
    let mut shared_mapping = false;
    for line in smaps.lines() {
        let mut words = line.split_whitespace();
        let Some(first) = words.next() else { continue };
        if !first.ends_with(':') {
            // A mapping header: "start-end perms offset dev inode [path]".
            let path = line.split_whitespace().nth(5).unwrap_or("");
            shared_mapping = is_shared_memory(path);
            continue;
        }
        if shared_mapping {
            continue;
        }
        if first == "Private_Clean:" || first == "Private_Dirty:" {
            total_kib += words.next().and_then(|v| v.parse().ok()).unwrap_or(0);
        }
    }
    total_kib * 1024
}

fn is_shared_memory(path: &str) -> bool {
    path.starts_with("/dev/shm/") || path.starts_with("/SYSV") || path.starts_with("/memfd:")
}

/// Mean and maximum private memory over `pids`, MiB (None if none could be
/// read).
pub fn private_mib_mean_max(pids: &[u32]) -> Option<(f64, f64)> {
    let readings: Vec<f64> = pids
        .iter()
        .filter_map(|&p| private_bytes(p))
        .map(|b| b as f64 / (1024.0 * 1024.0))
        .collect();
    if readings.is_empty() {
        return None;
    }
    let mean = readings.iter().sum::<f64>() / readings.len() as f64;
    let max = readings.iter().cloned().fold(0.0, f64::max);
    Some((mean, max))
}

/// Whether `/proc` is there to read.
pub fn available() -> bool {
    Path::new("/proc/self/stat").is_file()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cpu_ticks_survive_a_name_with_spaces_and_parentheses() {
        let stat = "42 (my (odd) name) S 1 42 42 0 -1 4194560 100 0 0 0 7 3 0 0 20 0 1 0";
        assert_eq!(parse_cpu_ticks(stat), Some(10));
        assert_eq!(parse_cpu_ticks("garbage"), None);
    }

    #[test]
    fn shared_memory_is_not_private() {
        let smaps = "\
55d0-55e0 r-xp 00000000 08:01 1234 /usr/bin/agent
Private_Clean:        8 kB
Private_Dirty:        4 kB
7f00-7f10 rw-s 00000000 00:1a 99 /dev/shm/iox2_abc.data
Private_Clean:        0 kB
Private_Dirty:      512 kB
7f20-7f30 rw-p 00000000 00:00 0
Private_Dirty:       16 kB
";
        assert_eq!(parse_private_bytes(smaps), (8 + 4 + 16) * 1024);
    }

    #[test]
    fn this_process_has_cpu_time_and_private_memory() {
        assert!(
            available(),
            "the runtime is built for Linux, which has /proc"
        );
        let me = std::process::id();
        assert!(private_bytes(me).unwrap() > 0);
        assert!(cpu_seconds(me).unwrap() >= 0.0);
    }
}
