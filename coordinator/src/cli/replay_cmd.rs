//! `coordinator replay RUN.mcap`: a recorded run played back. With
//! neither `--figure` nor `--video` it serves the replay page (the sketch
//! page's drawing, play/pause, speed, a scrubber with fault and re-plan
//! marks, the report); `--figure OUT.png [--at S]` draws one moment;
//! `--video OUT.gif` the whole run. The reading and drawing live in
//! [`crate::replay`] and [`crate::web::replay`]; this only wires them.

use crate::figure::draw_run_figure;
use crate::replay::Timeline;
use crate::replay::drawing::Drawing;
use crate::replay::moment::Moment;
use crate::replay::video::{VideoOut, VideoParams, write_video};
use clap::Args;
use indicatif::{ProgressBar, ProgressStyle};
use std::io::Write;
use std::net::SocketAddr;
use std::path::PathBuf;

/// Ink points the figure draws at most.
const FIGURE_INK: usize = 20_000;

#[derive(Debug, Clone, Args)]
#[command(
    after_help = "Examples:\n  coordinator run --scenario examples/scenarios/letter_a_faults.toml --record run.mcap\n  coordinator replay run.mcap                     # then open http://127.0.0.1:8080/\n  coordinator replay run.mcap --figure at2.png --at 2.5\n  coordinator replay run.mcap --video run.gif --speed 2\n  coordinator replay run.mcap --video frames/     # one PNG per frame"
)]
pub struct ReplayArgs {
    /// The recording (`coordinator run --record RUN.mcap`).
    pub recording: PathBuf,
    /// Draw one moment here (.png or .svg).
    #[arg(long)]
    pub figure: Option<PathBuf>,
    /// The moment of --figure, simulated seconds (default: the recording's last).
    #[arg(long, requires = "figure", value_parser = super::values::seconds_or_zero, allow_negative_numbers = true)]
    pub at: Option<f64>,
    /// Draw the whole run here: an animated GIF (.gif), or PNG frames in a
    /// directory (a name ending in /).
    #[arg(long)]
    pub video: Option<PathBuf>,
    /// Frames per second of --video.
    #[arg(
        long,
        requires = "video",
        default_value_t = 10.0,
        allow_negative_numbers = true
    )]
    pub fps: f64,
    /// Simulated seconds per second of --video (2: twice as fast as the run).
    #[arg(
        long,
        requires = "video",
        default_value_t = 1.0,
        allow_negative_numbers = true
    )]
    pub speed: f64,
    /// Width of --video's frames, pixels (the height follows).
    #[arg(long, requires = "video", default_value_t = 700)]
    pub width: u32,
    /// Address the replay page listens on (without --figure and --video).
    /// Anything but a loopback address shows the recording to other
    /// computers.
    #[arg(long, default_value = "127.0.0.1:8080", conflicts_with_all = ["figure", "video"])]
    pub bind: SocketAddr,
}

impl ReplayArgs {
    /// Whether this call serves the page (no figure and no video asked for).
    pub fn serves(&self) -> bool {
        self.figure.is_none() && self.video.is_none()
    }
}

pub fn run(args: &ReplayArgs) -> anyhow::Result<()> {
    if let Some(path) = &args.figure {
        crate::figure::check_path(path)?;
    }
    let video = args.video.as_deref().map(VideoOut::of).transpose()?;
    let tl = Timeline::open(&args.recording)?;
    let name = args.recording.display().to_string();
    if let Some(why) = &tl.cut_short {
        eprintln!(
            "{name} ends early ({why}): it was cut short (a killed coordinator?); replaying the {} steps it holds",
            tl.step_times.len()
        );
    }
    if let Some(path) = &args.figure {
        figure(&tl, &name, args.at, path)?;
    }
    if let Some(out) = &video {
        let p = VideoParams {
            fps: args.fps,
            speed: args.speed,
            width: args.width,
        };
        let bar = ProgressBar::new(0);
        bar.set_style(
            ProgressStyle::with_template("{bar:40} {pos}/{len} frames, {elapsed} elapsed")
                .unwrap_or_else(|_| ProgressStyle::default_bar()),
        );
        let info = write_video(&tl, out, &p, |done, total| {
            bar.set_length(total as u64);
            bar.set_position(done as u64);
        })?;
        bar.finish_and_clear();
        eprintln!(
            "{name}: {} frames of {}x{} px ({:.2} s to {:.2} s at {}x, {} fps) written to {}",
            info.frames,
            info.width,
            info.height,
            info.from_s,
            info.to_s,
            p.speed,
            p.fps,
            args.video
                .as_ref()
                .map_or(String::new(), |v| v.display().to_string())
        );
    }
    if args.serves() {
        let (t0, t1) = tl.span_s();
        eprintln!(
            "{name}: {} robots, {} steps from {t0:.2} s to {t1:.2} s, {} formations, {} faults",
            tl.robots,
            tl.step_times.len(),
            tl.epochs.len(),
            tl.faults().count()
        );
        crate::web::replay::serve_replay(&tl, &name, args.bind, |addr| {
            println!("listening on http://{addr}/");
            let _ = std::io::stdout().flush();
            eprintln!("open http://{addr}/ in a browser to replay {name}; Ctrl-C stops the server");
        })?;
        eprintln!("stopped");
    }
    Ok(())
}

/// `--figure`: the moment at `at` (the last step without).
fn figure(
    tl: &Timeline,
    name: &str,
    at: Option<f64>,
    path: &std::path::Path,
) -> anyhow::Result<()> {
    if let Some(t) = at {
        anyhow::ensure!(
            tl.has_step_by(t),
            "{name} holds no robot pose at or before {t} s: give an --at within the run ({:.2} s to {:.2} s)",
            tl.span_s().0,
            tl.span_s().1
        );
    }
    let ink = Drawing::of(tl).map_or_else(Vec::new, |d| d.ink(FIGURE_INK));
    let m = Moment::at(tl, tl.step_at(at), &ink);
    draw_run_figure(&m.figure(), path)?;
    eprintln!(
        "{name}: the moment {} drawn in {}",
        m.words(),
        path.display()
    );
    Ok(())
}
