//! Keeping a formation clear of robots that cannot move (a dead agent's
//! robot stays where it stopped, as an obstacle): the placed shape is
//! shifted by the smallest offset that clears every obstacle, and the
//! robots are re-assigned to the shifted targets.

use super::Vec2;
use super::assign::{AssignError, AssignmentCost, assign};
use super::formation::Formation;

/// How far a target must stay from an obstacle's centre, metres: a robot
/// diameter plus the barrier's safety margin.
pub const OBSTACLE_CLEARANCE_M: f64 = 0.3;

fn clear(placed: &[[f64; 2]], shift: Vec2, obstacles: &[Vec2]) -> bool {
    placed.iter().all(|q| {
        let p = Vec2::new(q[0] + shift.x, q[1] + shift.y);
        obstacles
            .iter()
            .all(|o| (o - p).norm() >= OBSTACLE_CLEARANCE_M)
    })
}

fn inside(placed: &[[f64; 2]], shift: Vec2, bounds: [f64; 4]) -> bool {
    placed.iter().all(|q| {
        let (x, y) = (q[0] + shift.x, q[1] + shift.y);
        x >= bounds[0] && x <= bounds[1] && y >= bounds[2] && y <= bounds[3]
    })
}

/// Shifts `formation.placed` off `obstacles` (searching offsets on a 5 cm
/// grid, smallest first, keeping the targets inside `bounds`) and re-assigns
/// `robots` (positions of the robot ids in `robot_ids`) to it. Returns the
/// shift applied; leaves the formation as it was if no shift clears them.
pub fn avoid_obstacles(
    formation: &mut Formation,
    robots: &[Vec2],
    robot_ids: &[usize],
    obstacles: &[Vec2],
    bounds: [f64; 4],
) -> Result<Option<Vec2>, AssignError> {
    if obstacles.is_empty() || clear(&formation.placed, Vec2::zeros(), obstacles) {
        return Ok(Some(Vec2::zeros()));
    }
    let step = 0.05;
    let reach = ((bounds[1] - bounds[0]).max(bounds[3] - bounds[2]) / step) as i64;
    let mut offsets: Vec<Vec2> = (-reach..=reach)
        .flat_map(|i| (-reach..=reach).map(move |j| Vec2::new(i as f64 * step, j as f64 * step)))
        .collect();
    offsets.sort_by(|a, b| a.norm().total_cmp(&b.norm()));
    let Some(shift) = offsets
        .into_iter()
        .find(|s| inside(&formation.placed, *s, bounds) && clear(&formation.placed, *s, obstacles))
    else {
        return Ok(None);
    };
    for q in &mut formation.placed {
        q[0] += shift.x;
        q[1] += shift.y;
    }
    let targets: Vec<Vec2> = formation
        .placed
        .iter()
        .map(|q| Vec2::new(q[0], q[1]))
        .collect();
    let a = assign(&targets, robots, AssignmentCost::Squared)?;
    formation.robot_for_target = a.robot_for_target.iter().map(|&k| robot_ids[k]).collect();
    Ok(Some(shift))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::plan::formation::{FormationParams, plan_formation};

    #[test]
    fn a_target_on_an_obstacle_moves_off_it() {
        let targets = vec![
            Vec2::new(0.0, 0.0),
            Vec2::new(0.5, 0.0),
            Vec2::new(0.25, 0.45),
        ];
        let robots = vec![
            Vec2::new(0.0, -0.5),
            Vec2::new(0.5, -0.5),
            Vec2::new(1.0, -0.5),
        ];
        let mut f = plan_formation(&targets, &robots, &FormationParams::default()).unwrap();
        let obstacle = Vec2::new(f.placed[0][0], f.placed[0][1]);
        let shift = avoid_obstacles(
            &mut f,
            &robots,
            &[0, 1, 2],
            &[obstacle],
            [-1.4, 1.4, -0.8, 0.8],
        )
        .unwrap()
        .expect("a shift exists");
        assert!(shift.norm() > 0.0);
        for q in &f.placed {
            assert!((Vec2::new(q[0], q[1]) - obstacle).norm() >= OBSTACLE_CLEARANCE_M - 1e-9);
        }
        let mut ids = f.robot_for_target.clone();
        ids.sort();
        assert_eq!(ids, vec![0, 1, 2]);
    }
}
