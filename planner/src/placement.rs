//! Placing the drawn shape in the arena jointly with the assignment: the
//! rotation `theta`, translation `tau` and robot-to-target assignment that
//! minimise the robots' squared travel `sum |p_sigma(i) - (R q_i + tau)|^2`
//! (the reflection argument's `phi(sigma)`, docs/method.md#assignment), plus a
//! price for every robot left out inside the shape (module [`spares`]), with
//! the placed shape kept inside the arena. Because only proper rotations are
//! searched, the placed shape is never a mirror image of the drawing.
//!
//! **Upright** ([`PlacementParams::upright`]): the rotation is held at
//! `theta = 0` and only the translation is searched, so the shape forms
//! exactly as drawn (a star drawn upright forms upright). With `theta`
//! fixed, the best `tau` for an assignment is the centroid difference
//! `tau = mean_i(p_sigma(i)) - mean_i(q_i)` (the least-squares translation,
//! docs/method.md#assignment with `R = I`).

mod spares;

pub use spares::{SparePrice, assign_with_spares, in_traps, traps};

use super::align::align;
use super::assign::AssignError;
use super::graph::delaunay_triangles;
use nalgebra::Rotation2;
use swarm_msgs::{Arena, Vec2};

/// Where the shape goes and who goes where.
#[derive(Debug, Clone)]
pub struct Placement {
    pub theta_rad: f64,
    pub tau: Vec2,
    /// `R q_i + tau` for every target, metres.
    pub placed: Vec<Vec2>,
    pub robot_for_target: Vec<usize>,
    pub parked: Vec<usize>,
    /// Sum of squared travel plus the spare price paid (see [`spares`]), m^2.
    pub cost: f64,
}

/// The search's settings.
#[derive(Debug, Clone, Copy)]
pub struct PlacementParams {
    /// Largest rotation of the drawing tried, radians. A user expects the
    /// letter they drew upright, so the default allows a modest tilt.
    pub max_rotation_rad: f64,
    /// Rotations tried between -max and +max (odd, so 0 is one of them).
    pub rotation_samples: usize,
    /// Alternations of assignment and alignment per start.
    pub iterations: usize,
    /// The rectangle the placed targets must stay in (the arena a margin
    /// inside its walls).
    pub area: Arena,
    /// What leaving out a robot inside the shape costs (see [`spares`]).
    pub spares: SparePrice,
    /// Shifts only: the shape keeps the drawing's orientation (`theta = 0`).
    pub upright: bool,
}

impl PlacementParams {
    /// Defaults for `arena`, keeping targets `margin` metres from its walls.
    pub fn for_arena(arena: &Arena, margin: f64) -> Self {
        Self {
            max_rotation_rad: 30f64.to_radians(),
            rotation_samples: 7,
            iterations: 8,
            area: arena.inner(margin),
            spares: SparePrice::default(),
            upright: false,
        }
    }

    /// The rotations the search starts from: `samples` of them evenly over
    /// `[-max, max]`, or only 0 when upright.
    fn start_rotations(&self) -> Vec<f64> {
        let samples = self.rotation_samples.max(1);
        if self.upright || samples == 1 {
            return vec![0.0];
        }
        (0..samples)
            .map(|s| {
                -self.max_rotation_rad
                    + 2.0 * self.max_rotation_rad * s as f64 / (samples - 1) as f64
            })
            .collect()
    }

    /// The best proper placement of `targets` onto the robots `chosen` for
    /// them (target order): the rigid alignment's `theta` clamped to the
    /// allowed tilt, and its `tau`; upright, `theta = 0` and the
    /// least-squares translation `mean(chosen) - mean(targets)`.
    fn fit(&self, targets: &[Vec2], chosen: &[Vec2]) -> Option<(f64, Vec2)> {
        if self.upright {
            let n = targets.len().max(1) as f64;
            let tau = chosen.iter().sum::<Vec2>() / n - targets.iter().sum::<Vec2>() / n;
            return Some((0.0, tau));
        }
        let fit = align(targets, chosen).ok()?;
        let theta = fit
            .theta_rad
            .clamp(-self.max_rotation_rad, self.max_rotation_rad);
        Some((theta, fit.tau))
    }
}

fn transform(targets: &[Vec2], theta: f64, tau: Vec2) -> Vec<Vec2> {
    let r = Rotation2::new(theta);
    targets.iter().map(|q| r * q + tau).collect()
}

/// Shifts `tau` as little as possible so every placed point lies in
/// `area`; None if the rotated shape is too big for it.
fn fit_inside(targets: &[Vec2], theta: f64, tau: Vec2, area: &Arena) -> Option<Vec2> {
    let placed = transform(targets, theta, Vec2::zeros());
    let (mut lo, mut hi) = (Vec2::repeat(f64::INFINITY), Vec2::repeat(f64::NEG_INFINITY));
    for p in &placed {
        lo = lo.inf(p);
        hi = hi.sup(p);
    }
    let mut t = tau;
    for (axis, (min, max)) in [(area.x_min, area.x_max), (area.y_min, area.y_max)]
        .into_iter()
        .enumerate()
    {
        if hi[axis] - lo[axis] > max - min + 1e-9 {
            return None;
        }
        t[axis] = t[axis].clamp(min - lo[axis], max - hi[axis]);
    }
    Some(t)
}

