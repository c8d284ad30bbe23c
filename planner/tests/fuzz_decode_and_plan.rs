//! A bounded run of the `decode_and_plan` fuzz target's check (the same
//! code, `fuzz/checks/decode_and_plan.rs`) over the bundled sketches and
//! 5,000 seeded mutations of them: damaged PNGs and JPEGs must give targets
//! or an error, never a panic.

#[path = "../../fuzz/checks/decode_and_plan.rs"]
mod checks;
#[path = "../../fuzz/checks/mutate.rs"]
mod mutate;

#[test]
fn damaged_sketches_give_targets_or_an_error_never_a_panic() {
    let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/../examples/sketches");
    let mut seeds: Vec<Vec<u8>> = std::fs::read_dir(dir)
        .expect("the bundled sketches")
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x == "png"))
        .map(|p| std::fs::read(p).unwrap())
        .collect();
    assert!(seeds.len() >= 5, "bundled sketches missing");
    // A small image of each decoder keeps the mutated inputs quick to plan.
    let small = image::RgbImage::from_fn(64, 48, |x, y| {
        if (x as i32 - 32).abs() + (y as i32 - 24).abs() == 16 {
            image::Rgb([0, 0, 0])
        } else {
            image::Rgb([255, 255, 255])
        }
    });
    for format in [image::ImageFormat::Png, image::ImageFormat::Jpeg] {
        let mut bytes = std::io::Cursor::new(Vec::new());
        small.write_to(&mut bytes, format).unwrap();
        seeds.push(bytes.into_inner());
    }
    let inputs = mutate::mutations(&seeds, 5_000, 1);
    for input in &inputs {
        checks::check(input);
    }
}
