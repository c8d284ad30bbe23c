#!/usr/bin/env bash
# The first command of the README: builds the three programs the demo needs
# (coordinator, sim, agent; not the bridge or the test tools) in release
# mode and runs the bundled demo. Extra arguments go to `coordinator demo`
# (e.g. --figure demo.png).
set -euo pipefail
cd "$(dirname "$0")/.."
if [ ! -x target/release/coordinator ] || [ ! -x target/release/sim ] || [ ! -x target/release/agent ]; then
  echo "building 3 binaries (coordinator, sim, agent; about 400 crates) in release mode: half an hour or more the first time on two cores (BENCHMARKS.md, 'Fresh clone'), seconds afterwards" >&2
fi
cargo build --release --bin coordinator --bin sim --bin agent
# Every agent is a process with its own iceoryx2 ports: allow enough files.
ulimit -n "$(ulimit -Hn)" 2>/dev/null || true
exec target/release/coordinator demo "$@"
