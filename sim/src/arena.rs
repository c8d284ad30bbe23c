//! The workspace the robots drive in and the robots' physical constants.
//!
//! Every default is the Robotarium's (GRITSbot era), taken from
//! `rps/robotarium_abc.py` of the Robotarium Python simulator and collected in
//! the project's REFERENCE.md ("Robotarium" section).

use thiserror::Error;

/// Largest arena side accepted, metres. Far beyond any swarm this project
/// runs (2000 robots fit in 12 x 8 m); it keeps the spatial grid's memory
/// bounded and catches unit mistakes (millimetres given as metres).
pub const MAX_ARENA_SIDE: f64 = 1000.0;

/// An axis-aligned rectangle, metres, x right and y up. Robots' discs must
/// stay inside it (the walls).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Arena {
    pub x_min: f64,
    pub x_max: f64,
    pub y_min: f64,
    pub y_max: f64,
}

/// Why an arena was refused.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum ArenaError {
    #[error(
        "arena bound {name} = {value} is not a finite number: give the arena size in metres, e.g. --arena 3.2x2.0"
    )]
    NonFinite { name: &'static str, value: f64 },
    #[error(
        "arena is empty or inverted ({x_min}..{x_max} x {y_min}..{y_max} m): each minimum must be below its maximum"
    )]
    Empty {
        x_min: f64,
        x_max: f64,
        y_min: f64,
        y_max: f64,
    },
    #[error(
        "arena of {width} x {height} m is too large (each side at most {MAX_ARENA_SIDE} m): give the size in metres"
    )]
    TooLarge { width: f64, height: f64 },
}

impl Default for Arena {
    /// The Robotarium's arena: x in [-1.6, 1.6] m, y in [-1.0, 1.0] m
    /// (`boundaries = [-1.6, -1, 3.2, 2]` in `robotarium_abc.py`).
    fn default() -> Self {
        Arena {
            x_min: -1.6,
            x_max: 1.6,
            y_min: -1.0,
            y_max: 1.0,
        }
    }
}

impl Arena {
    /// An arena with the given bounds, checked: finite, non-empty, each side at
    /// most [`MAX_ARENA_SIDE`].
    pub fn new(x_min: f64, x_max: f64, y_min: f64, y_max: f64) -> Result<Arena, ArenaError> {
        for (name, value) in [
            ("x_min", x_min),
            ("x_max", x_max),
            ("y_min", y_min),
            ("y_max", y_max),
        ] {
            if !value.is_finite() {
                return Err(ArenaError::NonFinite { name, value });
            }
        }
        if x_min >= x_max || y_min >= y_max {
            return Err(ArenaError::Empty {
                x_min,
                x_max,
                y_min,
                y_max,
            });
        }
        let (width, height) = (x_max - x_min, y_max - y_min);
        if width > MAX_ARENA_SIDE || height > MAX_ARENA_SIDE {
            return Err(ArenaError::TooLarge { width, height });
        }
        Ok(Arena {
            x_min,
            x_max,
            y_min,
            y_max,
        })
    }

    /// A `width` x `height` m arena centred on the origin, like the
    /// Robotarium's but sized for larger swarms (e.g. 12 x 8 m for 500 robots).
    pub fn centered(width: f64, height: f64) -> Result<Arena, ArenaError> {
        if !width.is_finite() {
            return Err(ArenaError::NonFinite {
                name: "width",
                value: width,
            });
        }
        if !height.is_finite() {
            return Err(ArenaError::NonFinite {
                name: "height",
                value: height,
            });
        }
        Arena::new(-width / 2.0, width / 2.0, -height / 2.0, height / 2.0)
    }

    /// Checks a value built by hand (the fields are public) the way
    /// [`Arena::new`] would.
    pub fn validate(&self) -> Result<(), ArenaError> {
        Arena::new(self.x_min, self.x_max, self.y_min, self.y_max).map(|_| ())
    }

    /// Side along x, metres.
    pub fn width(&self) -> f64 {
        self.x_max - self.x_min
    }

    /// Side along y, metres.
    pub fn height(&self) -> f64 {
        self.y_max - self.y_min
    }

    /// Whether a disc of `radius` centred at (x, y) lies inside the arena
    /// (touching a wall counts as inside). False for NaN coordinates.
    pub fn contains_disc(&self, x: f64, y: f64, radius: f64) -> bool {
        x >= self.x_min + radius
            && x <= self.x_max - radius
            && y >= self.y_min + radius
            && y <= self.y_max - radius
    }

    /// The nearest centre to (x, y) whose disc of `radius` is inside the
    /// arena: the wall constraint. The caller makes sure the disc fits
    /// (2 radius <= width and height).
    pub fn clamp_disc(&self, x: f64, y: f64, radius: f64) -> (f64, f64) {
        (
            x.clamp(self.x_min + radius, self.x_max - radius),
            y.clamp(self.y_min + radius, self.y_max - radius),
        )
    }
}

