//! Laplacian of Gaussian (LoG) edge response of a sketch: step 1 of the
//! paper's pipeline ("Laplacian of Gaussian edges", REFERENCE.md section 1).
//!
//! `LoG = Laplacian(G_sigma * I)`: a separable Gaussian blur (kernel radius
//! `ceil(3 sigma)`, i.e. about 6 sigma wide, weights `exp(-x^2 / 2 sigma^2)`
//! normalised to sum 1, exactly as OpenCV's `getGaussianKernel`), then the 3x3
//! four-neighbour Laplacian `[0 1 0; 1 -4 1; 0 1 0]` (OpenCV
//! `Laplacian(ksize = 1)`). Both steps use the border rule REFLECT_101
//! (`dcb|abcd|cba`), OpenCV's default.
//!
//! Hand-written rather than imageproc: imageproc's Gaussian blur ran 8-13x
//! slower than OpenCV on a 1280x800 canvas (REFERENCE.md) and the planner must
//! be at least twice as fast as OpenCV. This version streams rows (the
//! vertical pass reads `u8` rows directly, the horizontal pass and the
//! Laplacian work on three cached rows), so the working set stays in cache;
//! the inner loops are zipped slices that the compiler auto-vectorises, and
//! the image is split into horizontal bands over up to two threads.

use image::GrayImage;
use thiserror::Error;

/// Default Gaussian scale for [`laplacian_of_gaussian`], in pixels.
///
/// Chosen for pen strokes 3-15 px wide on a 1280x800 canvas: sigma = 2 px
/// (kernel 13 px) smooths the hand jitter and JPEG block noise of a stroke
/// outline, while staying below half the width of all but the thinnest
/// strokes, so each stroke still shows two separate edge responses (one per
/// side) and a drawn corner stays a sharp, well localised corner of the
/// response (a blur much wider than the stroke would round corners off by
/// about sigma). It is also the value usually used for LoG (REFERENCE.md).
pub const DEFAULT_SIGMA: f32 = 2.0;

/// Largest accepted sigma: a kernel of radius 3 * 64 px already averages a
/// sixth of a 1280 px canvas; beyond this a sketch has no corners left.
pub const MAX_SIGMA: f32 = 64.0;

/// A single-channel `f32` image, row-major, `width * height` values.
///
/// Coordinates: `x` to the right (column), `y` down (row), as in the image.
#[derive(Debug, Clone, PartialEq)]
pub struct Grid {
    width: usize,
    height: usize,
    data: Vec<f32>,
}

/// Why a [`Grid`] could not be built.
#[derive(Debug, Clone, PartialEq, Eq, Error)]
pub enum GridError {
    /// The number of values is not `width * height`.
    #[error(
        "grid data has {len} values but {width} x {height} needs {expected}: pass exactly width * height values, row by row"
    )]
    WrongLength {
        /// Width asked for.
        width: usize,
        /// Height asked for.
        height: usize,
        /// Values given.
        len: usize,
        /// `width * height` (saturating).
        expected: usize,
    },
}

impl Grid {
    /// A `width x height` grid of zeros.
    pub fn zeros(width: usize, height: usize) -> Grid {
        Grid {
            width,
            height,
            data: vec![0.0; width * height],
        }
    }

    /// Wraps row-major `data`; it must hold exactly `width * height` values.
    pub fn from_vec(width: usize, height: usize, data: Vec<f32>) -> Result<Grid, GridError> {
        let expected = width.saturating_mul(height);
        if data.len() != expected {
            return Err(GridError::WrongLength {
                width,
                height,
                len: data.len(),
                expected,
            });
        }
        Ok(Grid {
            width,
            height,
            data,
        })
    }

    /// Width in pixels (number of columns).
    pub fn width(&self) -> usize {
        self.width
    }

    /// Height in pixels (number of rows).
    pub fn height(&self) -> usize {
        self.height
    }

    /// All values, row-major.
    pub fn data(&self) -> &[f32] {
        &self.data
    }

    /// Row `y` (`0` is the top); panics if `y >= height` like slice indexing.
    pub fn row(&self, y: usize) -> &[f32] {
        &self.data[y * self.width..(y + 1) * self.width]
    }

    /// The value at column `x`, row `y`, or `None` outside the grid.
    pub fn get(&self, x: usize, y: usize) -> Option<f32> {
        (x < self.width && y < self.height).then(|| self.data[y * self.width + x])
    }

    /// Consumes the grid, returning its row-major values.
    pub fn into_vec(self) -> Vec<f32> {
        self.data
    }

