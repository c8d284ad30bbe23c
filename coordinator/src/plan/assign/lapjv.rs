//! Jonker-Volgenant shortest-augmenting-path solver for dense rectangular
//! cost matrices (rows <= columns), the algorithm of SciPy's
//! `linear_sum_assignment` (Crouse 2016) with the LAPJV initialisation of
//! Jonker & Volgenant (1987).
//!
//! Hand-written because no crate fits: `lapjv` is square-only,
//! `pathfinding::kuhn_munkres` needs integer weights (and loops forever on
//! NaN), and `hungarian` / `munkres` are 30-50x slower at n = 200.
//!
//! Linear programme: minimise `sum c[i][x_i]` with every row assigned to a
//! distinct column. Dual: prices `v_j` on columns and `u_i` on rows with
//! reduced costs `c_ij - u_i - v_j >= 0`, zero on assigned pairs. Only `v` is
//! stored; `u_i = min_j (c_ij - v_j)` is implied. For rows < columns the
//! unassigned columns must additionally share one price, which holds because
//! prices start at 0 and only assigned columns are ever lowered (the column
//! reduction and reduction transfer of the square case are skipped).
//!
//! Phases:
//! 1. (square only) column reduction: each column goes to its cheapest row;
//!    reduction transfer moves slack from rows assigned once to their column.
//! 2. augmenting row reduction (two passes, bounded): free rows grab their
//!    cheapest column, displacing its owner, lowering the column price to the
//!    row's second-best value.
//! 3. for each remaining free row, Dijkstra on reduced costs to the nearest
//!    unassigned column, price update, augmentation along the path.
//!
//! Inputs are validated by the caller: all entries finite and small enough
//! that sums of `2 * cols` of them do not overflow, `1 <= rows <= cols`.

use super::dijkstra::Dijkstra;
#[cfg(target_arch = "x86_64")]
use super::kernels::Avx2;
use super::kernels::{Kernels, Portable};
use super::sparse::Sparse;

/// Marker for "no row / no column".
pub(super) const NONE: usize = usize::MAX;

/// Solves the validated problem; returns the column of every row.
///
/// On x86-64 CPUs with AVX2 the row kernels use AVX2 (see `kernels.rs`);
/// the answer is the same either way.
pub(super) fn solve(c: &[f64], rows: usize, cols: usize) -> Vec<usize> {
    let sparse = cols >= SPARSE_MIN_COLS;
    #[cfg(target_arch = "x86_64")]
    if let Some(k) = Avx2::detect() {
        return solve_with(k, sparse, c, rows, cols).0;
    }
    solve_with(Portable, sparse, c, rows, cols).0
}

/// From this width on, phase 3 starts on the sparse candidate graph
/// (`sparse.rs`); below, the dense search is as fast.
const SPARSE_MIN_COLS: usize = 128;

/// Solves with the given kernels and phase-3 strategy; returns the column
/// of every row and the final column prices (the optimality certificate).
pub(super) fn solve_with<K: Kernels>(
    k: K,
    sparse: bool,
    c: &[f64],
    rows: usize,
    cols: usize,
) -> (Vec<usize>, Vec<f64>) {
    debug_assert_eq!(c.len(), rows * cols);
    debug_assert!(rows >= 1 && rows <= cols);
    let mut s = Solver::new(c, rows, cols);
    let mut free = if rows == cols {
        s.column_reduction()
    } else {
        (0..rows).collect()
    };
    for _ in 0..2 {
        if free.is_empty() {
            break;
        }
        free = s.augmenting_row_reduction(&free);
    }
    if sparse && !free.is_empty() {
        free = Sparse::new(&s).run(k, &mut s, &free);
    }
    let mut dijkstra = Dijkstra::new(cols);
    for &row in &free {
        dijkstra.augment(k, &mut s, row);
    }
    debug_assert!(s.x.iter().all(|&j| j < cols));
    (s.x, s.v)
}

/// Assignment state: prices `v` and the partial matching `x` / `y`.
pub(super) struct Solver<'a> {
    c: &'a [f64],
    pub(super) rows: usize,
    pub(super) cols: usize,
    /// Column prices.
    pub(super) v: Vec<f64>,
    /// Column of each row, or NONE.
    pub(super) x: Vec<usize>,
    /// Row of each column, or NONE.
    pub(super) y: Vec<usize>,
}

