//! `run --path FILE [--speed V] [--turn-with-path]`: a path for the formed
//! shape to travel along (docs/path.md), read as a drawing's stroke
//! (PNG or JPEG, scaled into the arena like a sketch) or a CSV of
//! waypoints in metres. A scenario file gives the same as `path`,
//! `speed` and `turn_with_path` (crate::scenario).

use anyhow::Context;
use clap::Args;
use planner::scaling::{DEFAULT_MARGIN, PixelToWorkspace};
use planner::sketch::{DecodeLimits, decode};
use planner::travel_path::{Path, path_from_csv, path_from_ink};
use planner::travel_plan::TravelParams;
use std::path::PathBuf;
use swarm_msgs::Arena;
use swarm_msgs::input::read_bounded;

/// A waypoint CSV is at most this long, bytes.
const MAX_CSV_BYTES: u64 = 1 << 20;

/// Speeds the robots can follow: the feedback needs room above the
/// reference under the formation's speed cap (0.15 m/s).
pub const MAX_SPEED: f64 = 0.12;

/// The speed when none is given, m/s.
pub const DEFAULT_SPEED: f64 = 0.1;

#[derive(Debug, Clone, Args)]
pub struct PathArgs {
    /// Once formed, travel along this path: a drawing of one stroke (PNG or
    /// JPEG, scaled into the arena like a sketch) or a CSV of waypoints
    /// `x,y` in metres (a file ending in .csv).
    #[arg(long = "path", value_name = "FILE")]
    pub path: Option<PathBuf>,
    /// How fast the shape travels, m/s (its fastest robot; slower where it
    /// turns). Default 0.1.
    #[arg(long, value_name = "M/S", allow_negative_numbers = true)]
    pub speed: Option<f64>,
    /// Turn the shape with the path's direction (default: keep its
    /// orientation).
    #[arg(long)]
    pub turn_with_path: bool,
    /// The scenario file the path came from, if it did (its keys are
    /// named in messages instead of the flags).
    #[arg(skip)]
    pub scenario: Option<String>,
}

/// The path read and how to follow it.
#[derive(Debug, Clone)]
pub struct Travel {
    pub path: Path,
    pub params: TravelParams,
    /// The file it came from (for the report).
    pub source: String,
}

/// Why a speed cannot be followed, if it cannot.
pub fn check_speed(speed: f64) -> Result<(), String> {
    if speed.is_finite() && speed > 0.0 && speed <= MAX_SPEED {
        return Ok(());
    }
    Err(format!(
        "{speed} m/s cannot be followed: give a speed above 0 and at most {MAX_SPEED} m/s \
         (the robots need room above it, under their 0.15 m/s cap, to hold the shape)"
    ))
}

impl PathArgs {
    /// The speed in force, m/s.
    pub fn speed(&self) -> f64 {
        self.speed.unwrap_or(DEFAULT_SPEED)
    }

    /// How a message names the path: `--path FILE`, or `path = "FILE"
    /// (the scenario S)` when it came from a scenario file or a report.
    pub fn named(&self) -> String {
        let file = self.path.as_deref().unwrap_or(std::path::Path::new(""));
        match &self.scenario {
            Some(origin) => format!(
                "path = {:?} (the scenario {origin})",
                file.display().to_string()
            ),
            None => format!("--path {}", file.display()),
        }
    }

    /// The path to travel, if `--path` was given, checked.
    pub fn travel(&self, arena: &Arena) -> anyhow::Result<Option<Travel>> {
        let Some(file) = &self.path else {
            anyhow::ensure!(
                self.speed.is_none() && !self.turn_with_path,
                "--speed and --turn-with-path say how the shape travels along a path: give \
                 --path FILE too (a drawing of one stroke or a CSV of x,y waypoints)"
            );
            return Ok(None);
        };
        // A scenario's speed was checked as the file was read: a bad one
        // here is the flag's.
        let speed = self.speed();
        check_speed(speed).map_err(|e| anyhow::anyhow!("--speed {e}"))?;
        let csv = file
            .extension()
            .is_some_and(|e| e.eq_ignore_ascii_case("csv"));
        let path = if csv {
            let bytes = read_bounded(file, MAX_CSV_BYTES, "the path CSV")?;
            let text = String::from_utf8(bytes)
                .map_err(|_| anyhow::anyhow!("the path CSV is not text (UTF-8)"))?;
            path_from_csv(&text)
        } else {
            let limits = DecodeLimits::default();
            let bytes = read_bounded(file, limits.max_file_bytes, "the path drawing")?;
            let gray = decode(&bytes, &limits).context("the path drawing")?;
            let fit = PixelToWorkspace::fit(gray.width(), gray.height(), arena, DEFAULT_MARGIN)
                .context("the path drawing")?;
            path_from_ink(&gray, &fit)
        }
        .with_context(|| format!("in {}", self.named()))?;
        Ok(Some(Travel {
            path,
            params: TravelParams {
                speed,
                turn: self.turn_with_path,
                nearer_end_first: !csv,
            },
            source: file.display().to_string(),
        }))
    }
}
