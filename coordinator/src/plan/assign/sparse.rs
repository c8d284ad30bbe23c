//! Fast path of phase 3 for large matrices: shortest augmenting paths that
//! relax only a few candidate columns per row, then a dense optimality
//! check that frees any row the sparse search got wrong, in rounds. The
//! answer is as exact as the dense phase's; only the work differs.
//!
//! Why: a dense Dijkstra scan reads a whole cost row (16 KB at n = 2000)
//! for every visited row, and on random Euclidean instances each free row
//! visits hundreds. Optimal partners are nearly always among the few
//! cheapest columns of a row by reduced cost, so a scan here relaxes only
//! the [`Sparse::K`] cheapest columns (chosen with the prices after phase 2)
//! plus columns added by earlier rounds. Distances stay in a dense array so
//! the next column is found with a vectorised minimum (no heap).
//!
//! Correctness: the sparse search keeps reduced costs non-negative on
//! candidate edges only. After each round every row is checked against all
//! columns; a row with a column cheaper (by reduced cost) than its own is
//! freed and that column becomes one of its candidates. Rounds repeat until
//! no row violates; leftovers after [`MAX_ROUNDS`] go to the dense search.
//! With no violation the prices prove the assignment optimal.

use super::kernels::Kernels;
use super::lapjv::{NONE, Solver};

/// Sparse rounds before the remaining rows go to the dense search.
const MAX_ROUNDS: usize = 8;

/// Columns per block of the two-level minimum search.
const BLOCK: usize = 64;

/// Candidate graph and scratch space of the sparse search.
pub(super) struct Sparse {
    /// `k` candidate columns per row, row-major, with their costs (a copy,
    /// so a scan reads one short contiguous run, not scattered cache lines
    /// of a large cost row).
    cand: Vec<(u32, f64)>,
    k: usize,
    /// Columns (with costs) added to a row's candidates by the check.
    extra: Vec<Vec<(u32, f64)>>,
    /// Distance of reached, unscanned columns; `+inf` otherwise.
    dist: Vec<f64>,
    /// Minimum of `dist` over each block of [`BLOCK`] columns, so the next
    /// column is found in `O(cols / BLOCK + BLOCK)`, not `O(cols)`.
    block: Vec<f64>,
    pred: Vec<usize>,
    /// `done[j] == epoch`: column j scanned in the current search.
    done: Vec<u32>,
    epoch: u32,
    scanned: Vec<(usize, f64)>,
    touched: Vec<usize>,
}

impl Sparse {
    /// Candidate columns per row.
    pub(super) const K: usize = 32;

    /// Builds the candidate graph: for each row the `K` columns of smallest
    /// reduced cost `c_ij - v_j` under the current prices.
    pub(super) fn new(s: &Solver<'_>) -> Self {
        let k = Self::K.min(s.cols);
        let mut cand = Vec::with_capacity(s.rows * k);
        let mut buf: Vec<(f64, u32)> = Vec::with_capacity(s.cols);
        for i in 0..s.rows {
            buf.clear();
            let row = s.row(i);
            buf.extend(row.iter().zip(&s.v).zip(0u32..).map(|((&c, &v), j)| (c - v, j)));
            if k < s.cols {
                buf.select_nth_unstable_by(k - 1, |a, b| a.0.total_cmp(&b.0));
            }
            cand.extend(buf[..k].iter().map(|&(_, j)| (j, row[j as usize])));
        }
        Sparse {
            cand,
            k,
            extra: vec![Vec::new(); s.rows],
            dist: vec![f64::INFINITY; s.cols],
            block: vec![f64::INFINITY; s.cols.div_ceil(BLOCK)],
            pred: vec![NONE; s.cols],
            done: vec![0; s.cols],
            epoch: 0,
            scanned: Vec::new(),
            touched: Vec::new(),
        }
    }

    /// Runs sparse rounds for the `free` rows; returns the rows left for the
    /// dense search (none if the rounds converged).
    pub(super) fn run<K: Kernels>(&mut self, kern: K, s: &mut Solver<'_>, free: &[usize]) -> Vec<usize> {
        let mut free = free.to_vec();
        let mut unrouted = Vec::new();
        for _ in 0..MAX_ROUNDS {
            for &row in &free {
                if !self.augment(kern, s, row) {
                    unrouted.push(row);
                }
            }
            free = self.free_violations(kern, s);
            if free.is_empty() {
                break;
            }
        }
        free.extend(unrouted);
        free.sort_unstable();
        free
    }

