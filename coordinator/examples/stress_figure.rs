//! Draws the figures of `scripts/stress.sh` from its CSV tables.
//!
//! `cargo run --release -p coordinator --example stress_figure -- TABLE.csv OUT.png [REALTIME.csv REALTIME.png]`
//!
//! TABLE.csv has a header and the columns `n,wall_ms,cpu_ms,bound_ms`;
//! REALTIME.csv has a header and the columns `n,period_p50_us,period_p99_us`.

use anyhow::Context;
use coordinator::figure::realtime_figure::{RealtimeFigure, RealtimePoint, draw_realtime_figure};
use coordinator::figure::stress_figure::{StressFigure, StressPoint, draw_stress_figure};
use std::path::Path;

/// The rows of a CSV file of numbers with a header, each `columns` wide.
fn read_rows(table: &str, columns: &str) -> anyhow::Result<Vec<Vec<f64>>> {
    let text = std::fs::read_to_string(table).with_context(|| format!("cannot read {table}"))?;
    let width = columns.split(',').count();
    let mut rows = Vec::new();
    for (i, line) in text.lines().enumerate().skip(1) {
        let v: Vec<f64> = line
            .split(',')
            .map(|f| f.trim().parse::<f64>())
            .collect::<Result<_, _>>()
            .with_context(|| format!("{table} line {}: not {width} numbers", i + 1))?;
        if v.len() != width {
            anyhow::bail!("{table} line {}: expected {columns}", i + 1);
        }
        rows.push(v);
    }
    Ok(rows)
}

fn main() -> anyhow::Result<()> {
    let args: Vec<String> = std::env::args().collect();
    let (table, out, realtime) = match args.as_slice() {
        [_, table, out] => (table, out, None),
        [_, table, out, rt, rt_out] => (table, out, Some((rt, rt_out))),
        _ => anyhow::bail!("usage: stress_figure TABLE.csv OUT.png [REALTIME.csv REALTIME.png]"),
    };
    let points: Vec<StressPoint> = read_rows(table, "n,wall_ms,cpu_ms,bound_ms")?
        .into_iter()
        .map(|v| StressPoint {
            n: v[0],
            wall_ms: v[1],
            cpu_ms: v[2],
            bound_ms: v[3],
        })
        .collect();
    let fig = StressFigure {
        points: &points,
        title: "Cost of one lockstep step against the number of agent processes (2 cores)".into(),
    };
    draw_stress_figure(&fig, Path::new(out))?;
    println!("wrote {out}");
    if let Some((rt, rt_out)) = realtime {
        let points: Vec<RealtimePoint> = read_rows(rt, "n,period_p50_us,period_p99_us")?
            .into_iter()
            .map(|v| RealtimePoint {
                n: v[0],
                p50_ms: v[1] / 1000.0,
                p99_ms: v[2] / 1000.0,
            })
            .collect();
        let fig = RealtimeFigure {
            points: &points,
            title: "Realtime at 30 Hz: the sim's step period against the number of agent processes (2 cores)".into(),
        };
        draw_realtime_figure(&fig, Path::new(rt_out))?;
        println!("wrote {rt_out}");
    }
    Ok(())
}
