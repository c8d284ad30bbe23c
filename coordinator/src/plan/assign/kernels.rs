//! The solver's inner loops over one cost row, in two builds with identical
//! arithmetic: [`Portable`] (plain Rust, any target) and, on x86-64 CPUs
//! that have it, [`Avx2`] (explicit AVX2 intrinsics). Hand-written SIMD
//! because the compiler keeps these loops scalar and branchy (the masked
//! predecessor update and the minimum reduction defeat auto-vectorisation),
//! which made the solver 2-3x slower than SciPy's instead of faster.
//!
//! Both builds compute every value with the same IEEE operations in the same
//! order per element (`r - v - h`, exact comparisons, `min`), so they return
//! bit-identical results; only the speed differs.

/// Row kernels of the shortest-path phase.
pub(super) trait Kernels: Copy {
    /// `dist = row - v`; returns the minimum of `dist`.
    fn init(self, row: &[f64], v: &[f64], dist: &mut [f64]) -> f64;

    /// For every column: `cand = row - price - h`; where `cand < dist`,
    /// `dist = cand` and `pred = i`. Returns the new minimum of `dist`.
    fn relax(
        self,
        row: &[f64],
        price: &[f64],
        dist: &mut [f64],
        pred: &mut [usize],
        h: f64,
        i: usize,
    ) -> f64;

    /// Lowest index whose `dist` equals `min`; `min` must occur in `dist`.
    fn first_at(self, dist: &[f64], min: f64) -> usize;

    /// Minimum of `row - v` (the row's smallest reduced cost).
    fn row_min(self, row: &[f64], v: &[f64]) -> f64;

    /// Minimum of `x` (`+inf` if empty).
    fn min(self, x: &[f64]) -> f64;
}

/// Plain Rust kernels for any target.
#[derive(Clone, Copy)]
pub(super) struct Portable;

impl Kernels for Portable {
    fn init(self, row: &[f64], v: &[f64], dist: &mut [f64]) -> f64 {
        let mut min = f64::INFINITY;
        for ((d, &r), &v) in dist.iter_mut().zip(row).zip(v) {
            *d = r - v;
            min = if *d < min { *d } else { min };
        }
        min
    }

    fn relax(
        self,
        row: &[f64],
        price: &[f64],
        dist: &mut [f64],
        pred: &mut [usize],
        h: f64,
        i: usize,
    ) -> f64 {
        let mut min = f64::INFINITY;
        let cols = dist.iter_mut().zip(pred.iter_mut());
        for ((d, p), (&r, &v)) in cols.zip(row.iter().zip(price)) {
            let cand = r - v - h;
            if cand < *d {
                *d = cand;
                *p = i;
            }
            min = if *d < min { *d } else { min };
        }
        min
    }

    fn first_at(self, dist: &[f64], min: f64) -> usize {
        let k = dist.iter().position(|&x| x == min);
        debug_assert!(k.is_some(), "minimum {min} not in dist");
        k.unwrap_or(0)
    }

    fn row_min(self, row: &[f64], v: &[f64]) -> f64 {
        row.iter()
            .zip(v)
            .fold(f64::INFINITY, |m, (&r, &v)| if r - v < m { r - v } else { m })
    }

    fn min(self, x: &[f64]) -> f64 {
        x.iter()
            .fold(f64::INFINITY, |m, &x| if x < m { x } else { m })
    }
}

#[cfg(target_arch = "x86_64")]
pub(super) use x86::Avx2;

#[cfg(target_arch = "x86_64")]
mod x86 {
    use super::Kernels;
    use std::arch::x86_64::*;

    /// AVX2 kernels; only constructed on CPUs that support AVX2.
    #[derive(Clone, Copy)]
    pub(in super::super) struct Avx2(());

    impl Avx2 {
        /// `Some` if this CPU supports AVX2.
        pub(in super::super) fn detect() -> Option<Self> {
            std::is_x86_feature_detected!("avx2").then_some(Avx2(()))
        }
    }

