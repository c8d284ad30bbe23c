//! Options shared by the subcommands that read a sketch.

use crate::plan::formation::{FormationParams, LawChoice};
use crate::plan::graph::{GraphKind, GraphParams};
use crate::plan::sketch::{DecodeLimits, load};
use crate::plan::targets::{Extraction, TargetParams, extract_targets};
use crate::plan::workspace::Workspace;
use anyhow::Context;
use clap::Args;
use std::path::PathBuf;

/// How a sketch becomes targets and a formation.
#[derive(Debug, Clone, Args)]
pub struct SketchArgs {
    /// The sketch: a PNG or JPEG, dark strokes on a light background.
    #[arg(long)]
    pub sketch: PathBuf,
    /// Robots available (N): at most this many targets.
    #[arg(long, default_value_t = 20)]
    pub robots: usize,
    /// Minimum distance between targets, metres (the paper's 0.35).
    #[arg(long, default_value_t = 0.35, allow_negative_numbers = true)]
    pub d_min: f64,
    /// Arena width and height, metres (centred at the origin).
    #[arg(long, num_args = 2, value_names = ["WIDTH", "HEIGHT"], default_values_t = [3.2, 2.0])]
    pub arena: Vec<f64>,
    /// Formation graph: delaunay, delaunay-knn, complete, bounded-degree.
    #[arg(long, default_value = "bounded-degree")]
    pub graph: GraphKind,
    /// Control method: guarded (default) or paper.
    #[arg(long, value_enum, default_value_t = LawChoice::Guarded)]
    pub law: LawChoice,
    /// Gaussian scale of the edge detector, pixels.
    #[arg(long)]
    pub sigma: Option<f32>,
}

impl SketchArgs {
    pub fn arena(&self) -> [f64; 2] {
        [self.arena[0], self.arena[1]]
    }

    /// Checks the numbers a user can get wrong before anything starts.
    pub fn validate(&self) -> anyhow::Result<()> {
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
        let [w, h] = self.arena();
        let mut p = TargetParams {
            d_min: self.d_min,
            max_targets: self.robots,
            workspace: Workspace::new(w, h, Workspace::default().margin)?,
            ..TargetParams::default()
        };
        if let Some(s) = self.sigma {
            p.sigma = s;
        }
        Ok(p)
    }

    pub fn formation_params(&self) -> FormationParams {
        FormationParams {
            law: self.law,
            graph: GraphParams::with_kind(self.graph),
            arena: self.arena(),
            ..FormationParams::default()
        }
    }

    /// Reads the sketch and extracts its targets.
    pub fn extract(&self) -> anyhow::Result<(image::GrayImage, Extraction)> {
        self.validate()?;
        let gray = load(&self.sketch, &DecodeLimits::default())
            .with_context(|| format!("cannot read the sketch {}", self.sketch.display()))?;
        self.extract_from(gray)
    }

    /// Extracts the targets of an already decoded sketch.
    pub fn extract_from(
        &self,
        gray: image::GrayImage,
    ) -> anyhow::Result<(image::GrayImage, Extraction)> {
        self.validate()?;
        let extraction = extract_targets(&gray, &self.target_params()?)
            .with_context(|| format!("in the sketch {}", self.sketch.display()))?;
        Ok((gray, extraction))
    }
}
