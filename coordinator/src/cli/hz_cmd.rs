//! `coordinator hz [--swarm S] TOPIC`: how often a service's messages
//! arrive, once per window, as `ros2 topic hz` does.

use super::Ending;
use super::watch_args::{WatchArgs, stop_flag};
use clap::Args;
use serde::Serialize;
use std::io::Write;
use std::sync::atomic::Ordering;
use std::time::{Duration, Instant};

#[derive(Debug, Clone, Args)]
#[command(
    after_help = "Examples:\n  coordinator hz robot/0/pose\n  coordinator hz --swarm run4242 sim/stepped --window 5 --count 3 --json\n\nTimes are when this tool saw each message (it polls every 0.5 ms).\nExit status: 0 after --count reports, 2 on an error (no such swarm or topic), 130 on Ctrl-C."
)]
pub struct HzArgs {
    #[command(flatten)]
    pub watch: WatchArgs,
    /// Seconds per report.
    #[arg(long, default_value_t = 1.0, value_parser = super::values::seconds)]
    pub window: f64,
    /// Stop after this many reports.
    #[arg(long)]
    pub count: Option<u64>,
    /// One JSON object per report instead of text.
    #[arg(long)]
    pub json: bool,
}

/// One window's rate.
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct Rate {
    /// Messages in the window.
    pub messages: usize,
    /// Length of the window, seconds.
    pub window_s: f64,
    /// Messages per second.
    pub hz: f64,
    /// Shortest, longest and standard deviation of the gaps, seconds
    /// (null with fewer than two messages).
    pub min_period_s: Option<f64>,
    pub max_period_s: Option<f64>,
    pub std_period_s: Option<f64>,
}

impl Rate {
    /// The rate of messages seen at `times` (seconds) in a window of
    /// `window_s` seconds.
    pub fn of(times: &[f64], window_s: f64) -> Rate {
        let gaps: Vec<f64> = times.windows(2).map(|w| w[1] - w[0]).collect();
        let (min, max, std) = if gaps.is_empty() {
            (None, None, None)
        } else {
            let n = gaps.len() as f64;
            let mean = gaps.iter().sum::<f64>() / n;
            let var = gaps.iter().map(|g| (g - mean).powi(2)).sum::<f64>() / n;
            (
                gaps.iter().copied().reduce(f64::min),
                gaps.iter().copied().reduce(f64::max),
                Some(var.sqrt()),
            )
        };
        Rate {
            messages: times.len(),
            window_s,
            hz: times.len() as f64 / window_s,
            min_period_s: min,
            max_period_s: max,
            std_period_s: std,
        }
    }

    fn text(&self) -> String {
        let ms = |v: Option<f64>| v.map_or("-".to_string(), |v| format!("{:.1} ms", v * 1e3));
        format!(
            "rate {:.2} Hz  period min {}  max {}  std {}  ({} messages in {:.1} s)",
            self.hz,
            ms(self.min_period_s),
            ms(self.max_period_s),
            ms(self.std_period_s),
            self.messages,
            self.window_s
        )
    }
}

pub fn run(args: &HzArgs) -> anyhow::Result<Ending> {
    let reader = args.watch.open()?;
    let stop = stop_flag()?;
    // The newest sample a late subscriber gets at once is not a rate.
    reader.receive(Duration::ZERO)?;
    let mut out = std::io::stdout().lock();
    let mut reports = 0u64;
    loop {
        let start = Instant::now();
        let mut times = Vec::new();
        while start.elapsed().as_secs_f64() < args.window {
            if stop.load(Ordering::Relaxed) {
                return Ok(Ending::Interrupted);
            }
            for _ in reader.receive(Duration::from_millis(20))? {
                times.push(start.elapsed().as_secs_f64());
            }
        }
        let rate = Rate::of(&times, start.elapsed().as_secs_f64());
        let line = if args.json {
            serde_json::to_string(&rate)?
        } else {
            rate.text()
        };
        if writeln!(out, "{line}").and_then(|()| out.flush()).is_err() {
            return Ok(Ending::Done);
        }
        reports += 1;
        if args.count.is_some_and(|c| reports >= c) {
            return Ok(Ending::Done);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn thirty_messages_a_second_read_as_thirty_hertz() {
        let times: Vec<f64> = (0..30).map(|k| f64::from(k) / 30.0).collect();
        let r = Rate::of(&times, 1.0);
        assert_eq!(r.messages, 30);
        assert!((r.hz - 30.0).abs() < 1e-9);
        assert!((r.min_period_s.unwrap() - 1.0 / 30.0).abs() < 1e-9);
        assert!(r.std_period_s.unwrap() < 1e-9);
        let none = Rate::of(&[0.5], 2.0);
        assert_eq!((none.hz, none.min_period_s), (0.5, None));
    }
}