    /// A picture of the grid for figures: `|value|` scaled so the largest
    /// magnitude is black (0) and zero is white (255), like ink on paper.
    pub fn to_gray_image(&self) -> GrayImage {
        let peak = self
            .data
            .iter()
            .filter(|v| v.is_finite())
            .fold(0.0f32, |m, v| m.max(v.abs()));
        let scale = if peak > 0.0 { 255.0 / peak } else { 0.0 };
        let pixels = self
            .data
            .iter()
            .map(|v| {
                let m = if v.is_finite() { v.abs() } else { peak };
                255 - (m * scale).round().clamp(0.0, 255.0) as u8
            })
            .collect();
        GrayImage::from_raw(self.width as u32, self.height as u32, pixels)
            .expect("width * height pixels")
    }
}

/// Why [`laplacian_of_gaussian`] refused its input.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum EdgeError {
    /// sigma is NaN, infinite, not positive or above [`MAX_SIGMA`].
    #[error(
        "edge blur sigma {0} px is not usable: pass a finite value in (0, {max}] px (the default is {def})",
        max = MAX_SIGMA,
        def = DEFAULT_SIGMA
    )]
    InvalidSigma(f32),
    /// The image has no pixels.
    #[error("the sketch image is empty (0 x 0 pixels): draw on a canvas of at least 1 x 1 pixel")]
    EmptyImage,
}

/// REFLECT_101 index: maps any `i` into `0..n` by mirroring about the first
/// and last sample without repeating them (`... 2 1 | 0 1 2 ... n-1 | n-2 ...`).
pub(crate) fn reflect101(i: isize, n: usize) -> usize {
    if n == 1 {
        return 0;
    }
    let period = 2 * (n as isize - 1);
    let m = i.rem_euclid(period);
    if m >= n as isize {
        (period - m) as usize
    } else {
        m as usize
    }
}

/// The non-negative half of the normalised Gaussian kernel
/// (`w[0]` is the centre), radius `ceil(3 sigma)` (at least 1); computed in
/// `f64` and rounded to `f32`, as OpenCV's `getGaussianKernel(2r+1, sigma)`.
pub fn gaussian_half_kernel(sigma: f32) -> Vec<f32> {
    let radius = ((3.0 * sigma as f64).ceil() as usize).max(1);
    let s2 = 2.0 * (sigma as f64) * (sigma as f64);
    let full: Vec<f64> = (0..=2 * radius)
        .map(|i| {
            let x = i as f64 - radius as f64;
            (-(x * x) / s2).exp()
        })
        .collect();
    let sum: f64 = full.iter().sum();
    full[radius..].iter().map(|w| (w / sum) as f32).collect()
}

/// Number of horizontal bands (threads) to split `height` rows into.
pub(crate) fn band_count(height: usize) -> usize {
    static CORES: std::sync::OnceLock<usize> = std::sync::OnceLock::new();
    let cores = *CORES.get_or_init(|| {
        std::thread::available_parallelism()
            .map(|n| n.get())
            .unwrap_or(1)
            .min(2)
    });
    // A band below ~64 rows costs more in thread start-up than it saves.
    cores.min(height / 64).max(1)
}

/// Laplacian of Gaussian of `img` (REFERENCE.md: "Gaussian blur (sigma ~2,
/// kernel ~6 sigma wide), then the 3x3 Laplacian").
///
/// Sign: computed on raw intensities (no inversion), so with dark ink on a
/// light background the response is positive on the ink side of an edge and
/// negative on the paper side; a uniform area gives 0. Corner detection only
/// uses squared gradients of this response, so the sign does not matter there.
/// Values are in grey levels per pixel^2 (input 0..255).
pub fn laplacian_of_gaussian(img: &GrayImage, sigma: f32) -> Result<Grid, EdgeError> {
    if !(sigma.is_finite() && sigma > 0.0 && sigma <= MAX_SIGMA) {
        return Err(EdgeError::InvalidSigma(sigma));
    }
    let (w, h) = (img.width() as usize, img.height() as usize);
    if w == 0 || h == 0 {
        return Err(EdgeError::EmptyImage);
    }
    let kernel = gaussian_half_kernel(sigma);
    let src: &[u8] = img.as_raw();
    let mut out = Grid::zeros(w, h);
    let bands = band_count(h);
    let rows_per_band = h.div_ceil(bands);
    std::thread::scope(|scope| {
        let mut rest: &mut [f32] = &mut out.data;
        let mut y0 = 0;
        let mut handles = Vec::new();
        while y0 < h {
            let y1 = (y0 + rows_per_band).min(h);
            let (band, tail) = rest.split_at_mut((y1 - y0) * w);
            rest = tail;
            let kernel = &kernel;
            if y1 == h {
                // The last band runs on the calling thread.
                log_band(src, w, h, kernel, y0, band);
            } else {
                handles.push(scope.spawn(move || log_band(src, w, h, kernel, y0, band)));
            }
            y0 = y1;
        }
        for handle in handles {
            handle.join().expect("LoG band thread panicked");
        }
    });
    Ok(out)
}

