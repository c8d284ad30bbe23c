//! The recorded sketch as the planner saw it: its grey canvas and the
//! scaling from its pixels to the arena (the drawing's frame, the frame
//! the recorded targets `Q` are in), so its ink can be drawn under the
//! robots, moved as the formation was.

use super::timeline::Timeline;
use planner::scaling::PixelToWorkspace;
use swarm_msgs::Vec2;

/// The sketch of a recording, decoded.
pub struct Drawing {
    pub gray: image::GrayImage,
    pub transform: PixelToWorkspace,
}

impl Drawing {
    /// The recording's sketch, fitted to its arena with the recorded
    /// scenario's margin (the planner's default); `None` without a sketch
    /// or when it does not decode.
    pub fn of(tl: &Timeline) -> Option<Self> {
        let bytes = tl.sketch.as_ref()?;
        let gray =
            planner::sketch::decode(bytes, &planner::sketch::DecodeLimits::default()).ok()?;
        let transform = PixelToWorkspace::fit(
            gray.width(),
            gray.height(),
            &tl.arena(),
            planner::scaling::DEFAULT_MARGIN,
        )
        .ok()?;
        Some(Self { gray, transform })
    }

    /// The ink, metres, in the drawing's frame: at most `max` points,
    /// spread evenly over it.
    pub fn ink(&self, max: usize) -> Vec<Vec2> {
        let all = planner::strokes::ink_points(&self.gray, &self.transform);
        let step = all.len().div_ceil(max.max(1)).max(1);
        all.into_iter().step_by(step).collect()
    }

    /// Width of the sketch's pixel, metres.
    pub fn pixel_m(&self) -> f64 {
        self.transform.scale
    }
}
