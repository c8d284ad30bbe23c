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
# same features and share every artifact (built once, not twice). The
# examples are only built, as `cargo test` does with them.
cargo build --workspace --bins --tests --examples

# `cargo test` runs the test binaries one after another. The browser tests
# (headless Chromium against `coordinator serve`) spend most of their time
# waiting: on a realtime swarm (30 steps/s whatever the cores) and on the
# browser's frames. They run in a lane of their own beside everything else
# (two `cargo test`s at once; inside each test binary one run at a time, as
# before), their output shown when their lane ends. With arguments other
# than --no-fail-fast (a test's name, --test NAME, -- ...), or with
# SKETCHSWARM_TEST_LANES=1, everything runs in one `cargo test` as before.
lanes=2
for arg in "$@"; do
  [ "$arg" = --no-fail-fast ] || lanes=1
done
[ "${SKETCHSWARM_TEST_LANES:-2}" = 1 ] && lanes=1
if [ "$lanes" = 1 ]; then
  exec cargo test --workspace "$@"
fi

# Every test target of the workspace, by name; the browser lane: the e2e
# files that drive Chromium.
targets=$(cargo metadata --no-deps --format-version 1 | python3 -c '
import json, sys
for p in json.load(sys.stdin)["packages"]:
    for t in p["targets"]:
        if "test" in t["kind"]:
            print(p["name"], t["name"])
')
browser_lane=()
browser_names=()
other_lane=()
while read -r package name; do
  case "$package $name" in
    "e2e browser" | "e2e study" | "e2e python_page" | "e2e replay_page" | "e2e page_"*)
      browser_lane+=(--test "$name")
      browser_names+=("$name") ;;
    *) other_lane+=(--test "$name") ;;
  esac
done <<< "$targets"

browser_log=$(mktemp)
trap 'rm -f "$browser_log"' EXIT
cargo test --workspace "${browser_lane[@]}" "$@" > "$browser_log" 2>&1 &
browser_pid=$!
status=0
cargo test --workspace --lib --bins "${other_lane[@]}" "$@" || status=$?
cargo test --workspace --doc "$@" || status=$?
browser_status=0
wait "$browser_pid" || browser_status=$?
echo "scripts/test.sh: the browser lane (${browser_names[*]}):"
cat "$browser_log"
[ "$browser_status" = 0 ] || status=$browser_status
exit "$status"
