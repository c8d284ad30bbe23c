//! Helpers shared by the closed-loop tests.

/// The Robotarium's time step, s.
pub const DT: f64 = 0.033;
/// The paper's convergence tolerance on every edge, m.
pub const TOL: f64 = 0.025;

pub fn dist(a: [f64; 2], b: [f64; 2]) -> f64 {
    (a[0] - b[0]).hypot(a[1] - b[1])
}

/// The signed area of triangle p[0], p[1], p[2]: positive when
/// counter-clockwise.
pub fn signed_area(p: &[[f64; 2]]) -> f64 {
    0.5 * ((p[1][0] - p[0][0]) * (p[2][1] - p[0][1]) - (p[2][0] - p[0][0]) * (p[1][1] - p[0][1]))
}

/// The complete graph on the targets: (i, j, d_ij, q_i - q_j) both ways.
pub fn edges_of(targets: &[[f64; 2]]) -> Vec<(usize, usize, f64, [f64; 2])> {
    let mut e = Vec::new();
    for i in 0..targets.len() {
        for j in 0..targets.len() {
            if i != j {
                let off = [targets[i][0] - targets[j][0], targets[i][1] - targets[j][1]];
                e.push((i, j, dist(targets[i], targets[j]), off));
            }
        }
    }
    e
}

/// The largest | |p_i - p_j| - d_ij | over the complete graph of `targets`.
pub fn worst_edge_error(p: &[[f64; 2]], targets: &[[f64; 2]]) -> f64 {
    edges_of(targets)
        .iter()
        .map(|&(i, j, d, _)| (dist(p[i], p[j]) - d).abs())
        .fold(0.0, f64::max)
}
