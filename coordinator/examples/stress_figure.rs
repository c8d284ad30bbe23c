//! Draws the figure of `scripts/stress.sh` from its CSV table.
//!
//! `cargo run --release -p coordinator --example stress_figure -- TABLE.csv OUT.png`
//!
//! The CSV has a header and the columns `n,wall_ms,cpu_ms,bound_ms`.

use anyhow::Context;
use coordinator::figure::stress_figure::{StressFigure, StressPoint, draw_stress_figure};
use std::path::Path;

fn main() -> anyhow::Result<()> {
    let args: Vec<String> = std::env::args().collect();
    let [_, table, out] = args.as_slice() else {
        anyhow::bail!("usage: stress_figure TABLE.csv OUT.png");
    };
    let text = std::fs::read_to_string(table).with_context(|| format!("cannot read {table}"))?;
    let mut points = Vec::new();
    for (i, line) in text.lines().enumerate().skip(1) {
        let v: Vec<f64> = line
            .split(',')
            .map(|f| f.trim().parse::<f64>())
            .collect::<Result<_, _>>()
            .with_context(|| format!("{table} line {}: not four numbers", i + 1))?;
        let [n, wall_ms, cpu_ms, bound_ms] = v[..] else {
            anyhow::bail!("{table} line {}: expected n,wall_ms,cpu_ms,bound_ms", i + 1);
        };
        points.push(StressPoint {
            n,
            wall_ms,
            cpu_ms,
            bound_ms,
        });
    }
    let fig = StressFigure {
        points: &points,
        title: "Cost of one lockstep step against the number of agent processes (2 cores)".into(),
    };
    draw_stress_figure(&fig, Path::new(out))?;
    println!("wrote {out}");
    Ok(())
}