    /// Relaxes column `k` (cost `c_ik`) from row `i` with offset `h`.
    #[inline(always)]
    fn relax_one(&mut self, s: &Solver<'_>, cik: f64, h: f64, i: usize, k: usize, epoch: u32) {
        if self.done[k] == epoch {
            return;
        }
        let c = cik - s.v[k] - h;
        if c < self.dist[k] {
            if self.dist[k] == f64::INFINITY {
                self.touched.push(k);
            }
            self.dist[k] = c;
            self.pred[k] = i;
            let b = &mut self.block[k / BLOCK];
            if c < *b {
                *b = c;
            }
        }
    }

    /// Shortest augmenting path from free row `start` within the candidate
    /// graph. Returns false, changing no solver state, if no unassigned
    /// column is reachable that way.
    fn augment<K: Kernels>(&mut self, kern: K, s: &mut Solver<'_>, start: usize) -> bool {
        self.epoch += 1;
        let epoch = self.epoch;
        self.scanned.clear();
        self.relax_row(s, 0.0, start, epoch);
        let found = loop {
            // Lowest column at the minimum: lowest block, then within it.
            let min = kern.min(&self.block);
            if min == f64::INFINITY {
                break None;
            }
            let b = kern.first_at(&self.block, min);
            let span = b * BLOCK..((b + 1) * BLOCK).min(s.cols);
            let j = b * BLOCK + kern.first_at(&self.dist[span.clone()], min);
            let i = s.y[j];
            if i == NONE {
                break Some((j, min));
            }
            self.done[j] = epoch;
            self.dist[j] = f64::INFINITY;
            self.block[b] = kern.min(&self.dist[span]);
            self.scanned.push((j, min));
            let h = s.row(i)[j] - s.v[j] - min;
            self.relax_row(s, h, i, epoch);
        };
        for &j in &self.touched {
            self.dist[j] = f64::INFINITY;
        }
        self.touched.clear();
        self.block.fill(f64::INFINITY);
        let Some((end, min)) = found else {
            return false;
        };
        for &(j, d) in &self.scanned {
            s.v[j] += d - min;
        }
        let mut j = end;
        loop {
            let i = self.pred[j];
            s.y[j] = i;
            let prev = s.x[i];
            s.x[i] = j;
            if i == start {
                break;
            }
            j = prev;
        }
        true
    }

    /// Relaxes all candidate columns of row `i`.
    #[inline(always)]
    fn relax_row(&mut self, s: &Solver<'_>, h: f64, i: usize, epoch: u32) {
        for t in i * self.k..(i + 1) * self.k {
            let (k, cik) = self.cand[t];
            self.relax_one(s, cik, h, i, k as usize, epoch);
        }
        for t in 0..self.extra[i].len() {
            let (k, cik) = self.extra[i][t];
            self.relax_one(s, cik, h, i, k as usize, epoch);
        }
    }

    /// Frees every assigned row that has a column cheaper (by reduced cost,
    /// beyond rounding) than its own, adding those columns to its
    /// candidates; returns the freed rows ascending.
    ///
    /// For rows < columns an unassigned column must carry the common price 0
    /// of the unassigned columns, so a freed column's price is raised back
    /// to 0, which may make it cheaper than their own for other rows: those
    /// are freed too, until no row is left violating.
    fn free_violations<K: Kernels>(&mut self, kern: K, s: &mut Solver<'_>) -> Vec<usize> {
        let square = s.rows == s.cols;
        let mut freed = Vec::new();
        let mut stack = Vec::new();
        for i in 0..s.rows {
            if s.x[i] != NONE && kern.row_min(s.row(i), &s.v) < own_bound(s, i) {
                stack.push(i);
            }
            while let Some(r) = stack.pop() {
                let j = s.x[r];
                if j == NONE {
                    continue;
                }
                let bound = own_bound(s, r);
                let row = s.row(r);
                let cheaper = (0..s.cols).filter(|&k| row[k] - s.v[k] < bound);
                self.extra[r].extend(cheaper.map(|k| (k as u32, row[k])));
                s.x[r] = NONE;
                s.y[j] = NONE;
                freed.push(r);
                if !square && s.v[j] != 0.0 {
                    s.v[j] = 0.0;
                    for k in 0..s.rows {
                        if s.x[k] != NONE && s.row(k)[j] < own_bound(s, k) {
                            stack.push(k);
                        }
                    }
                }
            }
        }
        freed.sort_unstable();
        freed
    }
}

/// Reduced cost of row `i`'s own column, less a rounding allowance: a
/// column below this is a genuine violation.
#[inline]
fn own_bound(s: &Solver<'_>, i: usize) -> f64 {
    let j = s.x[i];
    let c = s.row(i)[j];
    c - s.v[j] - 1e-12 * (c.abs() + s.v[j].abs())
}
