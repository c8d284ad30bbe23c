//! End-to-end tests of the image half of the planner: decode -> LoG ->
//! Shi-Tomasi -> workspace metres -> d_min filter (issue 2, items 1-5).

use image::{GrayImage, ImageFormat, Luma};
use imageproc::drawing::{draw_filled_circle_mut, draw_filled_rect_mut};
use imageproc::rect::Rect;
use planner::corners::{CornerParams, good_features_to_track};
use planner::edges::laplacian_of_gaussian;
use planner::sketch::{DecodeError, DecodeLimits, decode};
use planner::targets::{ExtractError, TargetParams, extract_targets};
use std::io::Cursor;
use std::path::PathBuf;
use swarm_msgs::Vec2;

fn sketch_path(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../examples/sketches")
        .join(name)
}

fn png(img: &GrayImage) -> Vec<u8> {
    let mut out = Vec::new();
    img.write_to(&mut Cursor::new(&mut out), ImageFormat::Png)
        .unwrap();
    out
}

/// CRC-32 (ISO-HDLC) of PNG chunks, bitwise.
fn crc32(bytes: &[u8]) -> u32 {
    let mut crc = 0xffff_ffffu32;
    for &b in bytes {
        crc ^= b as u32;
        for _ in 0..8 {
            crc = if crc & 1 != 0 {
                (crc >> 1) ^ 0xedb8_8320
            } else {
                crc >> 1
            };
        }
    }
    !crc
}

fn chunk(kind: &[u8; 4], data: &[u8]) -> Vec<u8> {
    let mut out = (data.len() as u32).to_be_bytes().to_vec();
    let mut body = kind.to_vec();
    body.extend_from_slice(data);
    out.extend_from_slice(&body);
    out.extend_from_slice(&crc32(&body).to_be_bytes());
    out
}

/// A PNG whose IHDR claims `width x height` 8-bit grey pixels, followed by
/// a tiny IDAT and IEND (the pixel data does not match; the header is valid).
fn png_with_header(width: u32, height: u32) -> Vec<u8> {
    let mut out = b"\x89PNG\r\n\x1a\n".to_vec();
    let mut ihdr = width.to_be_bytes().to_vec();
    ihdr.extend_from_slice(&height.to_be_bytes());
    ihdr.extend_from_slice(&[8, 0, 0, 0, 0]);
    out.extend(chunk(b"IHDR", &ihdr));
    out.extend(chunk(
        b"IDAT",
        &[0x78, 0x9c, 0x03, 0x00, 0x00, 0x00, 0x00, 0x01],
    ));
    out.extend(chunk(b"IEND", &[]));
    out
}

/// Thick (`t` px) closed polygon through `pts`, drawn with round caps.
fn thick_polygon(img: &mut GrayImage, pts: &[(f32, f32)], t: i32) {
    for i in 0..pts.len() {
        let (a, b) = (pts[i], pts[(i + 1) % pts.len()]);
        let n = ((b.0 - a.0).hypot(b.1 - a.1)).ceil() as usize;
        for k in 0..=n {
            let u = k as f32 / n as f32;
            let p = (a.0 + u * (b.0 - a.0), a.1 + u * (b.1 - a.1));
            draw_filled_circle_mut(
                img,
                (p.0.round() as i32, p.1.round() as i32),
                t / 2,
                Luma([0]),
            );
        }
    }
}

fn white(w: u32, h: u32) -> GrayImage {
    GrayImage::from_pixel(w, h, Luma([255]))
}

/// Every point of `want` has a point of `got` within `tol` (and vice versa
/// when the counts are equal).
fn assert_near_each(got: &[Vec2], want: &[Vec2], tol: f64) {
    for w in want {
        let d = got
            .iter()
            .map(|g| (g - w).norm())
            .fold(f64::INFINITY, f64::min);
        assert!(d <= tol, "no point near {w:?} (nearest {d}) in {got:?}");
    }
}

#[test]
fn thick_square_gives_its_four_corners_first() {
    let mut img = white(640, 480);
    // 8 px thick strokes, vertices at (170,90) (470,90) (470,390) (170,390).
    for r in [
        Rect::at(166, 86).of_size(308, 8),
        Rect::at(166, 386).of_size(308, 8),
        Rect::at(166, 86).of_size(8, 308),
        Rect::at(466, 86).of_size(8, 308),
    ] {
        draw_filled_rect_mut(&mut img, r, Luma([0]));
    }
    let log = laplacian_of_gaussian(&img, 2.0).unwrap();
    let corners = good_features_to_track(&log, &CornerParams::default()).unwrap();
    let strongest = &corners[..8.min(corners.len())];
    for (vx, vy) in [(170.0, 90.0), (470.0, 90.0), (470.0, 390.0), (170.0, 390.0)] {
        assert!(
            strongest
                .iter()
                .any(|c| (c.x - vx).abs() <= 6.0 && (c.y - vy).abs() <= 6.0),
            "no strong corner near ({vx}, {vy}): {strongest:?}"
        );
    }
    // At the target level the square is exactly its four vertices.
    let ex = extract_targets(&img, &TargetParams::default()).unwrap();
    let t = ex.transform;
    let vertices: Vec<Vec2> = [(170.0, 90.0), (470.0, 90.0), (470.0, 390.0), (170.0, 390.0)]
        .iter()
        .map(|&(x, y)| t.apply(x, y))
        .collect();
    assert_eq!(ex.targets.len(), 4, "{:?}", ex.targets);
    assert_near_each(&ex.targets, &vertices, 6.0 * t.scale);
}

