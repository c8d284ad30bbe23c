#!/usr/bin/env bash
# Runs every test of the workspace: unit, property, golden and end-to-end
# (the e2e tests spawn the real coordinator, sim and agent binaries, so they
# are built first). Usage: scripts/test.sh [extra cargo test args]
set -euo pipefail
cd "$(dirname "$0")/.."
cargo build --workspace --bins
cargo test --workspace "$@"
