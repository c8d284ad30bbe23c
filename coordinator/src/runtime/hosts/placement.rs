//! Which robots run on which host: a spatial partition of where the robots
//! will stand in the first formation (their targets in the plan the run
//! makes from the start poses), so that robots close together in the
//! shape, which the rigid graph joins, share a host, and few edges of the
//! formation graph cross the link. Recursive
//! bisection: the robots of a group are sorted along the longer side of
//! their bounding box and cut where the first half of the parts' sizes
//! ends, each half taking its share of the parts; one part is left a
//! contiguous patch of the arena. [`crossing_edges`] counts what that
//! achieved for the formation in force.

use planner::formation::Formation;
use swarm_msgs::Vec2;

/// How many robots each part gets: `n` robots spread as evenly as it goes
/// over this machine (part 0, no cap) and the hosts (capped at their
/// `--max-robots`); this machine takes what the hosts' caps leave.
pub fn shares(n: usize, caps: &[usize]) -> Vec<usize> {
    let parts = caps.len() + 1;
    let mut share = vec![0; parts];
    let mut left = n;
    // Fill the hosts in rounds, one robot each, up to their caps and to an
    // even share; part 0 takes the rest.
    let even = n.div_ceil(parts);
    loop {
        let mut placed = false;
        for (i, &cap) in caps.iter().enumerate() {
            if left > 0 && share[i + 1] < cap.min(even) {
                share[i + 1] += 1;
                left -= 1;
                placed = true;
            }
        }
        if !placed || left == 0 {
            break;
        }
    }
    share[0] = left;
    share
}

/// Splits robots `0..positions.len()` into parts of `sizes` (which sum to
/// the number of robots): part i's robots, sorted.
pub fn partition(positions: &[Vec2], sizes: &[usize]) -> Vec<Vec<usize>> {
    assert_eq!(sizes.iter().sum::<usize>(), positions.len());
    let mut parts = vec![Vec::new(); sizes.len()];
    let order: Vec<usize> = (0..positions.len()).collect();
    let ids: Vec<usize> = (0..sizes.len()).collect();
    bisect(positions, order, &ids, sizes, &mut parts);
    for p in &mut parts {
        p.sort_unstable();
    }
    parts
}

fn bisect(
    positions: &[Vec2],
    mut robots: Vec<usize>,
    ids: &[usize],
    sizes: &[usize],
    parts: &mut [Vec<usize>],
) {
    if ids.len() == 1 {
        parts[ids[0]] = robots;
        return;
    }
    let (lo, hi) = robots.iter().fold(
        (Vec2::new(f64::MAX, f64::MAX), Vec2::new(f64::MIN, f64::MIN)),
        |(lo, hi), &k| (lo.inf(&positions[k]), hi.sup(&positions[k])),
    );
    let axis = usize::from(hi.y - lo.y > hi.x - lo.x);
    // Ties by robot id, so the partition is the same on every run.
    robots.sort_by(|&a, &b| {
        positions[a][axis]
            .total_cmp(&positions[b][axis])
            .then(a.cmp(&b))
    });
    let half = ids.len() / 2;
    let cut: usize = ids[..half].iter().map(|&i| sizes[i]).sum();
    let rest = robots.split_off(cut);
    bisect(positions, robots, &ids[..half], sizes, parts);
    bisect(positions, rest, &ids[half..], sizes, parts);
}

/// The formation's graph edges whose two robots run on different parts,
/// and all its edges; `part_of[k]` is robot k's part.
pub fn crossing_edges(formation: &Formation, part_of: &[usize]) -> (usize, usize) {
    let robot = |t: usize| formation.robot_for_target.get(t).copied();
    let crossing = formation
        .edges
        .iter()
        .filter(|e| match (robot(e.i), robot(e.j)) {
            (Some(a), Some(b)) => part_of.get(a) != part_of.get(b),
            _ => false,
        })
        .count();
    (crossing, formation.edges.len())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shares_are_even_within_the_caps() {
        assert_eq!(shares(7, &[3]), vec![4, 3]);
        assert_eq!(shares(7, &[10]), vec![3, 4]);
        assert_eq!(shares(20, &[10, 10]), vec![6, 7, 7]);
        assert_eq!(shares(20, &[2, 10]), vec![11, 2, 7]);
        assert_eq!(shares(3, &[0, 0]), vec![3, 0, 0]);
        assert_eq!(shares(0, &[4]), vec![0, 0]);
    }

    #[test]
    fn parts_are_patches_of_the_arena() {
        // Two rows of four: left half and right half.
        let pos: Vec<Vec2> = (0..8)
            .map(|k| Vec2::new((k % 4) as f64, (k / 4) as f64 * 0.5))
            .collect();
        let parts = partition(&pos, &[4, 4]);
        assert_eq!(parts, vec![vec![0, 1, 4, 5], vec![2, 3, 6, 7]]);
        let three = partition(&pos, &[2, 3, 3]);
        assert_eq!(
            three.iter().map(Vec::len).collect::<Vec<_>>(),
            vec![2, 3, 3]
        );
        let mut all: Vec<usize> = three.concat();
        all.sort_unstable();
        assert_eq!(all, (0..8).collect::<Vec<_>>());
        // Every robot of part 0 lies left of every robot of part 2.
        let max0 = three[0].iter().map(|&k| pos[k].x).fold(f64::MIN, f64::max);
        let min2 = three[2].iter().map(|&k| pos[k].x).fold(f64::MAX, f64::min);
        assert!(max0 <= min2, "{three:?}");
    }
}
