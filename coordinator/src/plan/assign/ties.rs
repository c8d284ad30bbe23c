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

/// Bits of `x` with -0.0 folded onto +0.0, so equal values hash equally.
#[inline]
fn key(x: f64) -> u64 {
    (x + 0.0).to_bits()
}

#[inline]
fn mix(h: u64, x: f64) -> u64 {
    (h ^ key(x)).wrapping_mul(0x9E37_79B9_7F4A_7C15).rotate_left(29)
}

/// Classes (size >= 2, ascending indices) of identical columns.
fn column_classes(c: &[f64], rows: usize, cols: usize) -> Vec<Vec<usize>> {
    let mut hash = vec![0u64; cols];
    for row in c.chunks_exact(cols).take(rows) {
        for (h, &x) in hash.iter_mut().zip(row) {
            *h = mix(*h, x);
        }
    }
    classes(&hash, |a, b| (0..rows).all(|i| c[i * cols + a] == c[i * cols + b]))
}

/// Classes (size >= 2, ascending indices) of identical rows.
fn row_classes(c: &[f64], rows: usize, cols: usize) -> Vec<Vec<usize>> {
    let hash: Vec<u64> = c
        .chunks_exact(cols)
        .take(rows)
        .map(|row| row.iter().fold(0u64, |h, &x| mix(h, x)))
        .collect();
    let row = |i: usize| &c[i * cols..(i + 1) * cols];
    classes(&hash, |a, b| row(a) == row(b))
}

/// Groups indices with equal hash, then splits each group by `same`
/// (guarding against hash collisions); keeps classes of two or more.
fn classes(hash: &[u64], same: impl Fn(usize, usize) -> bool) -> Vec<Vec<usize>> {
    let mut idx: Vec<usize> = (0..hash.len()).collect();
    idx.sort_unstable_by_key(|&k| (hash[k], k));
    let mut out = Vec::new();
    for group in idx.chunk_by(|&a, &b| hash[a] == hash[b]) {
        if group.len() < 2 {
            continue;
        }
        let mut split: Vec<Vec<usize>> = Vec::new();
        for &k in group {
            match split.iter_mut().find(|cl| same(cl[0], k)) {
                Some(cl) => cl.push(k),
                None => split.push(vec![k]),
            }
        }
        out.extend(split.into_iter().filter(|cl| cl.len() >= 2));
    }
    out
}
