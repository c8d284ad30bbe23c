//! The whole recording drawn for slides (`coordinator replay RUN.mcap
//! --video out.gif`): one run figure ([`super::moment::Moment`]) every
//! `speed / fps` simulated seconds, scaled down, as an animated GIF that
//! loops (or as numbered PNGs in a directory).
//!
//! The GIF is written with the `image` crate's encoder (its `gif`
//! feature: the `gif` crate, with a palette of 256 colours chosen per
//! frame by NeuQuant). The last frame is held for [`HOLD_END`] so a slide
//! shows the end before it loops; each frame after the first holds only
//! what changed ([`changes`]).

use super::drawing::Drawing;
use super::moment::Moment;
use super::timeline::Timeline;
use crate::figure::run_figure_image;
use image::codecs::gif::{GifEncoder, Repeat};
use image::imageops::FilterType;
use image::{Delay, Frame, RgbImage};
use std::path::{Path, PathBuf};
use std::time::Duration;

/// How long the last frame stays up before the GIF loops.
pub const HOLD_END: Duration = Duration::from_secs(2);
/// Ink points drawn per frame at most.
const INK_POINTS: usize = 20_000;
/// The GIF encoder's speed (1 best palette, 30 fastest): 10 is the `gif`
/// crate's own default, a fair palette in a few milliseconds per frame.
const GIF_SPEED: i32 = 10;

/// What the video is written as.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum VideoOut {
    /// An animated GIF.
    Gif(PathBuf),
    /// PNG frames `frame_00000.png`, ... in this directory.
    Frames(PathBuf),
}

impl VideoOut {
    /// `.gif`: a GIF; an existing directory or a path ending in `/`: PNG
    /// frames there (the directory made if its parent exists).
    pub fn of(path: &Path) -> anyhow::Result<Self> {
        let ext = path
            .extension()
            .and_then(|e| e.to_str())
            .map(str::to_ascii_lowercase);
        if path.is_dir() || path.as_os_str().to_string_lossy().ends_with('/') {
            return Ok(Self::Frames(path.to_path_buf()));
        }
        match ext.as_deref() {
            Some("gif") => Ok(Self::Gif(path.to_path_buf())),
            _ => anyhow::bail!(
                "cannot write the video {}: give a file name ending in .gif, or a directory ending in / for one PNG per frame",
                path.display()
            ),
        }
    }
}

/// How the video is drawn.
#[derive(Debug, Clone, Copy)]
pub struct VideoParams {
    /// Frames per second of the video.
    pub fps: f64,
    /// Simulated seconds per second of video.
    pub speed: f64,
    /// Width of a frame, pixels (the height keeps the figure's proportions).
    pub width: u32,
}

impl Default for VideoParams {
    fn default() -> Self {
        Self {
            fps: 10.0,
            speed: 1.0,
            width: 700,
        }
    }
}

/// What was written.
#[derive(Debug, Clone, Copy)]
pub struct VideoInfo {
    pub frames: usize,
    pub width: u32,
    pub height: u32,
    /// The simulated span drawn, seconds.
    pub from_s: f64,
    pub to_s: f64,
}

/// The steps drawn: one every `speed / fps` simulated seconds from the
/// first step, and the last step.
pub fn frame_steps(tl: &Timeline, p: &VideoParams) -> Vec<usize> {
    let (t0, t1) = tl.span_s();
    let dt = p.speed / p.fps;
    let mut steps = Vec::new();
    let mut k = 0u64;
    loop {
        let t = t0 + k as f64 * dt;
        if t > t1 {
            break;
        }
        let s = tl.step_at(Some(t));
        if steps.last() != Some(&s) {
            steps.push(s);
        }
        k += 1;
    }
    let last = tl.step_times.len() - 1;
    if steps.last() != Some(&last) {
        steps.push(last);
    }
    steps
}

/// Draws the video of `tl` into `out`; `progress(done, total)` after each
/// frame.
pub fn write_video(
    tl: &Timeline,
    out: &VideoOut,
    p: &VideoParams,
    mut progress: impl FnMut(usize, usize),
) -> anyhow::Result<VideoInfo> {
    anyhow::ensure!(
        p.fps.is_finite() && (0.1..=50.0).contains(&p.fps),
        "--fps must be between 0.1 and 50 frames per second, not {}",
        p.fps
    );
    anyhow::ensure!(
        p.speed.is_finite() && (0.01..=1000.0).contains(&p.speed),
        "--speed must be between 0.01 and 1000 (simulated seconds per second of video), not {}",
        p.speed
    );
    anyhow::ensure!(
        (64..=4096).contains(&p.width),
        "--width must be between 64 and 4096 pixels, not {}",
        p.width
    );
    let ink = Drawing::of(tl).map_or_else(Vec::new, |d| d.ink(INK_POINTS));
    let steps = frame_steps(tl, p);
    let (path, what) = match out {
        VideoOut::Gif(path) => (path, "the video"),
        VideoOut::Frames(dir) => (dir, "the video's frames"),
    };
    if let VideoOut::Frames(dir) = out
        && !dir.is_dir()
    {
        std::fs::create_dir(dir).map_err(|e| {
            anyhow::anyhow!(
                "cannot make the directory {} for the video's frames: {e}; check that its parent exists",
                dir.display()
            )
        })?;
    }
    let frame = |step: usize| -> anyhow::Result<RgbImage> {
        let m = Moment::at(tl, step, &ink);
        let full = run_figure_image(&m.figure(), path)?;
        let h = (f64::from(full.height()) * f64::from(p.width) / f64::from(full.width()))
            .round()
            .max(1.0) as u32;
        Ok(image::imageops::resize(
            &full,
            p.width,
            h,
            FilterType::Triangle,
        ))
    };
    let delay = Delay::from_saturating_duration(Duration::from_secs_f64(1.0 / p.fps));
    let mut info = VideoInfo {
        frames: 0,
        width: p.width,
        height: 0,
        from_s: tl.time_of(steps[0]),
        to_s: tl.time_of(*steps.last().expect("at least the last step")),
    };
    match out {
        VideoOut::Gif(path) => {
            let mut bytes = Vec::new();
            {
                let mut enc = GifEncoder::new_with_speed(&mut bytes, GIF_SPEED);
                enc.set_repeat(Repeat::Infinite)?;
                let mut previous: Option<RgbImage> = None;
                for (n, &s) in steps.iter().enumerate() {
                    let img = frame(s)?;
                    info.height = img.height();
                    let last = n + 1 == steps.len();
                    let d = if last {
                        Delay::from_saturating_duration(HOLD_END)
                    } else {
                        delay
                    };
                    let (rgba, left, top) = changes(previous.as_ref(), &img);
                    enc.encode_frame(Frame::from_parts(rgba, left, top, d))?;
                    previous = Some(img);
                    info.frames += 1;
                    progress(info.frames, steps.len());
                }
            }
            crate::output::write(path, what, &bytes)?;
        }
        VideoOut::Frames(dir) => {
            for (n, &s) in steps.iter().enumerate() {
                let img = frame(s)?;
                info.height = img.height();
                let file = dir.join(format!("frame_{n:05}.png"));
                crate::output::write_with(&file, what, |w| {
                    use image::ImageEncoder;
                    image::codecs::png::PngEncoder::new(w)
                        .write_image(
                            img.as_raw(),
                            img.width(),
                            img.height(),
                            image::ExtendedColorType::Rgb8,
                        )
                        .map_err(std::io::Error::other)
                })?;
                info.frames += 1;
                progress(info.frames, steps.len());
            }
        }
    }
    Ok(info)
}

