#!/usr/bin/env bash
# Runs every test of the workspace: unit, property, golden and end-to-end
# (the e2e tests spawn the real coordinator, sim and agent binaries, so they
# are built first). Usage: scripts/test.sh [extra cargo test args]
set -euo pipefail
cd "$(dirname "$0")/.."
# Tests and examples too, so that this build and `cargo test` resolve the
# same features and share every artifact (built once, not twice).
cargo build --workspace --bins --tests --examples
cargo test --workspace "$@"
