//! docs/protocol.md against the Rust types: every `#[repr(C)]` payload's
//! size, alignment, iceoryx2 type name and each field's offset, size and
//! type, as the compiler lays them out. The document's layout tables are
//! parsed and compared row by row; a field added to a struct and not to
//! this test does not compile (the destructuring pattern names every
//! field), and one not in the document fails the test, which prints the
//! table the document should hold.

use iceoryx2::prelude::ZeroCopySend;
use std::mem::{align_of, offset_of, size_of};
use swarm_msgs::{
    Assignment, Command, Motion, MotionSample, Neighbour, Pose, Proximity, ProximityReading,
    Sensor, SimControl, SimStatus,
};

#[derive(Debug, PartialEq)]
struct Field {
    offset: usize,
    size: usize,
    name: String,
    ty: String,
}

#[derive(Debug, PartialEq)]
struct Layout {
    name: String,
    size: usize,
    align: usize,
    type_name: String,
    fields: Vec<Field>,
}

/// The layout of `$ty` with every field listed (all of them, in order,
/// each with its type: both checked by the compiler).
macro_rules! layout {
    ($ty:ident { $($field:ident : $fty:ty),* $(,)? }) => {{
        #[allow(dead_code)]
        fn every_field_named(v: $ty) {
            let $ty { $($field: _),* } = v;
            $(let _: $fty = v.$field;)*
        }
        Layout {
            name: stringify!($ty).to_string(),
            size: size_of::<$ty>(),
            align: align_of::<$ty>(),
            // SAFETY: type_name only returns the derive's string constant.
            type_name: unsafe { <$ty as ZeroCopySend>::type_name() }.to_string(),
            fields: vec![$(Field {
                offset: offset_of!($ty, $field),
                size: size_of::<$fty>(),
                name: stringify!($field).to_string(),
                ty: stringify!($fty).replace(" ;", ";"),
            }),*],
        }
    }};
}

fn rust_layouts() -> Vec<Layout> {
    vec![
        layout!(Pose {
            step: u64,
            time_s: f64,
            x: f64,
            y: f64,
            theta: f64,
            v: f64,
            w: f64,
            robot: u32,
            flags: u32,
        }),
        layout!(ProximityReading { dx: f64, dy: f64 }),
        layout!(Proximity {
            step: u64,
            robot: u32,
            count: u32,
            readings: [ProximityReading; 8],
        }),
        layout!(Sensor {
            step: u64,
            robot: u32,
            neighbour_count: u32,
            own: Pose,
            proximity: Proximity,
            neighbours: [Pose; 16],
        }),
        layout!(Command {
            step: u64,
            epoch: u64,
            v: f64,
            w: f64,
            robot: u32,
            neighbour_count: u32,
            neighbours: [u32; 16],
        }),
        layout!(Neighbour {
            robot: u32,
            _reserved: u32,
            desired_distance: f64,
            offset: [f64; 2],
        }),
        layout!(Assignment {
            epoch: u64,
            robot: u32,
            role: u32,
            law: u32,
            neighbour_count: u32,
            gain: f64,
            displacement_gain: f64,
            max_speed: f64,
            target_index: u32,
            route_len: u32,
            target: [f64; 2],
            neighbours: [Neighbour; 16],
            route: [[f64; 2]; 8],
        }),
        layout!(MotionSample {
            t: f64,
            offset: [f64; 2],
            turn: f64,
        }),
        layout!(Motion {
            epoch: u64,
            start_s: f64,
            pivot: [f64; 2],
            flags: u32,
            len: u32,
            samples: [MotionSample; 64],
        }),
        layout!(SimControl {
            seq: u64,
            command: u32,
            pause_at_step: u32,
            retired: [u64; 16],
            bridged: [u64; 16],
        }),
        layout!(SimStatus {
            step: u64,
            time_s: f64,
            contacts: u64,
            rejected_commands: u64,
            clamped_commands: u64,
            halted: u32,
            robots: u32,
            step_latency_us: u64,
            responsive: u32,
            paused: u32,
            min_epoch: u64,
            epoch_lagging: u32,
            mode: u32,
            step_period_us: u64,
        }),
    ]
}