/// Computes LoG rows `y0 .. y0 + out.len() / w` into `out`.
fn log_band(src: &[u8], w: usize, h: usize, kernel: &[f32], y0: usize, out: &mut [f32]) {
    let r = kernel.len() - 1;
    let mut padded = vec![0.0f32; w + 2 * r];
    // Three blurred rows, slot = row % 3, tagged with the row they hold.
    let mut ring = vec![0.0f32; 3 * w];
    let mut tags = [usize::MAX; 3];
    for (dy, out_row) in out.chunks_exact_mut(w).enumerate() {
        let y = y0 + dy;
        let rows = [
            reflect101(y as isize - 1, h),
            y,
            reflect101(y as isize + 1, h),
        ];
        for &row in &rows {
            let slot = row % 3;
            if tags[slot] != row {
                blur_row(
                    src,
                    w,
                    h,
                    kernel,
                    row,
                    &mut padded,
                    &mut ring[slot * w..(slot + 1) * w],
                );
                tags[slot] = row;
            }
        }
        let up = &ring[(rows[0] % 3) * w..][..w];
        let mid = &ring[(rows[1] % 3) * w..][..w];
        let down = &ring[(rows[2] % 3) * w..][..w];
        laplacian_row(up, mid, down, out_row);
    }
}

/// One row of the separable Gaussian blur: vertical pass straight from the
/// `u8` rows into `padded[r..r + w]`, REFLECT_101 padding, horizontal pass.
fn blur_row(
    src: &[u8],
    w: usize,
    h: usize,
    kernel: &[f32],
    y: usize,
    padded: &mut [f32],
    out: &mut [f32],
) {
    let r = kernel.len() - 1;
    let row = |i: isize| &src[reflect101(i, h) * w..][..w];
    {
        let acc = &mut padded[r..r + w];
        let k0 = kernel[0];
        for (a, &p) in acc.iter_mut().zip(row(y as isize)) {
            *a = k0 * p as f32;
        }
        for (k, &wk) in kernel.iter().enumerate().skip(1) {
            let above = row(y as isize - k as isize);
            let below = row(y as isize + k as isize);
            for ((a, &p), &q) in acc.iter_mut().zip(above).zip(below) {
                *a += wk * (p as f32 + q as f32);
            }
        }
    }
    for i in 1..=r {
        padded[r - i] = padded[r + reflect101(-(i as isize), w)];
        padded[r + w - 1 + i] = padded[r + reflect101((w - 1 + i) as isize, w)];
    }
    let k0 = kernel[0];
    for (o, &c) in out.iter_mut().zip(&padded[r..r + w]) {
        *o = k0 * c;
    }
    for (k, &wk) in kernel.iter().enumerate().skip(1) {
        let left = &padded[r - k..r - k + w];
        let right = &padded[r + k..r + k + w];
        for ((o, &p), &q) in out.iter_mut().zip(left).zip(right) {
            *o += wk * (p + q);
        }
    }
}

