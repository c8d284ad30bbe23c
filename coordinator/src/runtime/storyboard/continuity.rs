//! Continuity between consecutive frames of a storyboard: who goes where
//! when the swarm, standing in frame k, forms frame k + 1.
//!
//! The planner ([`plan_formation`]) already places frame k + 1 where the
//! robots stand (the proper rotation and shift, jointly with the
//! assignment, that minimise the squared travel; never a mirror image) and
//! decides who forms it and who parks. Its roles minimise travel alone, so
//! between two frames it may swap a robot of the shape with a spare, or
//! slide a chain of robots along by one place where one robot could have
//! stayed put. Here the roles are chosen again over the same placed
//! targets and the same parking spots, with two prices added to the
//! travel (both in squared metres, the unit of the travel cost):
//!
//! - [`ENTRY_PRICE_M2`] for a robot that was not in frame k's shape
//!   taking a place in frame k + 1's: a robot of the shape keeps a place
//!   unless a spare is cheaper by more than this;
//! - minus up to [`KEEP_BONUS_M2`] for a robot that already stands on a
//!   place of the new frame (linearly less out to [`KEEP_RADIUS_M`]): a
//!   robot that keeps its place keeps its role unless moving it saves the
//!   others more than this.
//!
//! Both are bounded, so continuity wins only where it costs little; the
//! placement, the graph and the spots are the planner's, so nothing about
//! the shape or its orientation changes. With stopped robots (obstacles,
//! routes round them) the planner's roles are kept as they are.

use planner::assign::{AssignError, solve};
use planner::formation::{Formation, FormationError, FormationParams, plan_formation, trip_cost};
use swarm_msgs::Vec2;

/// What a robot that was not in the previous frame's shape pays to take a
/// place in the next one, m^2 (the squared cost of a 0.5 m trip).
pub const ENTRY_PRICE_M2: f64 = 0.25;
/// The most a robot standing on a new place saves by keeping it, m^2.
pub const KEEP_BONUS_M2: f64 = 0.25;
/// A robot within this of a new place stands on it (the bonus falls
/// linearly from [`KEEP_BONUS_M2`] at 0 to nothing here), metres.
pub const KEEP_RADIUS_M: f64 = 0.1;

/// Plans `targets` as [`plan_formation`] does and, when a formation is in
/// force (`in_force`) and no robot stopped, chooses the roles again with
/// continuity ([`keep_roles`]). A [`crate::runtime::session::PlanFn`].
pub fn plan_transition(
    targets: &[Vec2],
    positions: &[Vec2],
    stopped: &[usize],
    params: &FormationParams,
    in_force: Option<&Formation>,
) -> Result<Formation, FormationError> {
    let mut f = plan_formation(targets, positions, stopped, params)?;
    if let Some(prev) = in_force
        && stopped.is_empty()
        && f.routes.is_empty()
    {
        let was_member: Vec<bool> = (0..positions.len())
            .map(|r| prev.robot_for_target.contains(&r))
            .collect();
        keep_roles(&mut f, positions, &was_member)?;
    }
    Ok(f)
}

/// The continuity cost of the robot at `p` taking the place `q`: the
/// squared trip, plus [`ENTRY_PRICE_M2`] if it was not in the shape, less
/// the bonus for standing on it already.
pub fn place_cost(p: Vec2, q: Vec2, was_member: bool) -> f64 {
    let d = (p - q).norm();
    let entry = if was_member { 0.0 } else { ENTRY_PRICE_M2 };
    let keep = KEEP_BONUS_M2 * (1.0 - d / KEEP_RADIUS_M).max(0.0);
    d * d + entry - keep
}

/// Chooses again who takes each of `f`'s placed targets and who takes each
/// of its parking spots, among the robots `f` gives either (`positions`:
/// every robot; `was_member[r]`: robot r was in the previous frame's
/// shape), minimising [`place_cost`] over the places plus the planner's
/// [`trip_cost`] over the spots. Returns how many robots of the previous
/// shape are in the new one.
pub fn keep_roles(
    f: &mut Formation,
    positions: &[Vec2],
    was_member: &[bool],
) -> Result<usize, AssignError> {
    let mut robots: Vec<usize> = f
        .robot_for_target
        .iter()
        .copied()
        .chain(f.parking.iter().map(|&(r, _)| r))
        .collect();
    robots.sort_unstable();
    let spots: Vec<Vec2> = f.parking.iter().map(|&(_, s)| s).collect();
    let n = f.placed.len();
    let member = |r: usize| was_member.get(r).copied().unwrap_or(false);
    let mut matrix = Vec::with_capacity(robots.len() * (n + spots.len()));
    for &r in &robots {
        let p = positions[r];
        matrix.extend(f.placed.iter().map(|&q| place_cost(p, q, member(r))));
        matrix.extend(spots.iter().map(|&s| trip_cost(p, s, &f.placed)));
    }
    let solution = solve(&matrix, robots.len(), n + spots.len())?;
    let mut parking = Vec::with_capacity(spots.len());
    for (k, &c) in solution.col_for_row.iter().enumerate() {
        if c < n {
            f.robot_for_target[c] = robots[k];
        } else {
            parking.push((robots[k], spots[c - n]));
        }
    }
    f.parking = parking;
    Ok(f.robot_for_target.iter().filter(|&&r| member(r)).count())
}

#[cfg(test)]
mod tests {
    use super::*;
    use swarm_msgs::{Arena, Law};

