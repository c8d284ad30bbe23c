//! Figures written by the `coordinator` command: the planning pipeline
//! ([`plan_figure`], like Fig. 1 of the paper) and the converged formation
//! ([`run_figure`]).
//!
//! Both are drawn with `plotters` into memory and written as PNG or SVG
//! (chosen by the file extension; `-` is a PNG on standard output), through
//! [`crate::output`]: a regular file is replaced atomically, so an
//! interrupted run or a full disk never leaves a half-written picture under
//! the real name.
//! Text uses the bundled DejaVu Sans (`assets/fonts/`), so no system font
//! library is needed.

#[cfg(test)]
mod check;
pub(crate) mod metric;
pub mod plan_figure;
mod raster;
pub mod realtime_figure;
pub mod run_figure;
pub mod stress_figure;

pub use plan_figure::{PlanFigure, draw_plan_figure};
pub use run_figure::{RunFigure, draw_run_figure, run_figure_image};

use crate::output::WriteError;
use plotters::coord::Shift;
use plotters::prelude::*;
use std::io::{self, Write};
use std::path::{Path, PathBuf};
use std::sync::OnceLock;
use swarm_msgs::{Arena, Edge};

/// Why a figure could not be written.
#[derive(Debug, thiserror::Error)]
pub enum FigureError {
    /// The file (or its temporary sibling) could not be created, written
    /// or renamed.
    #[error(transparent)]
    Write(#[from] WriteError),
    /// `plotters` failed while drawing.
    #[error("cannot draw the figure {}: {message}; this is a bug, please report it", path.display())]
    Draw {
        /// The figure's final path.
        path: PathBuf,
        /// The drawing library's message.
        message: String,
    },
    /// The file name does not end in `.png` or `.svg`.
    #[error(
        "cannot write the figure {}: unsupported file type; give a file name ending in .png or .svg",
        path.display()
    )]
    UnsupportedExtension {
        /// The path as given.
        path: PathBuf,
    },
    /// The data handed to the figure is inconsistent (NaN, mismatched
    /// lengths, indices out of range).
    #[error(
        "cannot draw the figure {}: {problem}; the plan or run that produced it is faulty, please report it",
        path.display()
    )]
    InvalidData {
        /// The figure's final path.
        path: PathBuf,
        /// What is wrong with the data.
        problem: String,
    },
}

/// Output format, from the file extension.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Format {
    Png,
    Svg,
}

impl Format {
    /// The format named by `path`'s extension (case-insensitive); PNG for
    /// standard output (`-`).
    pub(crate) fn of(path: &Path) -> Result<Self, FigureError> {
        if crate::output::is_stdout(path) {
            return Ok(Self::Png);
        }
        let ext = path
            .extension()
            .and_then(|e| e.to_str())
            .map(str::to_ascii_lowercase);
        match ext.as_deref() {
            Some("png") => Ok(Self::Png),
            Some("svg") => Ok(Self::Svg),
            _ => Err(FigureError::UnsupportedExtension { path: path.into() }),
        }
    }
}

/// How grayscale images are put on the canvas: PNG canvases take a bitmap
/// blit; the SVG backend (built without its `image` feature) would write one
/// `<rect>` per pixel, so there images go as horizontal runs of equal grey.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum RasterMode {
    Blit,
    Runs,
}

/// A figure that can be drawn on any `plotters` backend.
pub(crate) trait Figure {
    /// Canvas size in pixels.
    fn size(&self) -> (u32, u32);
    /// Draw everything on `root` (already filled white). Errors are the
    /// drawing library's messages.
    fn draw<DB: DrawingBackend>(
        &self,
        root: &DrawingArea<DB, Shift>,
        raster: RasterMode,
    ) -> Result<(), String>;
}

/// Turn a `plotters` error into the message carried by [`FigureError::Draw`].
pub(crate) fn draw_err<E: std::error::Error + Send + Sync>(
    e: plotters::drawing::DrawingAreaErrorKind<E>,
) -> String {
    e.to_string()
}

/// The bundled font, registered with plotters once per process.
static FONT_BYTES: &[u8] = include_bytes!("../../../assets/fonts/DejaVuSans.ttf");

/// Register DejaVu Sans as plotters' "sans-serif" (once); false if the
/// bundled font could not be parsed.
fn ensure_font() -> bool {
    static REGISTERED: OnceLock<bool> = OnceLock::new();
    *REGISTERED.get_or_init(|| {
        plotters::style::register_font("sans-serif", FontStyle::Normal, FONT_BYTES).is_ok()
    })
}

/// Checks before a long run that a figure can be written to `path`: a known
/// extension, a directory that takes a new file.
pub fn check_path(path: &Path) -> Result<(), FigureError> {
    Format::of(path)?;
    crate::output::check(path, "the figure")?;
    Ok(())
}

/// Draw `fig` and write it to `path` (PNG or SVG by extension) through
/// [`crate::output::write_with`].
pub(crate) fn render(fig: &impl Figure, path: &Path) -> Result<(), FigureError> {
    let format = Format::of(path)?;
    let draw_error = |message: String| FigureError::Draw {
        path: path.into(),
        message,
    };
    if !ensure_font() {
        return Err(draw_error("the bundled font could not be read".into()));
    }
    let (w, h) = fig.size();
    match format {
        Format::Png => {
            let rgb = rasterize(fig).map_err(draw_error)?;
            write_atomically(path, format, |out| {
                use image::ImageEncoder;
                image::codecs::png::PngEncoder::new(out)
                    .write_image(&rgb, w, h, image::ExtendedColorType::Rgb8)
                    .map_err(io::Error::other)
            })
        }
        Format::Svg => {
            let mut svg = String::new();
            {
                let root = SVGBackend::with_string(&mut svg, (w, h)).into_drawing_area();
                root.fill(&WHITE).map_err(draw_err).map_err(draw_error)?;
                fig.draw(&root, RasterMode::Runs).map_err(draw_error)?;
                root.present().map_err(draw_err).map_err(draw_error)?;
            }
            write_atomically(path, format, |out| out.write_all(svg.as_bytes()))
        }
    }
}

