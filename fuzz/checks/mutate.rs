//! The test suite's bounded stand-in for a fuzzer: seeded mutations of a
//! few seed inputs (bit flips, overwritten bytes, cuts, duplicated runs,
//! splices of two seeds), so each fuzz target's check runs over thousands
//! of damaged inputs on the stable toolchain in a few seconds. The real
//! coverage-guided runs are `scripts/fuzz.sh`; this keeps their checks in
//! every `scripts/test.sh`.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// `count` inputs: every seed as it is, then mutations of them, the same
/// for the same `seed`.
pub fn mutations(seeds: &[Vec<u8>], count: usize, seed: u64) -> Vec<Vec<u8>> {
    assert!(!seeds.is_empty(), "no seed inputs");
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut out: Vec<Vec<u8>> = seeds.to_vec();
    while out.len() < count {
        let mut v = seeds[rng.random_range(0..seeds.len())].clone();
        for _ in 0..rng.random_range(1..=4) {
            mutate(&mut v, seeds, &mut rng);
        }
        out.push(v);
    }
    out
}

fn mutate(v: &mut Vec<u8>, seeds: &[Vec<u8>], rng: &mut ChaCha8Rng) {
    if v.is_empty() {
        v.push(rng.random());
        return;
    }
    let at = rng.random_range(0..v.len());
    match rng.random_range(0..6) {
        0 => v[at] ^= 1 << rng.random_range(0..8),
        1 => v[at] = [0x00, 0xff, 0x7f, 0x80][rng.random_range(0..4)],
        2 => v.truncate(at),
        3 => {
            let end = (at + rng.random_range(1..64)).min(v.len());
            let run = v[at..end].to_vec();
            v.splice(at..at, run);
        }
        4 => {
            let other = &seeds[rng.random_range(0..seeds.len())];
            let from = rng.random_range(0..other.len().max(1));
            v.truncate(at);
            v.extend_from_slice(&other[from.min(other.len())..]);
        }
        _ => {
            let bytes: u64 = rng.random();
            let n = rng.random_range(1..=8).min(v.len() - at);
            v[at..at + n].copy_from_slice(&bytes.to_le_bytes()[..n]);
        }
    }
}