#[test]
fn thick_triangle_gives_three_targets_at_its_vertices() {
    let mut img = white(640, 480);
    let pts = [(320.0, 60.0), (560.0, 420.0), (80.0, 420.0)];
    thick_polygon(&mut img, &pts, 8);
    let ex = extract_targets(&img, &TargetParams::default()).unwrap();
    let want: Vec<Vec2> = pts
        .iter()
        .map(|&(x, y)| ex.transform.apply(x as f64, y as f64))
        .collect();
    // The vertices are the three strongest targets; the stair-stepped
    // slanted sides add weaker ones at the default 1% quality level.
    // Acute vertices of a thick stroke: the corner sits within ~2 stroke
    // widths of the drawn vertex.
    let tol = 16.0 * ex.transform.scale;
    assert!(ex.targets.len() >= 3);
    assert_near_each(&ex.targets[..3], &want, tol);
    assert_near_each(&want, &ex.targets[..3], tol);
    // With a stricter quality level only the vertices remain.
    let strict = TargetParams {
        corners: CornerParams {
            quality_level: 0.2,
            ..CornerParams::default()
        },
        ..TargetParams::default()
    };
    let ex = extract_targets(&img, &strict).unwrap();
    assert_eq!(ex.targets.len(), 3, "{:?}", ex.targets);
    assert_near_each(&ex.targets, &want, tol);
}

/// Thick axis-aligned strokes (x0, y0, x1, y1), 8 px wide.
fn bars(img: &mut GrayImage, bars: &[(i32, i32, i32, i32)]) {
    for &(x0, y0, x1, y1) in bars {
        let rect = Rect::at(x0.min(x1) - 4, y0.min(y1) - 4)
            .of_size((x1 - x0).unsigned_abs() + 8, (y1 - y0).unsigned_abs() + 8);
        draw_filled_rect_mut(img, rect, Luma([0]));
    }
}

#[test]
fn rotating_the_image_by_90_degrees_rotates_the_targets() {
    // A square canvas keeps the scale; an "L" beside a rectangle makes a
    // wrong rotation or a mirror image visible. Axis-aligned strokes stay
    // exact under rotation, so every target is a drawn corner.
    let mut img = white(600, 600);
    bars(
        &mut img,
        &[
            (100, 80, 100, 500),
            (100, 500, 400, 500),
            (300, 100, 500, 100),
            (300, 250, 500, 250),
            (300, 100, 300, 250),
            (500, 100, 500, 250),
        ],
    );
    let params = TargetParams::default();
    let a = extract_targets(&img, &params).unwrap();
    let b = extract_targets(&image::imageops::rotate90(&img), &params).unwrap();
    // rotate90 turns the picture clockwise: (X, Y) -> (Y, -X) in y-up metres.
    let want: Vec<Vec2> = a.targets.iter().map(|p| Vec2::new(p.y, -p.x)).collect();
    assert_eq!(a.targets.len(), 7, "{:?}", a.targets);
    assert_eq!(b.targets.len(), want.len());
    // Within one stroke width: equal-score corners of a stroke's outline
    // are ordered by raster position, which the rotation changes.
    let tol = 10.0 * a.transform.scale;
    assert_near_each(&b.targets, &want, tol);
    assert_near_each(&want, &b.targets, tol);
}

#[test]
fn the_top_of_the_sketch_is_positive_y() {
    let mut img = white(1280, 800);
    draw_filled_circle_mut(&mut img, (200, 60), 6, Luma([0]));
    let ex = extract_targets(&img, &TargetParams::default()).unwrap();
    assert_eq!(ex.targets.len(), 1, "a single dot gives one target");
    let p = ex.targets[0];
    assert!(p.y > 0.6 && p.x < -0.8, "top-left mark landed at {p:?}");
    let mut img = white(1280, 800);
    draw_filled_circle_mut(&mut img, (1100, 740), 6, Luma([0]));
    let p = extract_targets(&img, &TargetParams::default())
        .unwrap()
        .targets[0];
    assert!(p.y < -0.6 && p.x > 0.8, "bottom-right mark landed at {p:?}");
}

