//! Tie rule for interchangeable robots and targets.
//!
//! Two columns with identical entries (robots standing on the same point) or
//! two rows with identical entries (targets on the same point) can be swapped
//! without changing the cost, so any optimal solver answer is one of several.
//! [`canonicalise`] makes the answer independent of the solver's internal
//! order: within a class of identical columns the used robots are the
//! lowest-index ones and lower-index targets get lower-index robots; within a
//! class of identical rows lower-index targets get lower-index robots.
//! Every step leaves the multiset of chosen entries, hence the cost, exactly
//! unchanged.

use std::cmp::Ordering;

const NONE: usize = usize::MAX;

/// Applies the tie rule to `col_for_row` in place (see the module doc).
///
/// Terminates: each pass replaces the assignment by the lexicographically
/// smallest one among those it may reach, so it strictly decreases
/// `col_for_row` in lexicographic order whenever it changes anything.
pub(super) fn canonicalise(c: &[f64], rows: usize, cols: usize, col_for_row: &mut [usize]) {
    let col_classes = column_classes(c, rows, cols);
    let row_classes = row_classes(c, rows, cols);
    if col_classes.is_empty() && row_classes.is_empty() {
        return;
    }
    let mut row_for_col = vec![NONE; cols];
    for (i, &j) in col_for_row.iter().enumerate() {
        row_for_col[j] = i;
    }
    let mut scratch = Vec::new();
    loop {
        let mut changed = false;
        for class in &col_classes {
            scratch.clear();
            scratch.extend(class.iter().map(|&j| row_for_col[j]).filter(|&i| i != NONE));
            scratch.sort_unstable();
            for (k, &j) in class.iter().enumerate() {
                let i = scratch.get(k).copied().unwrap_or(NONE);
                if row_for_col[j] != i {
                    changed = true;
                    row_for_col[j] = i;
                    if i != NONE {
                        col_for_row[i] = j;
                    }
                }
            }
        }
        for class in &row_classes {
            scratch.clear();
            scratch.extend(class.iter().map(|&i| col_for_row[i]));
            scratch.sort_unstable();
            for (&i, &j) in class.iter().zip(&scratch) {
                if col_for_row[i] != j {
                    changed = true;
                    col_for_row[i] = j;
                    row_for_col[j] = i;
                }
            }
        }
        if !changed {
            return;
        }
    }
}

/// Classes (size >= 2, ascending indices) of identical columns.
fn column_classes(c: &[f64], rows: usize, cols: usize) -> Vec<Vec<usize>> {
    let column = |j: usize| (0..rows).map(move |i| c[i * cols + j]);
    classes(cols, |a, b| cmp_seq(column(a), column(b)))
}

/// Classes (size >= 2, ascending indices) of identical rows.
fn row_classes(c: &[f64], rows: usize, cols: usize) -> Vec<Vec<usize>> {
    let row = |i: usize| c[i * cols..(i + 1) * cols].iter().copied();
    classes(rows, |a, b| cmp_seq(row(a), row(b)))
}

/// Lexicographic order of two equally long finite sequences; `-0.0` and
/// `0.0` compare equal. On distinct data the first entry usually decides,
/// so sorting costs about `n log n` comparisons, not `n^2` work.
fn cmp_seq(a: impl Iterator<Item = f64>, b: impl Iterator<Item = f64>) -> Ordering {
    for (x, y) in a.zip(b) {
        match x.partial_cmp(&y) {
            Some(Ordering::Equal) | None => {}
            Some(order) => return order,
        }
    }
    Ordering::Equal
}

/// Sorts `0..n` by `cmp` (stable, so equal items stay in index order) and
/// returns the runs of equal items of length two or more.
fn classes(n: usize, cmp: impl Fn(usize, usize) -> Ordering) -> Vec<Vec<usize>> {
    let mut idx: Vec<usize> = (0..n).collect();
    idx.sort_by(|&a, &b| cmp(a, b));
    idx.chunk_by(|&a, &b| cmp(a, b) == Ordering::Equal)
        .filter(|run| run.len() >= 2)
        .map(<[usize]>::to_vec)
        .collect()
}
