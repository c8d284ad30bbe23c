//! The sketches a batch forms: one file, every PNG/JPEG of a directory, or
//! the bundled ones (`examples/sketches/`, without `grid_dense` and
//! `grid_huge`, stress cases for the extractor and the runtime rather than
//! shapes anyone draws, and without
//! `big_house`, the demo's drawing for the stroke mode, so that the default
//! set stays the one earlier measurements used).

use super::batch::SketchCase;
use planner::sketch::DecodeLimits;
use planner::targets::{TargetParams, sketch_to_targets};
use std::path::{Path, PathBuf};
use swarm_msgs::input::read_bounded;

/// Bundled sketches left out of the default set.
pub const EXCLUDED_BY_DEFAULT: &[&str] = &["grid_dense", "grid_huge", "big_house"];

/// Why the sketches could not be read.
#[derive(Debug, thiserror::Error)]
pub enum SketchesError {
    #[error(
        "cannot find the bundled sketches (looked for examples/sketches in the working directory and in the repository): run from the repository root or pass --sketches DIR"
    )]
    NoBundled,
    #[error(
        "cannot read {path}: {source}. Pass a sketch file or a directory of .png/.jpg sketches"
    )]
    Read {
        path: String,
        source: std::io::Error,
    },
    #[error("{0} holds no .png or .jpg sketch: pass a directory of sketches or one sketch file")]
    Empty(String),
    #[error("the sketch {path}: {message}")]
    Sketch { path: String, message: String },
}

/// The bundled sketch directory: `examples/sketches` under the working
/// directory, else under the repository this binary was built from.
pub fn bundled_dir() -> Result<PathBuf, SketchesError> {
    let here = PathBuf::from("examples/sketches");
    if here.is_dir() {
        return Ok(here);
    }
    let repo = Path::new(env!("CARGO_MANIFEST_DIR")).join("../examples/sketches");
    if repo.is_dir() {
        return Ok(repo);
    }
    Err(SketchesError::NoBundled)
}

fn is_sketch(path: &Path) -> bool {
    path.extension()
        .and_then(|e| e.to_str())
        .is_some_and(|e| matches!(e.to_ascii_lowercase().as_str(), "png" | "jpg" | "jpeg"))
}

/// The sketch files of `path` (a file, or a directory's sketches sorted by
/// name); `None` means the bundled ones without [`EXCLUDED_BY_DEFAULT`].
pub fn sketch_files(path: Option<&Path>) -> Result<Vec<PathBuf>, SketchesError> {
    let (dir, bundled) = match path {
        Some(p) if p.is_file() => return Ok(vec![p.to_path_buf()]),
        Some(p) => (p.to_path_buf(), false),
        None => (bundled_dir()?, true),
    };
    let read_err = |source| SketchesError::Read {
        path: dir.display().to_string(),
        source,
    };
    let mut files: Vec<PathBuf> = std::fs::read_dir(&dir)
        .map_err(read_err)?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| is_sketch(p))
        .filter(|p| {
            !bundled
                || !p
                    .file_stem()
                    .and_then(|s| s.to_str())
                    .is_some_and(|s| EXCLUDED_BY_DEFAULT.contains(&s))
        })
        .collect();
    files.sort();
    if files.is_empty() {
        return Err(SketchesError::Empty(dir.display().to_string()));
    }
    Ok(files)
}

/// Reads every file and extracts its targets with `params` (as `coordinator
/// run` does with the same --robots, --d-min and --arena).
pub fn load_cases(
    files: &[PathBuf],
    params: &TargetParams,
) -> Result<Vec<SketchCase>, SketchesError> {
    files
        .iter()
        .map(|path| {
            let fail = |message: String| SketchesError::Sketch {
                path: path.display().to_string(),
                message,
            };
            let limits = DecodeLimits::default();
            let bytes = read_bounded(path, limits.max_file_bytes, "the sketch")
                .map_err(|e| fail(e.to_string()))?;
            let (_, extraction) =
                sketch_to_targets(&bytes, &limits, params).map_err(|e| fail(e.to_string()))?;
            let name = path
                .file_stem()
                .and_then(|s| s.to_str())
                .unwrap_or("sketch")
                .to_string();
            Ok(SketchCase {
                name,
                targets: extraction.targets,
            })
        })
        .collect()
}