    impl Kernels for Avx2 {
        #[inline]
        fn init(self, row: &[f64], v: &[f64], dist: &mut [f64]) -> f64 {
            // SAFETY: an `Avx2` exists only if the CPU supports AVX2.
            unsafe { init(row, v, dist) }
        }

        #[inline]
        fn relax(
            self,
            row: &[f64],
            price: &[f64],
            dist: &mut [f64],
            pred: &mut [usize],
            h: f64,
            i: usize,
        ) -> f64 {
            // SAFETY: an `Avx2` exists only if the CPU supports AVX2.
            unsafe { relax(row, price, dist, pred, h, i) }
        }

        #[inline]
        fn first_at(self, dist: &[f64], min: f64) -> usize {
            // SAFETY: an `Avx2` exists only if the CPU supports AVX2.
            unsafe { first_at(dist, min) }
        }

        #[inline]
        fn row_min(self, row: &[f64], v: &[f64]) -> f64 {
            // SAFETY: an `Avx2` exists only if the CPU supports AVX2.
            unsafe { row_min(row, v) }
        }

        #[inline]
        fn min(self, x: &[f64]) -> f64 {
            // SAFETY: an `Avx2` exists only if the CPU supports AVX2.
            unsafe { min(x) }
        }
    }

    /// Smallest of the four lanes.
    #[target_feature(enable = "avx2")]
    fn hmin(a: __m256d) -> f64 {
        let lo = _mm256_castpd256_pd128(a);
        let hi = _mm256_extractf128_pd::<1>(a);
        let m = _mm_min_pd(lo, hi);
        let m = _mm_min_sd(m, _mm_unpackhi_pd(m, m));
        _mm_cvtsd_f64(m)
    }

    #[target_feature(enable = "avx2")]
    fn init(row: &[f64], v: &[f64], dist: &mut [f64]) -> f64 {
        let n = dist.len();
        assert!(row.len() == n && v.len() == n);
        let mut acc = _mm256_set1_pd(f64::INFINITY);
        let mut k = 0;
        while k + 4 <= n {
            // SAFETY: k + 4 <= n and all three slices have length n.
            unsafe {
                let d = _mm256_sub_pd(
                    _mm256_loadu_pd(row.as_ptr().add(k)),
                    _mm256_loadu_pd(v.as_ptr().add(k)),
                );
                _mm256_storeu_pd(dist.as_mut_ptr().add(k), d);
                // min_pd(a, b) = a < b ? a : b, as the portable code.
                acc = _mm256_min_pd(d, acc);
            }
            k += 4;
        }
        let mut min = hmin(acc);
        for k in k..n {
            dist[k] = row[k] - v[k];
            min = if dist[k] < min { dist[k] } else { min };
        }
        min
    }

    #[target_feature(enable = "avx2")]
    fn relax(
        row: &[f64],
        price: &[f64],
        dist: &mut [f64],
        pred: &mut [usize],
        h: f64,
        i: usize,
    ) -> f64 {
        let n = dist.len();
        assert!(row.len() == n && price.len() == n && pred.len() == n);
        let hv = _mm256_set1_pd(h);
        let iv = _mm256_set1_epi64x(i as i64);
        let mut acc0 = _mm256_set1_pd(f64::INFINITY);
        let mut acc1 = acc0;
        let mut k = 0;
        while k + 8 <= n {
            // SAFETY: k + 8 <= n and all four slices have length n; `usize`
            // is 64 bits on x86-64, so each `pred` lane is one i64.
            unsafe {
                let r0 = _mm256_loadu_pd(row.as_ptr().add(k));
                let r1 = _mm256_loadu_pd(row.as_ptr().add(k + 4));
                let v0 = _mm256_loadu_pd(price.as_ptr().add(k));
                let v1 = _mm256_loadu_pd(price.as_ptr().add(k + 4));
                let d0 = _mm256_loadu_pd(dist.as_ptr().add(k));
                let d1 = _mm256_loadu_pd(dist.as_ptr().add(k + 4));
                let c0 = _mm256_sub_pd(_mm256_sub_pd(r0, v0), hv);
                let c1 = _mm256_sub_pd(_mm256_sub_pd(r1, v1), hv);
                let b0 = _mm256_cmp_pd::<_CMP_LT_OQ>(c0, d0);
                let b1 = _mm256_cmp_pd::<_CMP_LT_OQ>(c1, d1);
                let n0 = _mm256_min_pd(c0, d0);
                let n1 = _mm256_min_pd(c1, d1);
                _mm256_storeu_pd(dist.as_mut_ptr().add(k), n0);
                _mm256_storeu_pd(dist.as_mut_ptr().add(k + 4), n1);
                let p = pred.as_mut_ptr().add(k).cast::<i64>();
                _mm256_maskstore_epi64(p, _mm256_castpd_si256(b0), iv);
                _mm256_maskstore_epi64(p.add(4), _mm256_castpd_si256(b1), iv);
                acc0 = _mm256_min_pd(n0, acc0);
                acc1 = _mm256_min_pd(n1, acc1);
            }
            k += 8;
        }
        let mut min = hmin(_mm256_min_pd(acc0, acc1));
        for k in k..n {
            let cand = row[k] - price[k] - h;
            if cand < dist[k] {
                dist[k] = cand;
                pred[k] = i;
            }
            min = if dist[k] < min { dist[k] } else { min };
        }
        min
    }

