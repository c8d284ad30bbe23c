#!/usr/bin/env bash
# What a new user meets: clones this repository's committed HEAD into a
# temporary directory with an empty target dir, runs the README's two
# commands there (scripts/demo.sh, then scripts/test.sh), and prints
#   fresh-clone: demo Xs (N crates), tests Ys, ok|failed
# N is the number of crates the demo's first build compiled. The logs of a
# failed command are printed (their last 40 lines) and kept with --keep.
# Usage: scripts/fresh-clone-check.sh [--keep DIR] [--demo-only]
# Takes about an hour on two cores: both builds start from nothing.
set -uo pipefail
repo=$(cd "$(dirname "$0")/.." && pwd)
keep=""
demo_only=0
while [ $# -gt 0 ]; do
  case "$1" in
    --keep) keep=$2; shift 2 ;;
    --demo-only) demo_only=1; shift ;;
    -h|--help) sed -n 2,9p "$0"; exit 0 ;;
    *) echo "fresh-clone-check: unknown argument $1 (see --help)" >&2; exit 2 ;;
  esac
done
work=$(mktemp -d "${TMPDIR:-/tmp}/fresh-clone.XXXXXX")
cleanup() {
  if [ -n "$keep" ]; then
    mkdir -p "$keep" && cp "$work"/*.log "$keep"/ 2>/dev/null
  fi
  rm -rf "$work"
}
trap cleanup EXIT
# Nothing from this shell's cargo set-up may leak into the clone's build.
unset CARGO_TARGET_DIR CARGO_BUILD_TARGET_DIR SKETCHSWARM_BIN_DIR
git clone -q --no-hardlinks "$repo" "$work/clone" || { echo "fresh-clone: cannot clone $repo" >&2; exit 2; }
cd "$work/clone"
echo "fresh-clone: $(git log -1 --format='%h %s' | cut -c1-72) in $work/clone" >&2

t0=$(date +%s)
scripts/demo.sh > "$work/demo.log" 2>&1
demo_rc=$?
t1=$(date +%s)
crates=$(grep -c '^ *Compiling ' "$work/demo.log")
demo_s=$((t1 - t0))
if [ "$demo_rc" != 0 ]; then
  echo "fresh-clone: the demo failed (exit $demo_rc); its log ends:" >&2
  tail -40 "$work/demo.log" >&2
fi
if [ "$demo_only" = 1 ]; then
  status=$([ "$demo_rc" = 0 ] && echo ok || echo failed)
  echo "fresh-clone: demo ${demo_s}s ($crates crates), $status"
  [ "$status" = ok ]
  exit
fi

scripts/test.sh > "$work/test.log" 2>&1
test_rc=$?
t2=$(date +%s)
test_s=$((t2 - t1))
if [ "$test_rc" != 0 ]; then
  echo "fresh-clone: the tests failed (exit $test_rc); their log ends:" >&2
  tail -40 "$work/test.log" >&2
fi
passed=$(grep -o '[0-9]* passed' "$work/test.log" | awk '{s += $1} END {print s + 0}')
status=$([ "$demo_rc" = 0 ] && [ "$test_rc" = 0 ] && echo ok || echo failed)
echo "fresh-clone: demo ${demo_s}s ($crates crates), tests ${test_s}s ($passed passed), $status"
[ "$status" = ok ]