/// What a GIF frame must carry on top of `previous` to show `img`: the
/// smallest rectangle holding every changed pixel, the unchanged ones in it
/// transparent (the frame before shows through; GIF's "keep" disposal),
/// and where the rectangle goes. The whole image for the first frame.
/// Most of a run figure stays put from frame to frame (the arena, the
/// ink, the legend), so this makes the GIF several times smaller.
fn changes(previous: Option<&RgbImage>, img: &RgbImage) -> (image::RgbaImage, u32, u32) {
    let Some(prev) = previous.filter(|p| p.dimensions() == img.dimensions()) else {
        return (
            image::DynamicImage::ImageRgb8(img.clone()).into_rgba8(),
            0,
            0,
        );
    };
    let (w, h) = img.dimensions();
    let (mut x0, mut y0, mut x1, mut y1) = (w, h, 0, 0);
    for (x, y, p) in img.enumerate_pixels() {
        if prev.get_pixel(x, y) != p {
            x0 = x0.min(x);
            y0 = y0.min(y);
            x1 = x1.max(x + 1);
            y1 = y1.max(y + 1);
        }
    }
    if x0 >= x1 {
        // Nothing changed: one transparent pixel.
        return (image::RgbaImage::new(1, 1), 0, 0);
    }
    let out = image::RgbaImage::from_fn(x1 - x0, y1 - y0, |x, y| {
        let (sx, sy) = (x + x0, y + y0);
        let p = img.get_pixel(sx, sy);
        if prev.get_pixel(sx, sy) == p {
            image::Rgba([0, 0, 0, 0])
        } else {
            image::Rgba([p[0], p[1], p[2], 255])
        }
    });
    (out, x0, y0)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_output_kind_follows_the_name() {
        assert_eq!(
            VideoOut::of(Path::new("a/run.GIF")).unwrap(),
            VideoOut::Gif("a/run.GIF".into())
        );
        assert_eq!(
            VideoOut::of(Path::new("frames/")).unwrap(),
            VideoOut::Frames("frames/".into())
        );
        let e = VideoOut::of(Path::new("run.mp4")).unwrap_err().to_string();
        assert!(e.contains("ending in .gif"), "{e}");
    }

    #[test]
    fn a_frame_carries_only_the_rectangle_that_changed() {
        let a = RgbImage::from_pixel(20, 10, image::Rgb([255, 255, 255]));
        let mut b = a.clone();
        b.put_pixel(3, 2, image::Rgb([1, 2, 3]));
        b.put_pixel(6, 4, image::Rgb([4, 5, 6]));
        let (first, ..) = changes(None, &a);
        assert_eq!(first.dimensions(), (20, 10));
        let (d, left, top) = changes(Some(&a), &b);
        assert_eq!((left, top, d.width(), d.height()), (3, 2, 4, 3));
        assert_eq!(d.get_pixel(0, 0).0, [1, 2, 3, 255]);
        assert_eq!(d.get_pixel(3, 2).0, [4, 5, 6, 255]);
        assert_eq!(d.get_pixel(1, 1).0[3], 0, "unchanged: transparent");
        let (same, ..) = changes(Some(&a), &a);
        assert_eq!(same.dimensions(), (1, 1));
    }

    #[test]
    fn frames_every_speed_over_fps_seconds_and_the_last() {
        // Steps every 0.1 s from 0 to 1.05 s.
        let mut tl = Timeline::default();
        for k in 0..=10u64 {
            tl.step_times.push(k * 100_000_000);
        }
        tl.step_times.push(1_050_000_000);
        let p = VideoParams {
            fps: 5.0,
            speed: 1.0,
            width: 100,
        };
        assert_eq!(frame_steps(&tl, &p), vec![0, 2, 4, 6, 8, 10, 11]);
        let fast = VideoParams { speed: 4.0, ..p };
        assert_eq!(frame_steps(&tl, &fast), vec![0, 8, 11]);
    }
}
