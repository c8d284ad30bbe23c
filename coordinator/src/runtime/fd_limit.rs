//! Open files: every iceoryx2 port holds file descriptors, so a swarm of N
//! robots needs a file limit that grows with N, in every process (children
//! inherit the coordinator's limit). Measured on the debug build at N = 20
//! and 100 (docs/scale.md section 6): the sim holds about 12 descriptors
//! per robot plus 35 (its sensor publisher and command subscriber per
//! robot, one tick connection per agent), the coordinator about 6 per
//! robot, an agent 40 whatever N. The
//! coordinator raises its soft limit to the hard limit before it opens
//! anything, and refuses up front, with the number needed and the command
//! that fixes it, when even the hard limit is too low; otherwise iceoryx2
//! would fail half-way with an unrelated-sounding "InternalFailure".
//! `scripts/stress.sh` uses the same two numbers.

/// Descriptors per robot the busiest process (the sim) is given, with
/// headroom over the 12 measured.
pub const PER_ROBOT: u64 = 16;

/// Descriptors the busiest process is given whatever N.
pub const BASE: u64 = 256;

/// Descriptors the busiest process of an N-robot swarm (the sim) needs,
/// with headroom: [`PER_ROBOT`] per robot plus [`BASE`].
pub fn needed(robots: usize) -> u64 {
    PER_ROBOT * robots as u64 + BASE
}

/// Why the swarm cannot have enough open files.
#[derive(Debug, thiserror::Error)]
pub enum FdLimitError {
    #[error(
        "a swarm of {robots} robots needs about {needed} open files per process (the sim holds about 12 per robot), \
         but this shell allows at most {hard} (`ulimit -Hn`). Raise the limit (as root: `ulimit -n {needed}` in the \
         shell that starts the coordinator, or LimitNOFILE={needed} in its systemd unit), or run at most {fits} robots"
    )]
    TooLow {
        robots: usize,
        needed: u64,
        hard: u64,
        fits: u64,
    },
    #[error("cannot read or raise the open-file limit: {0}")]
    Os(std::io::Error),
}

/// Raises this process's soft open-file limit to its hard limit (the
/// children it starts inherit it) and checks that `robots` fit; returns the
/// limit now in force.
pub fn raise_for(robots: usize) -> Result<u64, FdLimitError> {
    let mut lim = libc::rlimit {
        rlim_cur: 0,
        rlim_max: 0,
    };
    // SAFETY: getrlimit(2) writes the struct we pass.
    if unsafe { libc::getrlimit(libc::RLIMIT_NOFILE, &mut lim) } != 0 {
        return Err(FdLimitError::Os(std::io::Error::last_os_error()));
    }
    let need = needed(robots);
    if lim.rlim_max < need {
        return Err(FdLimitError::TooLow {
            robots,
            needed: need,
            hard: lim.rlim_max,
            fits: lim.rlim_max.saturating_sub(BASE) / PER_ROBOT,
        });
    }
    if lim.rlim_cur < lim.rlim_max {
        lim.rlim_cur = lim.rlim_max;
        // SAFETY: setrlimit(2) reads the struct we pass.
        if unsafe { libc::setrlimit(libc::RLIMIT_NOFILE, &lim) } != 0 {
            return Err(FdLimitError::Os(std::io::Error::last_os_error()));
        }
    }
    Ok(lim.rlim_cur)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_need_grows_with_the_swarm_and_the_message_says_what_to_do() {
        assert!(needed(1000) > needed(100));
        assert!(
            needed(100) >= 1235 + 100,
            "the measured sim at N = 100 held 1235"
        );
        assert!(
            needed(1000) <= 20_000,
            "N = 1,000 must fit the 20,000 files of the project's VM"
        );
        let e = FdLimitError::TooLow {
            robots: 1000,
            needed: needed(1000),
            hard: 1024,
            fits: 24,
        };
        let text = e.to_string();
        assert!(text.contains("ulimit -n 16256"), "{text}");
        assert!(text.contains("at most 24 robots"), "{text}");
    }
}