/// The table docs/protocol.md should hold for `l` (the meaning column is
/// the document's own and not compared).
fn expected_table(l: &Layout) -> String {
    let mut s = format!(
        "<!-- layout {}: size {}, align {}, type name \"{}\" -->\n| offset | size | field | type | meaning |\n|---:|---:|---|---|---|\n",
        l.name, l.size, l.align, l.type_name
    );
    for f in &l.fields {
        s += &format!(
            "| {} | {} | `{}` | `{}` | ... |\n",
            f.offset, f.size, f.name, f.ty
        );
    }
    s
}

/// Parses the layout tables of the document: a `<!-- layout NAME: size S,
/// align A, type name "T" -->` line, a header and a rule, then one row per
/// field until the first line that is not a table row.
fn doc_layouts(doc: &str) -> Vec<Layout> {
    let mut out = Vec::new();
    let mut lines = doc.lines().peekable();
    while let Some(line) = lines.next() {
        let Some(rest) = line.trim().strip_prefix("<!-- layout ") else {
            continue;
        };
        let rest = rest
            .strip_suffix("-->")
            .expect("a layout marker ends with -->")
            .trim();
        let (name, rest) = rest.split_once(':').expect("layout NAME: ...");
        let number = |key: &str| -> usize {
            let at = rest
                .find(key)
                .unwrap_or_else(|| panic!("{name}: no `{key}`"));
            rest[at + key.len()..]
                .trim_start()
                .split(|c: char| !c.is_ascii_digit())
                .next()
                .and_then(|n| n.parse().ok())
                .unwrap_or_else(|| panic!("{name}: `{key}` has no number"))
        };
        let type_name = rest
            .split('"')
            .nth(1)
            .unwrap_or_else(|| panic!("{name}: no quoted type name"))
            .to_string();
        let (size, align) = (number("size"), number("align"));
        lines.next().expect("table header");
        lines.next().expect("table rule");
        let mut fields = Vec::new();
        while let Some(row) = lines.peek().filter(|r| r.trim_start().starts_with('|')) {
            let cells: Vec<&str> = row
                .trim()
                .trim_matches('|')
                .split('|')
                .map(str::trim)
                .collect();
            assert!(cells.len() >= 4, "{name}: short row {row:?}");
            let parse = |c: &str| -> usize {
                c.parse()
                    .unwrap_or_else(|_| panic!("{name}: {c:?} is not a number in {row:?}"))
            };
            fields.push(Field {
                offset: parse(cells[0]),
                size: parse(cells[1]),
                name: cells[2].trim_matches('`').to_string(),
                ty: cells[3].trim_matches('`').to_string(),
            });
            lines.next();
        }
        out.push(Layout {
            name: name.trim().to_string(),
            size,
            align,
            type_name,
            fields,
        });
    }
    out
}

fn protocol_doc() -> String {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../docs/protocol.md");
    std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{path}: {e}"))
}

#[test]
fn the_protocol_document_gives_every_payload_as_the_compiler_lays_it_out() {
    let doc = doc_layouts(&protocol_doc());
    for rust in rust_layouts() {
        let Some(documented) = doc.iter().find(|d| d.name == rust.name) else {
            panic!(
                "docs/protocol.md has no layout table of {}; it should read:\n{}",
                rust.name,
                expected_table(&rust)
            );
        };
        assert_eq!(
            documented,
            &rust,
            "docs/protocol.md's {} differs from the Rust type; it should read:\n{}",
            rust.name,
            expected_table(&rust)
        );
    }
    let known: Vec<String> = rust_layouts().into_iter().map(|l| l.name).collect();
    for d in &doc {
        assert!(
            known.contains(&d.name),
            "docs/protocol.md lays out {}, which is no payload",
            d.name
        );
    }
}

#[test]
fn every_payload_has_a_stable_type_name_of_its_own() {
    let layouts = rust_layouts();
    for l in &layouts {
        assert_eq!(l.type_name, format!("sketchswarm::{}", l.name));
        // Not the compiler's path (which moves with the module).
        assert!(!l.type_name.contains("swarm_msgs"), "{}", l.type_name);
    }
}

#[test]
fn the_parser_catches_a_wrong_offset() {
    let rust = rust_layouts().remove(0);
    let good = expected_table(&rust);
    assert_eq!(doc_layouts(&good), vec![rust_layouts().remove(0)]);
    let bad = good.replacen("| 8 | 8 | `time_s`", "| 16 | 8 | `time_s`", 1);
    assert_ne!(bad, good);
    assert_ne!(doc_layouts(&bad), vec![rust_layouts().remove(0)]);
}