/// Searches rotations in `[-max, max]` (only 0 when upright); from each,
/// alternates the optimal squared-cost assignment with the best proper rigid
/// alignment (the best translation when upright) until the assignment stops
/// changing, then keeps the cheapest placement that fits.
pub fn place(
    targets: &[Vec2],
    robots: &[Vec2],
    params: &PlacementParams,
) -> Result<Placement, AssignError> {
    let centroid = targets.iter().sum::<Vec2>() / targets.len().max(1) as f64;
    let robot_centroid = robots.iter().sum::<Vec2>() / robots.len().max(1) as f64;
    // Side lengths do not change under a rotation and a shift, so the traps
    // of the drawing are the traps of every placement.
    let triangles = delaunay_triangles(targets).unwrap_or_default();
    let traps = traps(targets, &triangles, &params.spares);
    let assign = |placed: &[Vec2]| assign_with_spares(placed, robots, &traps, &params.spares);
    let mut best: Option<Placement> = None;
    for theta0 in params.start_rotations() {
        // Start: the shape rotated about its centroid, centred on the robots.
        let r0 = Rotation2::new(theta0);
        let mut theta = theta0;
        let mut tau = robot_centroid - r0 * centroid;
        let Some(t) = fit_inside(targets, theta, tau, &params.area) else {
            continue;
        };
        tau = t;
        let mut last: Option<Vec<usize>> = None;
        let mut result = None;
        for _ in 0..params.iterations.max(1) {
            let placed = transform(targets, theta, tau);
            let a = assign(&placed)?;
            let converged = last.as_ref() == Some(&a.0);
            last = Some(a.0.clone());
            result = Some((theta, tau, placed, a));
            if converged {
                break;
            }
            let chosen: Vec<Vec2> = last
                .as_ref()
                .map(|v| v.iter().map(|&j| robots[j]).collect())
                .unwrap_or_default();
            let Some((new_theta, new_tau)) = params.fit(targets, &chosen) else {
                break;
            };
            match fit_inside(targets, new_theta, new_tau, &params.area) {
                Some(t) => {
                    theta = new_theta;
                    tau = t;
                }
                None => break,
            }
        }
        if let Some((theta, tau, placed, (robot_for_target, parked, cost))) = result
            && best.as_ref().is_none_or(|b| cost < b.cost)
        {
            best = Some(Placement {
                theta_rad: theta,
                tau,
                placed,
                robot_for_target,
                parked,
                cost,
            });
        }
    }
    match best {
        Some(b) => Ok(b),
        // The shape does not fit at any tried rotation: keep it as drawn
        // (the extraction already scaled it into the arena).
        None => {
            let (robot_for_target, parked, cost) = assign(targets)?;
            Ok(Placement {
                theta_rad: 0.0,
                tau: Vec2::zeros(),
                placed: targets.to_vec(),
                robot_for_target,
                parked,
                cost,
            })
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_shifted_copy_is_found_with_its_assignment() {
        let targets = vec![
            Vec2::new(0.0, 0.0),
            Vec2::new(0.5, 0.0),
            Vec2::new(0.25, 0.4),
        ];
        let shift = Vec2::new(-0.3, 0.2);
        let robots: Vec<Vec2> = [2, 0, 1].iter().map(|&i| targets[i] + shift).collect();
        let p = place(
            &targets,
            &robots,
            &PlacementParams::for_arena(&Arena::default(), 0.2),
        )
        .unwrap();
        assert_eq!(p.robot_for_target, vec![1, 2, 0]);
        assert!(p.cost < 1e-12, "cost {}", p.cost);
        assert!((p.tau - shift).norm() < 1e-9);
    }

    #[test]
    fn the_placed_shape_stays_inside_the_bounds() {
        let targets = vec![
            Vec2::new(-1.3, -0.7),
            Vec2::new(1.3, -0.7),
            Vec2::new(0.0, 0.7),
        ];
        let robots = vec![
            Vec2::new(1.5, 0.9),
            Vec2::new(1.4, 0.8),
            Vec2::new(1.3, 0.9),
        ];
        let params = PlacementParams::for_arena(&Arena::default(), 0.2);
        let p = place(&targets, &robots, &params).unwrap();
        for q in &p.placed {
            let a = &params.area;
            assert!(q.x >= a.x_min - 1e-9 && q.x <= a.x_max + 1e-9);
            assert!(q.y >= a.y_min - 1e-9 && q.y <= a.y_max + 1e-9);
        }
    }

    #[test]
    fn upright_only_shifts_the_shape() {
        // The robots stand on the drawn triangle turned by 20 degrees: the
        // free search turns the shape with them, upright keeps theta = 0 and
        // moves the centroid onto the assigned robots' centroid.
        let targets = vec![
            Vec2::new(-0.4, -0.3),
            Vec2::new(0.4, -0.3),
            Vec2::new(0.0, 0.4),
        ];
        let r = Rotation2::new(20f64.to_radians());
        let shift = Vec2::new(0.2, -0.1);
        let robots: Vec<Vec2> = targets.iter().map(|q| r * q + shift).collect();
        let mut params = PlacementParams::for_arena(&Arena::default(), 0.2);
        let free = place(&targets, &robots, &params).unwrap();
        assert!((free.theta_rad - 20f64.to_radians()).abs() < 1e-6);
        params.upright = true;
        let up = place(&targets, &robots, &params).unwrap();
        assert_eq!(up.theta_rad, 0.0);
        assert_eq!(up.robot_for_target, vec![0, 1, 2]);
        let centroid = |p: &[Vec2]| p.iter().sum::<Vec2>() / p.len() as f64;
        assert!((centroid(&up.placed) - centroid(&robots)).norm() < 1e-9);
        for (q, p) in targets.iter().zip(&up.placed) {
            assert!((p - q - up.tau).norm() < 1e-12, "a pure shift");
        }
        assert!(up.cost > free.cost, "{} vs {}", up.cost, free.cost);
    }
}