#[test]
fn decode_errors_are_specific() {
    let d = DecodeLimits::default();
    assert!(matches!(
        decode(b"this is not an image", &d),
        Err(DecodeError::NotAnImage)
    ));
    let full = png(&image::open(sketch_path("letter_a.png"))
        .unwrap()
        .into_luma8());
    let truncated = &full[..full.len() / 2];
    assert!(matches!(
        decode(truncated, &d),
        Err(DecodeError::Corrupt(_))
    ));
    assert!(matches!(
        decode(&png_with_header(0, 0), &d),
        Err(DecodeError::ZeroSize {
            width: 0,
            height: 0
        })
    ));
    // 10^10 pixels: refused from the header, before any pixel buffer exists.
    let err = decode(&png_with_header(100_000, 100_000), &d).unwrap_err();
    assert!(
        matches!(
            err,
            DecodeError::TooLarge {
                width: 100_000,
                height: 100_000,
                ..
            }
        ),
        "{err:?}"
    );
    assert!(err.to_string().contains("100000 x 100000"), "{err}");
    assert!(err.to_string().contains("8192 x 8192"), "{err}");
}

#[test]
fn blank_and_black_canvases_are_refused_with_advice() {
    let d = DecodeLimits::default();
    let blank = decode(&png(&white(1280, 800)), &d).unwrap();
    let err = extract_targets(&blank, &TargetParams::default()).unwrap_err();
    assert_eq!(err, ExtractError::EmptyCanvas);
    assert!(err.to_string().starts_with("Draw something first"));
    let black = decode(&png(&GrayImage::new(1280, 800)), &d).unwrap();
    assert_eq!(
        extract_targets(&black, &TargetParams::default()),
        Err(ExtractError::NoStrokes)
    );
}

#[test]
fn a_dense_scribble_is_capped_not_slow() {
    let mut img = white(1280, 800);
    let mut state = 7u64;
    let mut next = |m: u64| {
        state = state
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((state >> 33) % m) as f32
    };
    for _ in 0..400 {
        let (x, y) = (next(1280), next(800));
        let (u, v) = (next(1280), next(800));
        imageproc::drawing::draw_line_segment_mut(&mut img, (x, y), (u, v), Luma([0]));
    }
    let params = TargetParams {
        corners: CornerParams {
            max_corners: 3000,
            ..CornerParams::default()
        },
        ..TargetParams::default()
    };
    let ex = extract_targets(&img, &params).unwrap();
    assert_eq!(ex.corners.len(), 3000, "the corner cap applies");
    assert_eq!(ex.targets.len(), 20, "at most N targets");
    for (i, a) in ex.targets.iter().enumerate() {
        for b in &ex.targets[i + 1..] {
            assert!((a - b).norm() >= params.d_min);
        }
    }
}

/// Golden value: the bundled letter "a" gives 7 targets at the default
/// settings (3.2 x 2.0 m arena, 0.2 m margin, d_min 0.35 m, sigma 2 px),
/// matching the paper's example. Observed with the AVX2+FMA code path
/// (bit-identical to OpenCV 5.1); a CPU without FMA rounds differently and
/// could change near-tie corners.
#[test]
fn letter_a_gives_the_golden_target_count() {
    let img = decode(
        &std::fs::read(sketch_path("letter_a.png")).unwrap(),
        &DecodeLimits::default(),
    )
    .unwrap();
    let ex = extract_targets(&img, &TargetParams::default()).unwrap();
    assert_eq!(ex.targets.len(), 7, "{:?}", ex.targets);
    let p = TargetParams::default();
    let inner = p.arena.inner(p.margin);
    for q in &ex.targets {
        assert!(inner.contains(q.x, q.y), "{q:?}");
    }
    // The same drawing saved as JPEG still gives about the same formation.
    let mut jpeg = Vec::new();
    img.write_to(&mut Cursor::new(&mut jpeg), ImageFormat::Jpeg)
        .unwrap();
    let from_jpeg = decode(&jpeg, &DecodeLimits::default()).unwrap();
    let n = extract_targets(&from_jpeg, &TargetParams::default())
        .unwrap()
        .targets
        .len();
    assert!((6..=8).contains(&n), "JPEG gave {n} targets");
}

#[test]
fn every_bundled_sketch_gives_4_to_20_targets_and_grid_dense_hundreds() {
    for name in [
        "square",
        "triangle",
        "star",
        "heart",
        "arrow",
        "house",
        "zigzag",
        "big_house",
    ] {
        let bytes = std::fs::read(sketch_path(&format!("{name}.png"))).unwrap();
        let img = decode(&bytes, &DecodeLimits::default()).unwrap();
        let params = TargetParams {
            max_targets: usize::MAX,
            ..TargetParams::default()
        };
        let n = extract_targets(&img, &params).unwrap().targets.len();
        assert!((4..=20).contains(&n), "{name}: {n} targets");
    }
    let img = decode(
        &std::fs::read(sketch_path("grid_dense.png")).unwrap(),
        &DecodeLimits::default(),
    )
    .unwrap();
    let big = TargetParams {
        d_min: 0.3,
        max_targets: 2000,
        arena: swarm_msgs::Arena::centered(12.0, 8.0).unwrap(),
        margin: 0.2,
        ..TargetParams::default()
    };
    let n = extract_targets(&img, &big).unwrap().targets.len();
    assert!(n >= 500, "grid_dense on 12 x 8 m: {n} targets");
}