    #[target_feature(enable = "avx2")]
    fn first_at(dist: &[f64], min: f64) -> usize {
        let n = dist.len();
        let mv = _mm256_set1_pd(min);
        let mut k = 0;
        while k + 4 <= n {
            // SAFETY: k + 4 <= n.
            let d = unsafe { _mm256_loadu_pd(dist.as_ptr().add(k)) };
            let mask = _mm256_movemask_pd(_mm256_cmp_pd::<_CMP_EQ_OQ>(d, mv));
            if mask != 0 {
                return k + mask.trailing_zeros() as usize;
            }
            k += 4;
        }
        let tail = dist[k..].iter().position(|&x| x == min);
        debug_assert!(tail.is_some(), "minimum {min} not in dist");
        k + tail.unwrap_or(0)
    }

    #[target_feature(enable = "avx2")]
    fn row_min(row: &[f64], v: &[f64]) -> f64 {
        let n = row.len();
        assert!(v.len() == n);
        let mut acc0 = _mm256_set1_pd(f64::INFINITY);
        let mut acc1 = acc0;
        let mut k = 0;
        while k + 8 <= n {
            // SAFETY: k + 8 <= n and both slices have length n.
            unsafe {
                let d0 = _mm256_sub_pd(
                    _mm256_loadu_pd(row.as_ptr().add(k)),
                    _mm256_loadu_pd(v.as_ptr().add(k)),
                );
                let d1 = _mm256_sub_pd(
                    _mm256_loadu_pd(row.as_ptr().add(k + 4)),
                    _mm256_loadu_pd(v.as_ptr().add(k + 4)),
                );
                acc0 = _mm256_min_pd(d0, acc0);
                acc1 = _mm256_min_pd(d1, acc1);
            }
            k += 8;
        }
        let mut min = hmin(_mm256_min_pd(acc0, acc1));
        for k in k..n {
            let d = row[k] - v[k];
            min = if d < min { d } else { min };
        }
        min
    }

    #[target_feature(enable = "avx2")]
    fn min(x: &[f64]) -> f64 {
        let n = x.len();
        let mut acc0 = _mm256_set1_pd(f64::INFINITY);
        let mut acc1 = acc0;
        let mut k = 0;
        while k + 8 <= n {
            // SAFETY: k + 8 <= n.
            unsafe {
                acc0 = _mm256_min_pd(_mm256_loadu_pd(x.as_ptr().add(k)), acc0);
                acc1 = _mm256_min_pd(_mm256_loadu_pd(x.as_ptr().add(k + 4)), acc1);
            }
            k += 8;
        }
        let mut min = hmin(_mm256_min_pd(acc0, acc1));
        for &x in &x[k..] {
            min = if x < min { x } else { min };
        }
        min
    }
}
