#!/usr/bin/env bash
# Builds every binary (coordinator, sim, agent) in release mode and runs the
# bundled demo: 20 robot processes form the hand-drawn letter "a".
# Extra arguments go to `coordinator demo` (e.g. --figure demo.png).
set -euo pipefail
cd "$(dirname "$0")/.."
cargo build --release --workspace --bins
exec target/release/coordinator demo "$@"
