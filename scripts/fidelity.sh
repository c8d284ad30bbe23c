#!/usr/bin/env bash
# Shape fidelity of both target modes on every bundled sketch: the share of
# the drawn strokes within 0.15 m of a target, and the longest stretch of
# stroke with none (planner/src/fidelity.rs), at N robots and d_min (the
# paper's 0.35 m and 20 robots by default). Prints a Markdown table, one
# row per sketch, and a `fidelity:` summary line per mode.
#   scripts/fidelity.sh [--robots N] [--d-min M]
# COORDINATOR=path/to/coordinator uses that build instead of building the
# release one (the numbers do not depend on the build).
set -euo pipefail
cd "$(dirname "$0")/.."
robots=20
d_min=0.35
while [ $# -gt 0 ]; do
  case "$1" in
    --robots) robots="$2"; shift 2 ;;
    --d-min) d_min="$2"; shift 2 ;;
    *) echo "unknown option $1: use --robots N or --d-min M" >&2; exit 2 ;;
  esac
done
bin=${COORDINATOR:-}
if [ -z "$bin" ]; then
  cargo build --release --bin coordinator >&2
  bin=target/release/coordinator
fi
echo "| sketch | corners: targets | covered | longest bare m | strokes: targets | covered | longest bare m |"
echo "|---|---|---|---|---|---|---|"
declare -A sum_cov sum_gap
count=0
for png in examples/sketches/*.png; do
  # The thousand-robot lattice is a stress case, not a drawing to read.
  [ "$(basename "$png")" = grid_huge.png ] && continue
  row="| $(basename "$png" .png) "
  for mode in corners strokes; do
    json=$("$bin" plan --sketch "$png" --robots "$robots" --d-min "$d_min" --targets "$mode" --json -)
    read -r n cov gap < <(python3 -c 'import json,sys; p=json.load(sys.stdin); f=p["fidelity"]; print(p["n"], f["covered_share"], f["largest_gap_m"])' <<<"$json")
    row+=$(printf '| %d | %.0f%% | %.2f ' "$n" "$(python3 -c "print($cov*100)")" "$gap")
    sum_cov[$mode]=$(python3 -c "print(${sum_cov[$mode]:-0} + $cov)")
    sum_gap[$mode]=$(python3 -c "print(${sum_gap[$mode]:-0} + $gap)")
  done
  echo "$row|"
  count=$((count + 1))
done
for mode in corners strokes; do
  python3 -c "print('fidelity: mode=$mode sketches=$count robots=$robots d_min=$d_min mean_covered=%.3f mean_longest_bare_m=%.3f' % (${sum_cov[$mode]}/$count, ${sum_gap[$mode]}/$count))"
done
