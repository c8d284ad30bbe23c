//! Where things are: the workspace's binaries, the repository, its bundled
//! sketches, and a scratch directory per test.

use std::path::PathBuf;

/// The directory of the workspace's binaries (target/debug or
/// target/release, next to the test executable's `deps/`), unless
/// `SKETCHSWARM_BIN_DIR` says otherwise.
pub fn bin_dir() -> PathBuf {
    if let Some(dir) = std::env::var_os("SKETCHSWARM_BIN_DIR") {
        return PathBuf::from(dir);
    }
    let exe = std::env::current_exe().expect("the test knows its own path");
    let deps = exe.parent().expect("tests live in target/<profile>/deps");
    deps.parent().expect("deps has a parent").to_path_buf()
}

/// Path of a workspace binary; panics with the command to build it.
pub fn binary(name: &str) -> PathBuf {
    let path = bin_dir().join(name);
    assert!(
        path.is_file(),
        "{} is missing: run `cargo build --workspace --bins` first (scripts/test.sh does)",
        path.display()
    );
    path
}

/// The repository root: the parent of the `tests/` package that `cargo
/// test` runs (it sets `CARGO_MANIFEST_DIR` for the test process), else
/// the one this library was compiled in. The run-time value comes first:
/// two checkouts sharing one target dir share this library's build, and
/// the compiled-in path would be the other checkout's.
pub fn repo_root() -> PathBuf {
    std::env::var_os("CARGO_MANIFEST_DIR")
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from(env!("CARGO_MANIFEST_DIR")))
        .parent()
        .expect("tests/ is inside the repository")
        .to_path_buf()
}

/// Path of the bundled sketch `examples/sketches/NAME`, as an argument.
pub fn sketch(name: &str) -> String {
    repo_root()
        .join("examples/sketches")
        .join(name)
        .display()
        .to_string()
}

/// The bundled letter "a" (`examples/sketches/letter_a.png`), the paper's
/// example.
pub fn letter_a() -> String {
    sketch("letter_a.png")
}

/// A fresh, empty scratch directory for one test.
pub fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("sketchswarm-e2e-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("temp dir is writable");
    dir
}
