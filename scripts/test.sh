#!/usr/bin/env bash
# Runs every test of the workspace: unit, property, golden and end-to-end
# (the e2e tests spawn the real coordinator, sim, agent and bridge binaries,
# so they are built first). Sets up what the tests need on a fresh Debian
# machine with only the Rust toolchain: a high open-file limit (the e2e
# tests start hundreds of iceoryx2 services) and Debian's chromium for the
# browser tests (installed when run as root; otherwise it says what to
# install). Usage: scripts/test.sh [extra cargo test args]
set -euo pipefail
cd "$(dirname "$0")/.."

ulimit -n 65536 2>/dev/null || ulimit -n "$(ulimit -Hn)" 2>/dev/null || true
if [ "$(ulimit -n)" != unlimited ] && [ "$(ulimit -n)" -lt 4096 ]; then
  echo "scripts/test.sh: the open-file limit is $(ulimit -n); the end-to-end tests need 4096 or more. As root: ulimit -n 65536 (or raise the hard limit in /etc/security/limits.conf) and run again" >&2
  exit 2
fi

if [ ! -x /usr/bin/chromium ]; then
  if [ "$(id -u)" = 0 ] && command -v apt-get >/dev/null; then
    echo "scripts/test.sh: installing Debian's chromium for the browser tests" >&2
    export DEBIAN_FRONTEND=noninteractive
    apt-get update
    apt-get install -y chromium
  else
    echo "scripts/test.sh: the browser tests need Debian's chromium at /usr/bin/chromium: run  sudo apt-get install -y chromium  and then this script again" >&2
    exit 2
  fi
fi

# The Python agents' tests run examples/python/ in .venv (iceoryx2's
# Python bindings, pinned): made once, skipped when present.
examples/python/setup_venv.sh

# Tests and examples too, so that this build and `cargo test` resolve the
# same features and share every artifact (built once, not twice).
cargo build --workspace --bins --tests --examples
cargo test --workspace "$@"