/// 4-neighbour Laplacian of the middle row, REFLECT_101 at the row ends.
fn laplacian_row(up: &[f32], mid: &[f32], down: &[f32], out: &mut [f32]) {
    let w = mid.len();
    let at = |x: isize| mid[reflect101(x, w)];
    let edge = |x: usize| up[x] + down[x] + at(x as isize - 1) + at(x as isize + 1) - 4.0 * mid[x];
    out[0] = edge(0);
    if w > 1 {
        out[w - 1] = edge(w - 1);
    }
    if w > 2 {
        let inner = out[1..w - 1]
            .iter_mut()
            .zip(&up[1..w - 1])
            .zip(&down[1..w - 1])
            .zip(&mid[..w - 2])
            .zip(&mid[2..])
            .zip(&mid[1..w - 1]);
        for (((((o, &u), &d), &l), &rt), &c) in inner {
            *o = u + d + l + rt - 4.0 * c;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use image::Luma;

    #[test]
    fn reflect101_mirrors_without_repeating_the_edge() {
        let n = 5;
        let got: Vec<usize> = (-3..8).map(|i| reflect101(i, n)).collect();
        assert_eq!(got, vec![3, 2, 1, 0, 1, 2, 3, 4, 3, 2, 1]);
        assert_eq!(reflect101(-7, 1), 0);
        assert_eq!(reflect101(3, 2), 1);
        assert_eq!(reflect101(-2, 2), 0);
    }

    #[test]
    fn kernel_is_normalised_and_13_taps_at_sigma_2() {
        let k = gaussian_half_kernel(2.0);
        assert_eq!(k.len(), 7);
        let sum: f32 = k[0] + 2.0 * k[1..].iter().sum::<f32>();
        assert!((sum - 1.0).abs() < 1e-6, "sum {sum}");
        assert!(k.windows(2).all(|p| p[0] > p[1]));
    }

    #[test]
    fn uniform_image_has_zero_response() {
        let img = GrayImage::from_pixel(40, 30, Luma([200]));
        let g = laplacian_of_gaussian(&img, 2.0).unwrap();
        assert!(g.data().iter().all(|v| v.abs() < 1e-3));
    }

    /// Straightforward reference: full-image blur (f64) then Laplacian.
    fn reference_log(img: &GrayImage, sigma: f32) -> Vec<f64> {
        let (w, h) = (img.width() as usize, img.height() as usize);
        let k = gaussian_half_kernel(sigma);
        let r = k.len() as isize - 1;
        let px = |x: isize, y: isize| {
            img.get_pixel(reflect101(x, w) as u32, reflect101(y, h) as u32)[0] as f64
        };
        let mut v = vec![0.0; w * h];
        for y in 0..h {
            for x in 0..w {
                v[y * w + x] = (-r..=r)
                    .map(|d| k[d.unsigned_abs()] as f64 * px(x as isize, y as isize + d))
                    .sum();
            }
        }
        let vv = |x: isize, y: isize| v[reflect101(y, h) * w + reflect101(x, w)];
        let mut b = vec![0.0; w * h];
        for y in 0..h as isize {
            for x in 0..w as isize {
                b[y as usize * w + x as usize] = (-r..=r)
                    .map(|d| k[d.unsigned_abs()] as f64 * vv(x + d, y))
                    .sum();
            }
        }
        let bb = |x: isize, y: isize| b[reflect101(y, h) * w + reflect101(x, w)];
        let mut out = vec![0.0; w * h];
        for y in 0..h as isize {
            for x in 0..w as isize {
                out[y as usize * w + x as usize] =
                    bb(x - 1, y) + bb(x + 1, y) + bb(x, y - 1) + bb(x, y + 1) - 4.0 * bb(x, y);
            }
        }
        out
    }

    fn noisy_image(w: u32, h: u32) -> GrayImage {
        let mut state = 12345u32;
        GrayImage::from_fn(w, h, |_, _| {
            state = state.wrapping_mul(1_664_525).wrapping_add(1_013_904_223);
            Luma([(state >> 24) as u8])
        })
    }

    #[test]
    fn matches_a_direct_reference_including_borders_and_bands() {
        // 150 rows -> two bands on a 2-core machine; 5 px wide tests reflection
        // of a kernel wider than the image.
        for (w, h, sigma) in [(37, 150, 2.0), (5, 9, 1.5), (1, 1, 2.0), (64, 3, 0.7)] {
            let img = noisy_image(w, h);
            let got = laplacian_of_gaussian(&img, sigma).unwrap();
            let want = reference_log(&img, sigma);
            for (i, (&g, &r)) in got.data().iter().zip(&want).enumerate() {
                assert!(
                    (g as f64 - r).abs() < 1e-3,
                    "{w}x{h} sigma {sigma}: pixel {i}: {g} vs {r}"
                );
            }
        }
    }

    #[test]
    fn dark_stroke_is_positive_inside() {
        let mut img = GrayImage::from_pixel(60, 60, Luma([255]));
        for y in 0..60 {
            for x in 26..34 {
                img.put_pixel(x, y, Luma([0]));
            }
        }
        let g = laplacian_of_gaussian(&img, 2.0).unwrap();
        assert!(g.get(27, 30).unwrap() > 1.0, "ink side positive");
        assert!(g.get(24, 30).unwrap() < -1.0, "paper side negative");
    }

    #[test]
    fn rejects_bad_sigma_and_empty_images() {
        let img = GrayImage::new(4, 4);
        for s in [0.0, -1.0, f32::NAN, f32::INFINITY, 65.0] {
            assert!(matches!(
                laplacian_of_gaussian(&img, s),
                Err(EdgeError::InvalidSigma(_))
            ));
        }
        assert_eq!(
            laplacian_of_gaussian(&GrayImage::new(0, 0), 2.0),
            Err(EdgeError::EmptyImage)
        );
    }

    #[test]
    fn grid_from_vec_checks_length() {
        assert!(Grid::from_vec(3, 2, vec![0.0; 6]).is_ok());
        assert!(matches!(
            Grid::from_vec(3, 2, vec![0.0; 5]),
            Err(GridError::WrongLength { expected: 6, .. })
        ));
        let g = Grid::from_vec(2, 2, vec![0.0, -2.0, 1.0, 0.0]).unwrap();
        let pic = g.to_gray_image();
        assert_eq!(pic.as_raw(), &vec![255, 0, 127, 255]);
        assert_eq!(g.get(1, 0), Some(-2.0));
        assert_eq!(g.get(2, 0), None);
    }
}
