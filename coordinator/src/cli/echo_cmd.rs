//! `coordinator echo [--swarm S] TOPIC`: a service's messages as they
//! come, one line each (or JSON lines), as `ros2 topic echo` does.

use super::Ending;
use super::watch_args::{WatchArgs, stop_flag};
use clap::Args;
use std::io::Write;
use std::sync::atomic::Ordering;
use std::time::{Duration, Instant};

#[derive(Debug, Clone, Args)]
#[command(
    after_help = "Examples:\n  coordinator echo robot/3/pose\n  coordinator echo --swarm run4242 robot/3/cmd --json --count 10\n  coordinator echo sim/stepped --count 1\n\nExit status: 0 after --count messages, 1 when --timeout passed first, 2 on an error (no such swarm or topic), 130 on Ctrl-C."
)]
pub struct EchoArgs {
    #[command(flatten)]
    pub watch: WatchArgs,
    /// One JSON object per line instead of text.
    #[arg(long)]
    pub json: bool,
    /// Stop after this many messages.
    #[arg(long)]
    pub count: Option<u64>,
    /// Give up after this many seconds without the --count messages.
    #[arg(long, value_parser = super::values::seconds)]
    pub timeout: Option<f64>,
}

pub fn run(args: &EchoArgs) -> anyhow::Result<Ending> {
    let reader = args.watch.open()?;
    let stop = stop_flag()?;
    let start = Instant::now();
    let mut hinted = false;
    let mut printed = 0u64;
    let mut out = std::io::stdout().lock();
    loop {
        if stop.load(Ordering::Relaxed) {
            return Ok(Ending::Interrupted);
        }
        if let Some(t) = args.timeout
            && start.elapsed().as_secs_f64() >= t
        {
            eprintln!("echo: {printed} messages on {} in {t} s", args.watch.topic);
            return Ok(Ending::NotFormed);
        }
        let messages = reader.receive(Duration::from_millis(100))?;
        if messages.is_empty() && printed == 0 && !hinted && start.elapsed().as_secs() >= 3 {
            hinted = true;
            eprintln!(
                "echo: nothing on {} yet (a robot that parked or a sim that is paused publishes nothing)",
                args.watch.topic
            );
        }
        for m in messages {
            let line = if args.json {
                m.to_string()
            } else {
                crate::runtime::topic::text_line(&m)
            };
            // A closed pipe (`| head`) ends the echo quietly.
            if writeln!(out, "{line}").and_then(|()| out.flush()).is_err() {
                return Ok(Ending::Done);
            }
            printed += 1;
            if args.count.is_some_and(|c| printed >= c) {
                return Ok(Ending::Done);
            }
        }
    }
}
