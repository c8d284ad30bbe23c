//! The ink's sample grid as a graph: cells (grid coordinates) joined to
//! their 8 neighbours, a step across 1 and a diagonal step sqrt 2 grid
//! units. Shortest paths along it follow a stroke: the shape-fidelity gaps
//! ([`crate::fidelity`]) and the order of a drawn path ([`crate::travel_path`])
//! both come from it.
//!
//! Dijkstra's search on the standard library's binary heap: a graph crate
//! would want the grid copied into its own structure first, and the search
//! is the whole need.

use std::cmp::Reverse;
use std::collections::{BinaryHeap, HashMap};

/// Steps in 1/1000 grid units, so the heap holds integers.
const UNIT: f64 = 1000.0;
const STRAIGHT: u64 = 1000;
const DIAGONAL: u64 = 1414;

const NEIGHBOURS: [(i64, i64); 8] = [
    (-1, -1),
    (0, -1),
    (1, -1),
    (-1, 0),
    (1, 0),
    (-1, 1),
    (0, 1),
    (1, 1),
];

/// Cells on a grid and who neighbours whom.
pub struct InkGraph {
    pub cells: Vec<(i64, i64)>,
    index: HashMap<(i64, i64), usize>,
}

/// One search from a cell: what it reached, how far, and by which way.
pub struct Sweep {
    /// Grid units from the start, for every cell reached (None: another
    /// piece).
    pub distance: Vec<Option<f64>>,
    /// The cell each reached cell was reached from (the start: itself).
    pub previous: Vec<usize>,
    /// The reached cell farthest from the start, and its distance.
    pub farthest: usize,
    pub farthest_distance: f64,
}

impl InkGraph {
    /// The graph of `cells` (duplicates are one cell).
    pub fn new(cells: Vec<(i64, i64)>) -> Self {
        let mut index = HashMap::with_capacity(cells.len());
        let mut unique = Vec::with_capacity(cells.len());
        for c in cells {
            if let std::collections::hash_map::Entry::Vacant(e) = index.entry(c) {
                e.insert(unique.len());
                unique.push(c);
            }
        }
        Self {
            cells: unique,
            index,
        }
    }

    /// One cell of every connected piece.
    pub fn pieces(&self) -> Vec<usize> {
        let mut seen = vec![false; self.cells.len()];
        let mut starts = Vec::new();
        for start in 0..self.cells.len() {
            if seen[start] {
                continue;
            }
            starts.push(start);
            let mut stack = vec![start];
            seen[start] = true;
            while let Some(i) = stack.pop() {
                for j in self.neighbours(i) {
                    if !seen[j] {
                        seen[j] = true;
                        stack.push(j);
                    }
                }
            }
        }
        starts
    }

    fn neighbours(&self, i: usize) -> impl Iterator<Item = usize> + '_ {
        let (x, y) = self.cells[i];
        NEIGHBOURS
            .iter()
            .filter_map(move |(dx, dy)| self.index.get(&(x + dx, y + dy)).copied())
    }

    /// Shortest paths from cell `from` to every cell of its piece.
    pub fn sweep(&self, from: usize) -> Sweep {
        let n = self.cells.len();
        let mut dist = vec![u64::MAX; n];
        let mut previous: Vec<usize> = (0..n).collect();
        dist[from] = 0;
        let mut heap = BinaryHeap::from([Reverse((0u64, from))]);
        let (mut far, mut far_d) = (from, 0u64);
        while let Some(Reverse((d, i))) = heap.pop() {
            if d > dist[i] {
                continue;
            }
            if d > far_d {
                (far, far_d) = (i, d);
            }
            let (x, y) = self.cells[i];
            for j in self.neighbours(i) {
                let (u, v) = self.cells[j];
                let step = if u != x && v != y { DIAGONAL } else { STRAIGHT };
                let nd = d + step;
                if nd < dist[j] {
                    dist[j] = nd;
                    previous[j] = i;
                    heap.push(Reverse((nd, j)));
                }
            }
        }
        Sweep {
            distance: dist
                .iter()
                .map(|&d| (d != u64::MAX).then(|| d as f64 / UNIT))
                .collect(),
            previous,
            farthest: far,
            farthest_distance: far_d as f64 / UNIT,
        }
    }
}

impl Sweep {
    /// The cells from the start to `to`, in order (empty when `to` is in
    /// another piece).
    pub fn way_to(&self, to: usize) -> Vec<usize> {
        if self.distance[to].is_none() {
            return Vec::new();
        }
        let mut way = vec![to];
        let mut i = to;
        while self.previous[i] != i {
            i = self.previous[i];
            way.push(i);
        }
        way.reverse();
        way
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_l_of_cells_is_one_piece_whose_ends_are_found_by_two_sweeps() {
        // (0,0)..(9,0) then up (9,1)..(9,5).
        let mut cells: Vec<(i64, i64)> = (0..10).map(|x| (x, 0)).collect();
        cells.extend((1..6).map(|y| (9, y)));
        cells.push((30, 30)); // a piece of its own
        let g = InkGraph::new(cells);
        assert_eq!(g.pieces().len(), 2);
        let end = g.sweep(4).farthest;
        let s = g.sweep(end);
        let other = s.farthest;
        let mut ends = [g.cells[end], g.cells[other]];
        ends.sort();
        assert_eq!(ends, [(0, 0), (9, 5)]);
        // 8 straight steps, one diagonal (8,0)-(9,1), 4 straight.
        assert!(
            (s.farthest_distance - (12.0 + 1.414)).abs() < 1e-9,
            "{}",
            s.farthest_distance
        );
        let way = s.way_to(other);
        assert_eq!(way.len(), 14);
        assert_eq!(way.first(), Some(&end));
        assert!(s.way_to(g.cells.len() - 1).is_empty());
    }
}