/// Draws `fig` into memory: its RGB pixels, row by row, at [`Figure::size`]
/// (the PNG's pixels; also the frames of `coordinator replay --video`).
pub(crate) fn rasterize(fig: &impl Figure) -> Result<Vec<u8>, String> {
    if !ensure_font() {
        return Err("the bundled font could not be read".into());
    }
    let (w, h) = fig.size();
    let mut rgb = vec![255u8; w as usize * h as usize * 3];
    {
        let root = BitMapBackend::with_buffer(&mut rgb, (w, h)).into_drawing_area();
        root.fill(&WHITE).map_err(draw_err)?;
        fig.draw(&root, RasterMode::Blit)?;
        root.present().map_err(draw_err)?;
    }
    Ok(rgb)
}

/// Writes the figure's bytes (see [`crate::output`]).
fn write_atomically(
    path: &Path,
    _format: Format,
    write: impl FnOnce(&mut dyn Write) -> io::Result<()>,
) -> Result<(), FigureError> {
    Ok(crate::output::write_with(path, "the figure", write)?)
}

/// The problem with the first non-finite value among `values`, if any.
pub(crate) fn check_finite<'a>(
    what: &str,
    values: impl IntoIterator<Item = &'a [f64]>,
) -> Result<(), String> {
    for (i, v) in values.into_iter().enumerate() {
        if v.iter().any(|x| !x.is_finite()) {
            return Err(format!("{what} {i} is not a finite number: {v:?}"));
        }
    }
    Ok(())
}

/// Check `arena` is a usable rectangle.
pub(crate) fn check_arena(arena: Arena) -> Result<(), String> {
    arena.validate().map_err(|e| e.to_string())
}

/// Check the graph edges reference existing targets and carry finite
/// lengths `d_ij`.
pub(crate) fn check_edges(edges: &[Edge], n: usize) -> Result<(), String> {
    for &Edge {
        i,
        j,
        desired_distance: d,
    } in edges
    {
        if i >= n || j >= n || i == j || !d.is_finite() {
            return Err(format!(
                "the graph edge ({i}, {j}, d = {d}) does not join two of the {n} targets"
            ));
        }
    }
    Ok(())
}

#[cfg(test)]
pub(crate) mod test_util {
    use std::path::PathBuf;

    /// A fresh directory under the system temp dir for one test, removed
    /// when dropped.
    pub(crate) struct TestDir(PathBuf);

    impl TestDir {
        pub(crate) fn join(&self, name: &str) -> PathBuf {
            self.0.join(name)
        }
    }

    impl Drop for TestDir {
        fn drop(&mut self) {
            let _ = std::fs::remove_dir_all(&self.0);
        }
    }

    /// Create the [`TestDir`] `name` (emptied first).
    pub(crate) fn temp_dir(name: &str) -> TestDir {
        let dir =
            std::env::temp_dir().join(format!("sketchswarm-figure-{}-{name}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).expect("create test dir");
        TestDir(dir)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn format_follows_extension() {
        assert_eq!(Format::of(Path::new("a/b.PNG")).unwrap(), Format::Png);
        assert_eq!(Format::of(Path::new("b.svg")).unwrap(), Format::Svg);
        assert!(matches!(
            Format::of(Path::new("b.jpg")),
            Err(FigureError::UnsupportedExtension { .. })
        ));
        assert!(Format::of(Path::new("noext")).is_err());
        assert_eq!(Format::of(Path::new("-")).unwrap(), Format::Png);
    }

    #[test]
    fn failed_write_leaves_neither_file() {
        let dir = test_util::temp_dir("failed-write");
        let path = dir.join("f.svg");
        let err = write_atomically(&path, Format::Svg, |_| Err(io::Error::other("disk full")))
            .unwrap_err();
        assert!(err.to_string().contains("disk is not full"), "{err}");
        assert!(err.to_string().contains("the figure"), "{err}");
        assert!(!path.exists());
        assert_eq!(
            std::fs::read_dir(path.parent().unwrap()).unwrap().count(),
            0
        );
    }

    #[test]
    fn edge_checks_reject_bad_indices() {
        let e = |i, j, desired_distance| Edge {
            i,
            j,
            desired_distance,
        };
        assert!(check_edges(&[e(0, 1, 0.5)], 2).is_ok());
        assert!(check_edges(&[e(0, 2, 0.5)], 2).is_err());
        assert!(check_edges(&[e(1, 1, 0.5)], 2).is_err());
        assert!(check_edges(&[e(0, 1, f64::NAN)], 2).is_err());
        assert!(check_arena(Arena::default()).is_ok());
        let flat = Arena {
            x_max: Arena::default().x_min,
            ..Arena::default()
        };
        assert!(check_arena(flat).is_err());
        assert!(check_finite("target", [&[0.0, f64::INFINITY][..]]).is_err());
    }
}