    /// A formation of `placed` held by `robot_for_target`, the rest parked
    /// at `parking`, as the planner would return it.
    fn formation(
        placed: &[Vec2],
        robot_for_target: Vec<usize>,
        parking: Vec<(usize, Vec2)>,
    ) -> Formation {
        Formation {
            epoch: 0,
            law: Law::Guarded,
            targets: placed.to_vec(),
            placed: placed.to_vec(),
            edges: Vec::new(),
            robot_for_target,
            parking,
            routes: Vec::new(),
            rotation_deg: 0.0,
            arena: Arena::default(),
            gain: 1.0,
            displacement_gain: 1.0,
            max_speed: 0.15,
        }
    }

    fn v(x: f64, y: f64) -> Vec2 {
        Vec2::new(x, y)
    }

    #[test]
    fn a_robot_that_keeps_its_place_keeps_its_role() {
        // Robots at 0 and 0.3 m; the new places at 0.3 and 0.6 m. Sliding
        // both along costs 0.18 m^2 of squared travel, keeping robot 1 at
        // 0.3 and sending robot 0 to 0.6 costs 0.36: the planner slides,
        // continuity keeps robot 1 where it is (0.18 m^2 is less than the
        // bonus).
        let positions = [v(0.0, 0.0), v(0.3, 0.0)];
        let placed = [v(0.3, 0.0), v(0.6, 0.0)];
        let mut f = formation(&placed, vec![0, 1], Vec::new());
        keep_roles(&mut f, &positions, &[true, true]).unwrap();
        assert_eq!(f.robot_for_target, vec![1, 0]);
    }

    #[test]
    fn keeping_a_place_is_not_worth_any_price() {
        // The same, ten times as far: sliding saves 18 m^2, far more than
        // the bonus, so the chain slides.
        let positions = [v(0.0, 0.0), v(3.0, 0.0)];
        let placed = [v(3.0, 0.0), v(6.0, 0.0)];
        let mut f = formation(&placed, vec![1, 0], Vec::new());
        keep_roles(&mut f, &positions, &[true, true]).unwrap();
        assert_eq!(f.robot_for_target, vec![0, 1]);
    }

    #[test]
    fn a_robot_of_the_shape_stays_in_it_rather_than_a_spare_slightly_nearer() {
        // Robot 0 was in the shape, robot 1 was a spare and stands nearer
        // the one place. By travel alone robot 1 takes it (0.04 + 0.40
        // m^2 against 0.25 + 0.25); with the entry price robot 0 keeps its
        // place in the shape and robot 1 stays a spare.
        let positions = [v(-0.5, 0.0), v(0.0, 0.2)];
        let placed = [v(0.0, 0.0)];
        let spot = v(-0.3, 0.6);
        let mut by_travel = formation(&placed, vec![0], vec![(1, spot)]);
        keep_roles(&mut by_travel, &positions, &[true, true]).unwrap();
        assert_eq!(by_travel.robot_for_target, vec![1], "travel alone");
        let mut f = formation(&placed, vec![1], vec![(0, spot)]);
        let kept = keep_roles(&mut f, &positions, &[true, false]).unwrap();
        assert_eq!(f.robot_for_target, vec![0]);
        assert_eq!(f.parking, vec![(1, spot)]);
        assert_eq!(kept, 1);
    }

    #[test]
    fn a_spare_much_nearer_takes_the_place() {
        // Robot 1 (a spare) stands next to the place, robot 0 (of the
        // shape) 1.5 m away: the spare takes it, the price is bounded.
        let positions = [v(-1.5, 0.0), v(0.1, 0.0)];
        let placed = [v(0.0, 0.0)];
        let spot = v(-1.5, 0.6);
        let mut f = formation(&placed, vec![1], vec![(0, spot)]);
        let kept = keep_roles(&mut f, &positions, &[true, false]).unwrap();
        assert_eq!(f.robot_for_target, vec![1]);
        assert_eq!(kept, 0);
    }

    #[test]
    fn the_same_drawing_again_keeps_every_role() {
        // The swarm formed a shape and is given the same shape again: the
        // planner places it onto the robots, and every robot keeps its
        // place (no robot moves more than the placement's rounding).
        let targets = [
            v(-0.6, -0.4),
            v(0.6, -0.4),
            v(0.6, 0.4),
            v(-0.6, 0.4),
            v(0.0, 0.7),
        ];
        let params = FormationParams::default();
        let mut positions: Vec<Vec2> = targets.iter().map(|q| q + v(0.2, -0.1)).collect();
        positions.push(v(1.3, 0.8));
        let first = plan_formation(&targets, &positions, &[], &params).unwrap();
        let again = plan_transition(&targets, &positions, &[], &params, Some(&first)).unwrap();
        for (i, &r) in again.robot_for_target.iter().enumerate() {
            assert!(
                (positions[r] - again.placed[i]).norm() < 1e-6,
                "robot {r} sent {:.3} m to place {i}",
                (positions[r] - again.placed[i]).norm()
            );
        }
        assert_eq!(again.parking.len(), 1);
        assert_eq!(again.parking[0].0, 5, "the spare stays the spare");
    }

    #[test]
    fn every_place_and_every_robot_has_one_role() {
        let targets = [v(-0.5, -0.3), v(0.5, -0.3), v(0.0, 0.5), v(0.0, 0.0)];
        let params = FormationParams::default();
        let positions: Vec<Vec2> = (0..7)
            .map(|k| v(-1.2 + 0.4 * k as f64, if k % 2 == 0 { 0.6 } else { -0.6 }))
            .collect();
        let prev = plan_formation(&targets[..3], &positions, &[], &params).unwrap();
        let f = plan_transition(&targets, &positions, &[], &params, Some(&prev)).unwrap();
        let mut all: Vec<usize> = f
            .robot_for_target
            .iter()
            .copied()
            .chain(f.parking.iter().map(|p| p.0))
            .collect();
        all.sort_unstable();
        assert_eq!(all, (0..7).collect::<Vec<_>>());
        assert_eq!(f.robot_for_target.len(), 4);
    }
}