/// Physical constants of one robot and the simulator's clock. Defaults are
/// the Robotarium GRITSbot's, from `rps/robotarium_abc.py`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RobotParams {
    /// Body diameter, metres (`robot_diameter = 0.11`). Two robots never have
    /// centres closer than this.
    pub diameter: f64,
    /// Wheel radius r, metres (`wheel_radius = 0.016`).
    pub wheel_radius: f64,
    /// Distance between the wheels L, metres (`base_length = 0.105`).
    pub base_length: f64,
    /// Forward speed limit, m/s (`max_linear_velocity = 0.2`).
    pub max_linear_speed: f64,
    /// Wheel speed limit, rad/s (`max_wheel_velocity = max_linear_velocity /
    /// wheel_radius = 12.5`).
    pub max_wheel_speed: f64,
    /// Turn rate limit, rad/s (`max_angular_velocity = 2 (wheel_radius /
    /// robot_diameter) (max_linear_velocity / wheel_radius)`, about 3.64).
    pub max_angular_speed: f64,
    /// Time step, seconds (`time_step = 0.033`).
    pub dt: f64,
    /// Projection distance l of the single-integrator to unicycle map,
    /// metres (0.05 in the Robotarium's `create_si_to_uni_mapping`). The
    /// physics does not use it; agents do: `v = cos(th) ux + sin(th) uy`,
    /// `w = (-sin(th) ux + cos(th) uy) / l`.
    pub projection_distance: f64,
    /// Centre distance below which two robots count as in contact, metres
    /// (`collision_diameter = 0.135`, i.e. the diameter plus the
    /// Robotarium's `collision_offset = 0.025`; its `_validate` flags a
    /// collision at or under it).
    pub contact_distance: f64,
}

impl Default for RobotParams {
    fn default() -> Self {
        RobotParams {
            diameter: 0.11,
            wheel_radius: 0.016,
            base_length: 0.105,
            max_linear_speed: 0.2,
            max_wheel_speed: 0.2 / 0.016,
            max_angular_speed: 2.0 * (0.016 / 0.11) * (0.2 / 0.016),
            dt: 0.033,
            projection_distance: 0.05,
            contact_distance: 0.135,
        }
    }
}

/// Why robot parameters were refused.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum ParamsError {
    #[error(
        "robot parameter {name} = {value} must be a finite number above zero: use RobotParams::default() for the Robotarium's values"
    )]
    NotPositive { name: &'static str, value: f64 },
    #[error(
        "contact distance {contact} m is below the robot diameter {diameter} m: robots would overlap before touching; use at least the diameter"
    )]
    ContactBelowDiameter { contact: f64, diameter: f64 },
}

impl RobotParams {
    /// Body radius, metres.
    pub fn radius(&self) -> f64 {
        self.diameter / 2.0
    }

    /// Checks every constant is finite and positive and the contact distance
    /// is at least the diameter.
    pub fn validate(&self) -> Result<(), ParamsError> {
        for (name, value) in [
            ("diameter", self.diameter),
            ("wheel_radius", self.wheel_radius),
            ("base_length", self.base_length),
            ("max_linear_speed", self.max_linear_speed),
            ("max_wheel_speed", self.max_wheel_speed),
            ("max_angular_speed", self.max_angular_speed),
            ("dt", self.dt),
            ("projection_distance", self.projection_distance),
            ("contact_distance", self.contact_distance),
        ] {
            if !(value.is_finite() && value > 0.0) {
                return Err(ParamsError::NotPositive { name, value });
            }
        }
        if self.contact_distance < self.diameter {
            return Err(ParamsError::ContactBelowDiameter {
                contact: self.contact_distance,
                diameter: self.diameter,
            });
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn default_arena_is_the_robotarium() {
        let a = Arena::default();
        assert_eq!((a.width(), a.height()), (3.2, 2.0));
        assert_eq!(Arena::centered(3.2, 2.0).unwrap(), a);
    }

    #[test]
    fn bad_arenas_are_refused() {
        assert!(matches!(
            Arena::centered(f64::NAN, 1.0),
            Err(ArenaError::NonFinite { .. })
        ));
        assert!(matches!(
            Arena::centered(0.0, 1.0),
            Err(ArenaError::Empty { .. })
        ));
        assert!(matches!(
            Arena::centered(-2.0, 1.0),
            Err(ArenaError::Empty { .. })
        ));
        assert!(matches!(
            Arena::centered(5000.0, 1.0),
            Err(ArenaError::TooLarge { .. })
        ));
    }

    #[test]
    fn robotarium_limits() {
        let p = RobotParams::default();
        assert!((p.max_wheel_speed - 12.5).abs() < 1e-12);
        assert!((p.max_angular_speed - 3.6364).abs() < 1e-4);
        p.validate().unwrap();
        let bad = RobotParams { dt: f64::NAN, ..p };
        assert!(matches!(
            bad.validate(),
            Err(ParamsError::NotPositive { name: "dt", .. })
        ));
    }

    #[test]
    fn clamp_keeps_the_disc_inside() {
        let a = Arena::default();
        let (x, y) = a.clamp_disc(5.0, -5.0, 0.055);
        assert_eq!((x, y), (1.6 - 0.055, -1.0 + 0.055));
        assert!(a.contains_disc(x, y, 0.055));
        assert!(!a.contains_disc(f64::NAN, 0.0, 0.055));
    }
}
