//! `netem_wire`: a userspace netem between two network namespaces, for
//! the host tests on kernels without the netem qdisc (`e2e::netem`). It
//! creates TUN device DEV_A in namespace NS_A and DEV_B in NS_B, prints
//! `ready`, then carries every IP packet from one to the other after
//! DELAY_S seconds, dropping each with probability LOSS (0 to 1), both
//! ways, and prints its counts once a second. The devices go when it
//! ends; give them addresses and routes after `ready`.
//!
//! ```text
//! netem_wire NS_A DEV_A NS_B DEV_B DELAY_S LOSS
//! netem_wire ssw-a tun1 ssw-b tun0 0.020 0.01
//! ```

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let usage = "usage: netem_wire NS_A DEV_A NS_B DEV_B DELAY_S LOSS (e.g. 0.020 0.01)";
    if args.len() != 7 {
        eprintln!("{usage}");
        std::process::exit(2);
    }
    let delay = args[5]
        .parse::<f64>()
        .ok()
        .filter(|d| (0.0..10.0).contains(d));
    let loss = args[6]
        .parse::<f64>()
        .ok()
        .filter(|p| (0.0..=1.0).contains(p));
    let (Some(delay), Some(loss)) = (delay, loss) else {
        eprintln!("netem_wire: DELAY_S must be 0 to 10 seconds and LOSS 0 to 1; {usage}");
        std::process::exit(2);
    };
    // Die with the test that started it, however the test ends.
    // SAFETY: prctl with an integer argument.
    unsafe { libc::prctl(libc::PR_SET_PDEATHSIG, libc::SIGKILL) };
    let imp = e2e::netem::Impairment {
        delay: std::time::Duration::from_secs_f64(delay),
        loss,
    };
    if let Err(e) = e2e::netem::run_wire((&args[1], &args[2]), (&args[3], &args[4]), imp) {
        eprintln!("netem_wire: {e}");
        std::process::exit(1);
    }
}
