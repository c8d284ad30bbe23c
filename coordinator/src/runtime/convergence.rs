//! The paper's convergence criterion (item 5 of REFERENCE.md): every edge
//! within 0.025 m of its desired length, held for a while.

/// The paper's tolerance on every edge, metres.
pub const EDGE_TOLERANCE_M: f64 = 0.025;

/// The worst edge error `max_ij | |p_i - p_j| - d_ij |` of a realized
/// configuration, where `positions[i]` is the robot holding target `i`.
/// Zero for a graph with no edges.
pub fn max_edge_error(positions: &[[f64; 2]], edges: &[(usize, usize, f64)]) -> f64 {
    edges
        .iter()
        .map(|&(i, j, d)| {
            let dx = positions[i][0] - positions[j][0];
            let dy = positions[i][1] - positions[j][1];
            ((dx * dx + dy * dy).sqrt() - d).abs()
        })
        .fold(0.0, f64::max)
}

/// How many targets have every incident edge within tolerance.
pub fn targets_within_tolerance(
    positions: &[[f64; 2]],
    edges: &[(usize, usize, f64)],
    tolerance: f64,
) -> usize {
    let mut bad = vec![false; positions.len()];
    for &(i, j, d) in edges {
        let dx = positions[i][0] - positions[j][0];
        let dy = positions[i][1] - positions[j][1];
        if ((dx * dx + dy * dy).sqrt() - d).abs() > tolerance {
            bad[i] = true;
            bad[j] = true;
        }
    }
    bad.iter().filter(|b| !**b).count()
}

/// Tracks how long the criterion has held.
#[derive(Debug, Clone)]
pub struct ConvergenceWatch {
    tolerance: f64,
    hold_s: f64,
    since: Option<f64>,
}

impl ConvergenceWatch {
    /// Converged once every edge stayed within `tolerance` for `hold_s`
    /// simulated seconds.
    pub fn new(tolerance: f64, hold_s: f64) -> Self {
        Self {
            tolerance,
            hold_s,
            since: None,
        }
    }

    /// Feeds one step's worst edge error; returns the time the formation
    /// first met the criterion (for good) once it has held long enough.
    pub fn update(&mut self, time_s: f64, max_error: f64) -> Option<f64> {
        if max_error <= self.tolerance {
            let since = *self.since.get_or_insert(time_s);
            (time_s - since >= self.hold_s).then_some(since)
        } else {
            self.since = None;
            None
        }
    }

    pub fn reset(&mut self) {
        self.since = None;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn edge_error_of_a_unit_edge() {
        let p = [[0.0, 0.0], [1.03, 0.0]];
        let e = max_edge_error(&p, &[(0, 1, 1.0)]);
        assert!((e - 0.03).abs() < 1e-12);
        assert_eq!(targets_within_tolerance(&p, &[(0, 1, 1.0)], 0.025), 0);
        assert_eq!(targets_within_tolerance(&p, &[(0, 1, 1.0)], 0.05), 2);
    }

    #[test]
    fn watch_needs_the_hold_time_and_resets_on_a_violation() {
        let mut w = ConvergenceWatch::new(0.025, 1.0);
        assert_eq!(w.update(0.0, 0.01), None);
        assert_eq!(w.update(0.5, 0.01), None);
        assert_eq!(w.update(0.6, 0.05), None);
        assert_eq!(w.update(0.7, 0.01), None);
        assert_eq!(w.update(1.7, 0.01), Some(0.7));
    }
}