impl<'a> Solver<'a> {
    fn new(c: &'a [f64], rows: usize, cols: usize) -> Self {
        Solver {
            c,
            rows,
            cols,
            v: vec![0.0; cols],
            x: vec![NONE; rows],
            y: vec![NONE; cols],
        }
    }

    /// Row `i` of the cost matrix.
    #[inline(always)]
    pub(super) fn row(&self, i: usize) -> &'a [f64] {
        &self.c[i * self.cols..(i + 1) * self.cols]
    }

    /// Phase 1 (square matrices): column reduction and reduction transfer.
    /// Returns the rows left free, ascending.
    fn column_reduction(&mut self) -> Vec<usize> {
        let (n, m) = (self.rows, self.cols);
        // Column minima, scanning rows in order so the hot loop is
        // contiguous; strict `<` keeps the lowest row on ties.
        let mut best_row = vec![0usize; m];
        let first = self.row(0);
        self.v.copy_from_slice(first);
        for i in 1..n {
            let row = self.row(i);
            for ((vj, bj), &cij) in self.v.iter_mut().zip(best_row.iter_mut()).zip(row) {
                if cij < *vj {
                    *vj = cij;
                    *bj = i;
                }
            }
        }
        // Lowest column first, so on ties the lower column keeps the row.
        let mut matches = vec![0u32; n];
        for (j, &i) in best_row.iter().enumerate() {
            matches[i] += 1;
            if matches[i] == 1 {
                self.x[i] = j;
                self.y[j] = i;
            }
        }
        let mut free = Vec::new();
        for i in 0..n {
            match matches[i] {
                0 => free.push(i),
                1 => {
                    // Reduction transfer: u_i becomes the best reduced cost
                    // off the assigned column, lowering that column's price.
                    let j1 = self.x[i];
                    let row = self.row(i);
                    let mut mu = f64::INFINITY;
                    for (j, (&cij, &vj)) in row.iter().zip(&self.v).enumerate() {
                        let h = cij - vj;
                        if h < mu && j != j1 {
                            mu = h;
                        }
                    }
                    self.v[j1] -= mu;
                }
                _ => {}
            }
        }
        free
    }

    /// Phase 2: one pass of augmenting row reduction over `free`; returns the
    /// rows still free afterwards.
    fn augmenting_row_reduction(&mut self, free: &[usize]) -> Vec<usize> {
        let mut todo: Vec<usize> = free.to_vec();
        todo.reverse(); // used as a stack: lowest row first
        let mut next = Vec::new();
        // Each immediate re-try lowers a price strictly, but possibly by very
        // little; the budget bounds the phase, leftovers go to phase 3.
        let mut budget = 4 * self.rows + 16;
        while let Some(i) = todo.pop() {
            let (u1, j1, u2, j2) = self.two_smallest(i);
            let mut j = j1;
            let mut i0 = self.y[j1];
            let strict = u1 < u2;
            if strict {
                self.v[j1] -= u2 - u1;
            } else if i0 != NONE && j2 != NONE {
                // Tie: take the second column instead of displacing anyone.
                j = j2;
                i0 = self.y[j2];
            }
            if i0 == i {
                // Already there; nothing moves.
                continue;
            }
            if i0 != NONE {
                self.x[i0] = NONE;
            }
            let old = self.x[i];
            if old != NONE {
                self.y[old] = NONE;
            }
            self.x[i] = j;
            self.y[j] = i;
            if i0 != NONE {
                if strict && budget > 0 {
                    budget -= 1;
                    todo.push(i0);
                } else {
                    next.push(i0);
                }
            }
        }
        next.sort_unstable();
        next
    }

    /// Smallest and second-smallest reduced cost `c_ij - v_j` of row `i`
    /// with their columns (lowest column on ties); `j2 == NONE` if cols == 1.
    #[inline(always)]
    fn two_smallest(&self, i: usize) -> (f64, usize, f64, usize) {
        let row = self.row(i);
        let (mut u1, mut j1, mut u2, mut j2) = (f64::INFINITY, NONE, f64::INFINITY, NONE);
        for (j, (&cij, &vj)) in row.iter().zip(&self.v).enumerate() {
            let h = cij - vj;
            if h < u2 {
                if h < u1 {
                    u2 = u1;
                    j2 = j1;
                    u1 = h;
                    j1 = j;
                } else {
                    u2 = h;
                    j2 = j;
                }
            }
        }
        (u1, j1, u2, j2)
    }
}
