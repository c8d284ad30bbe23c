//! The options of every subcommand that turns a sketch into a formation
//! (`plan`, `run`, `demo`), and the one way they reach the planner.

use anyhow::Context;
use clap::Args;
use image::GrayImage;
use planner::formation::FormationParams;
use planner::graph::{GraphKind, GraphParams};
use planner::scaling::DEFAULT_MARGIN;
use planner::sketch::DecodeLimits;
use planner::targets::{Extraction, TargetMode, TargetParams, sketch_to_targets};
use std::path::PathBuf;
use swarm_msgs::cli::ArenaArg;
use swarm_msgs::input::read_bounded;
use swarm_msgs::{Arena, Law};

/// How a sketch becomes targets and a formation.
#[derive(Debug, Clone, Args)]
pub struct SketchArgs {
    /// The sketch: a PNG or JPEG, dark strokes on a light background (or
    /// give --text). `run` takes it more than once for a storyboard: the
    /// frames in order (docs/storyboard.md).
    #[arg(
        long = "sketch",
        id = "sketch",
        value_name = "FILE",
        conflicts_with = "text"
    )]
    pub sketches: Vec<PathBuf>,
    /// Typed text instead of a sketch, set in the bundled font as large as
    /// the canvas allows (`\n` breaks lines), e.g. --text "GT"; more than
    /// once for a storyboard of texts (`run`).
    #[arg(long = "text", id = "text", value_name = "TEXT")]
    pub texts: Vec<String>,
    /// Robots available (N): at most this many targets.
    #[arg(long, default_value_t = 20)]
    pub robots: usize,
    /// Minimum distance between targets, metres (the paper's 0.35).
    #[arg(long, default_value_t = 0.35, allow_negative_numbers = true)]
    pub d_min: f64,
    #[command(flatten)]
    pub arena: ArenaArg,
    /// Formation graph.
    #[arg(long, value_enum, default_value_t = GraphKind::BoundedDegree)]
    pub graph: GraphKind,
    /// Control method: guarded (the shape placed with the assignment, never
    /// mirrored) or paper (the paper's).
    #[arg(long, value_enum, default_value_t = Law::Guarded)]
    pub law: Law,
    /// Gaussian scale of the edge detector, pixels.
    #[arg(long)]
    pub sigma: Option<f32>,
    /// Place the shape by shifting it only (rotation 0): it forms with the
    /// orientation it was drawn in (guarded law).
    #[arg(long)]
    pub upright: bool,
    /// Targets: corners (the paper's) or strokes (the corners, then points
    /// along the strokes, d_min apart, up to N).
    #[arg(long, value_enum, default_value_t = TargetMode::Corners)]
    pub targets: TargetMode,
}

impl SketchArgs {
    /// The arena, checked.
    pub fn arena(&self) -> anyhow::Result<Arena> {
        self.arena.arena().context("in --arena")
    }

    /// Checks the numbers a user can get wrong before anything starts.
    pub fn validate(&self) -> anyhow::Result<()> {
        anyhow::ensure!(
            !self.texts.is_empty() || !self.sketches.is_empty(),
            "no drawing: give --sketch FILE (a PNG or JPEG) or --text TEXT"
        );
        anyhow::ensure!(
            self.robots >= 1,
            "--robots must be at least 1 (it is the number of robots available)"
        );
        anyhow::ensure!(
            self.robots <= swarm_msgs::limits::MAX_ROBOTS,
            "--robots {} is more than the {} this build supports",
            self.robots,
            swarm_msgs::limits::MAX_ROBOTS
        );
        anyhow::ensure!(
            self.d_min.is_finite() && self.d_min > 0.0,
            "--d-min must be a positive distance in metres (the paper uses 0.35), not {}",
            self.d_min
        );
        Ok(())
    }

    pub fn target_params(&self) -> anyhow::Result<TargetParams> {
        let mut p = TargetParams {
            d_min: self.d_min,
            max_targets: self.robots,
            arena: self.arena()?,
            margin: DEFAULT_MARGIN,
            mode: self.targets,
            ..TargetParams::default()
        };
        if let Some(s) = self.sigma {
            p.sigma = s;
        }
        Ok(p)
    }

    pub fn formation_params(&self) -> anyhow::Result<FormationParams> {
        Ok(FormationParams {
            law: self.law,
            graph: GraphParams::with_kind(self.graph),
            arena: self.arena()?,
            upright: self.upright,
            ..FormationParams::default()
        })
    }

    /// Reads the sketch file (bounded: a device, a FIFO or a file above the
    /// decode limit is refused) and extracts its targets.
    pub fn extract(&self) -> anyhow::Result<(GrayImage, Extraction)> {
        self.extract_from(&self.read()?)
    }

    /// The sketch file's bytes, read within the decoder's file-size limit;
    /// for `--text`, the text set on a canvas, as PNG. One drawing only:
    /// a storyboard is read frame by frame ([`SketchArgs::frames`]).
    pub fn read(&self) -> anyhow::Result<Vec<u8>> {
        self.validate()?;
        anyhow::ensure!(
            self.frame_count() == 1,
            "{} drawings given ({}), but this takes one: give --sketch FILE or --text TEXT once \
             (`coordinator run` forms several as a storyboard)",
            self.frame_count(),
            self.source()
        );
        if let Some(text) = self.texts.first() {
            let img = planner::text::render_text(text).context("in --text")?;
            let mut png = Vec::new();
            img.write_to(&mut std::io::Cursor::new(&mut png), image::ImageFormat::Png)?;
            return Ok(png);
        }
        let limits = DecodeLimits::default();
        let Some(path) = self.sketches.first() else {
            anyhow::bail!("no drawing: give --sketch FILE (a PNG or JPEG) or --text TEXT");
        };
        Ok(read_bounded(path, limits.max_file_bytes, "the sketch")?)
    }

    /// How many drawings are given (more than one: a storyboard).
    pub fn frame_count(&self) -> usize {
        self.sketches.len() + self.texts.len()
    }

    /// One copy of these options per drawing, in order: the frames of a
    /// storyboard (one frame for one drawing).
    pub fn frames(&self) -> Vec<SketchArgs> {
        let one = |sketches: Vec<PathBuf>, texts: Vec<String>| SketchArgs {
            sketches,
            texts,
            ..self.clone()
        };
        self.sketches
            .iter()
            .map(|p| one(vec![p.clone()], Vec::new()))
            .chain(self.texts.iter().map(|t| one(Vec::new(), vec![t.clone()])))
            .collect()
    }

    /// What the drawing is, for messages: the file or the text (all of
    /// them, for a storyboard).
    pub fn source(&self) -> String {
        let all: Vec<String> = self
            .texts
            .iter()
            .map(|t| format!("--text {t:?}"))
            .chain(self.sketches.iter().map(|p| p.display().to_string()))
            .collect();
        if all.is_empty() {
            "(none given)".to_string()
        } else {
            all.join(", ")
        }
    }

    /// Extracts the targets of a sketch given as PNG or JPEG bytes.
    pub fn extract_from(&self, bytes: &[u8]) -> anyhow::Result<(GrayImage, Extraction)> {
        self.validate()?;
        sketch_to_targets(bytes, &DecodeLimits::default(), &self.target_params()?)
            .with_context(|| format!("in the sketch {}", self.source()))
    }
}
