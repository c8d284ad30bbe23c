#!/usr/bin/env bash
# Random agent kills at random times over T runs of the real runtime, pinned
# to two cores. Each trial is a scenario file (docs/scenario.md): the
# robots it kills and the simulated times it kills them at, applied by the
# coordinator, so a failed trial is repeated, step for step in lockstep, by
# the one command the script prints (its scenario, report and log are kept
# in target/chaos/). One line per trial, then a summary line:
#   chaos: T trials, K kills, C converged, F failed
# Exit 0 only if every trial's survivors converged.
#
# Usage: scripts/chaos.sh [--robots N] [--trials T] [--seed S] [--mode lockstep|realtime] [--quiet]
# On a terminal a progress line on stderr says which trial runs and about
# how long is left (--quiet leaves it out).
# SKETCHSWARM_BIN_DIR=DIR uses the binaries in DIR (examples in DIR/examples)
# instead of building release ones (the test suite runs it on its debug build).
set -euo pipefail
cd "$(dirname "$0")/.."
robots=20 trials=10 seed=1 quiet=0 mode=lockstep
while [ $# -gt 0 ]; do
  case "$1" in
    --robots) robots=$2; shift 2 ;;
    --trials) trials=$2; shift 2 ;;
    --seed) seed=$2; shift 2 ;;
    --mode) mode=$2; shift 2 ;;
    --quiet|-q) quiet=1; shift ;;
    *) echo "usage: scripts/chaos.sh [--robots N] [--trials T] [--seed S] [--mode lockstep|realtime] [--quiet]" >&2; exit 2 ;;
  esac
done
if [ -n "${SKETCHSWARM_BIN_DIR:-}" ]; then
  bin=$SKETCHSWARM_BIN_DIR
else
  cargo build --release --workspace --bins >/dev/null 2>&1 || cargo build --release --workspace --bins
  bin=${CARGO_TARGET_DIR:-target}/release
fi
pin=""
command -v taskset >/dev/null && pin="taskset -c 0,1"
out=$(mktemp -d)
trap 'pkill -KILL -f -- "--swarm chaos$$-" 2>/dev/null || true; rm -rf "$out"' EXIT
RANDOM=$seed
total_kills=0 converged=0 failed=0
recover_times=()
started=$(date +%s)
for t in $(seq 1 "$trials"); do
  if [ "$quiet" = 0 ] && [ -t 2 ]; then
    left=""
    if [ "$t" -gt 1 ]; then
      per=$(( ($(date +%s) - started) / (t - 1) ))
      left=", about $(( per * (trials - t + 1) )) s left"
    fi
    printf '\rchaos: trial %d of %d%s   ' "$t" "$trials" "$left" >&2
  fi
  swarm="chaos$$-$t"
  report="$out/$t.json"
  scenario="$out/$t.toml"
  # Up to a quarter of the swarm, each robot once, killed one after another
  # at random simulated times from 0.5 s on (while the robots move).
  kills=$(( (RANDOM % (robots / 4 > 0 ? robots / 4 : 1)) + 1 ))
  victims=()
  while [ ${#victims[@]} -lt "$kills" ]; do
    k=$(( RANDOM % robots ))
    case " ${victims[*]:-} " in *" $k "*) ;; *) victims+=("$k") ;; esac
  done
  at_ds=$(( 5 + RANDOM % 20 ))   # tenths of a second
  {
    echo "# scripts/chaos.sh --seed $seed, trial $t of $trials"
    echo "sketch = \"$PWD/examples/sketches/letter_a.png\""
    echo "robots = $robots"
    echo "seed = $((seed * 1000 + t))"
    echo "mode = \"$mode\""
    echo "max_sim_time = 120"
    for k in "${victims[@]}"; do
      echo
      echo "[[fault]]"
      echo "at = $((at_ds / 10)).$((at_ds % 10))"
      echo "kill = [$k]"
      at_ds=$(( at_ds + RANDOM % 5 ))
    done
  } >"$scenario"
  status=0
  $pin "$bin/coordinator" run --scenario "$scenario" --swarm "$swarm" \
      --report "$report" >/dev/null 2>"$out/$t.log" || status=$?
  total_kills=$(( total_kills + ${#victims[@]} ))
  line=$(python3 - "$report" "${#victims[@]}" <<'PY'
import json, sys
try:
    r = json.load(open(sys.argv[1]))
except Exception as e:
    print(f"no report ({e})"); sys.exit(0)
faults = [f for f in r["faults"] if f["process"] == "agent"]
gaps = [f["reconverged_wall_s"] - f["detected_wall_s"] for f in faults if f.get("reconverged_wall_s") is not None]
ok = r["converged"] and len(faults) == int(sys.argv[2]) and not r["reflected"]
print(("converged" if ok else "FAILED") + f" faults={len(faults)} kill_to_reconverged_s=" +
      (f"{max(gaps):.2f}" if gaps else "-"))
PY
)
  [ "$quiet" = 0 ] && [ -t 2 ] && printf '\r\033[K' >&2
  echo "chaos trial $t: killed [${victims[*]:-}] exit=$status $line"
  case "$line" in
    converged*) converged=$((converged + 1))
      recover_times+=("$(echo "$line" | sed -n 's/.*kill_to_reconverged_s=\([0-9.]*\).*/\1/p')") ;;
    *) failed=$((failed + 1)); sed 's/^/    /' "$out/$t.log" | tail -n 5
       # Keep what is needed to look into it: the scenario, report and log.
       mkdir -p target/chaos
       cp "$out/$t.log" "target/chaos/trial-$t.log"; cp "$out/$t.toml" "target/chaos/trial-$t.toml"
       cp "$out/$t.json" "target/chaos/trial-$t.json" 2>/dev/null || true
       echo "    (scenario, report and log kept in target/chaos/trial-$t.*)"
       echo "    replay: $bin/coordinator run --scenario target/chaos/trial-$t.toml --report target/chaos/trial-$t.again.json" ;;
  esac
done
if [ ${#recover_times[@]} -gt 0 ]; then
  printf '%s\n' "${recover_times[@]}" | grep -v '^$' | sort -n | awk '{a[NR]=$1} END {if (NR) printf "chaos: kill to re-convergence (wall s): median %.2f, worst %.2f\n", a[int((NR+1)/2)], a[NR]}'
fi
echo "chaos: $trials trials, $total_kills kills, $converged converged, $failed failed"
[ "$failed" -eq 0 ]
