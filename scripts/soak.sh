#!/usr/bin/env bash
# A long realtime run with random faults, for leaks and lost recoveries: a
# swarm of 50 robots (the dense grid sketch, 6.4 x 4 m, --respawn) runs for
# M minutes while a random agent is killed (SIGKILL) every 2 to 6 seconds;
# each is restarted and the swarm re-forms. Pinned to two cores. Prints
#   soak: M minutes, K kills, R re-formations, F failed, rss_growth_mib=X, leftover_files=Y
# F counts kills the coordinator did not record as faults, agents it did not
# restart, and a run that did not end by its time limit; X is the growth of
# the coordinator's and the sim's resident memory from 20 s in to the end;
# Y the files left under /dev/shm (iceoryx2 records included) that were not there
# before. Exit 0 only if F and Y are 0.
#
# Usage: scripts/soak.sh [--minutes M] [--robots N] [--seed S]
# SKETCHSWARM_BIN_DIR=DIR uses the binaries in DIR (examples in DIR/examples)
# instead of building release ones (the test suite runs it on its debug build).
set -euo pipefail
cd "$(dirname "$0")/.."
minutes=30 robots=50 seed=1
while [ $# -gt 0 ]; do
  case "$1" in
    --minutes) minutes=$2; shift 2 ;;
    --robots) robots=$2; shift 2 ;;
    --seed) seed=$2; shift 2 ;;
    *) echo "usage: scripts/soak.sh [--minutes M] [--robots N] [--seed S]" >&2; exit 2 ;;
  esac
done
if [ -n "${SKETCHSWARM_BIN_DIR:-}" ]; then
  bin=$SKETCHSWARM_BIN_DIR
else
  cargo build --release --bin coordinator --bin sim --bin agent >/dev/null 2>&1 ||
    cargo build --release --bin coordinator --bin sim --bin agent
  bin=${CARGO_TARGET_DIR:-target}/release
fi
pin=""
command -v taskset >/dev/null && pin="taskset -c 0,1"
ulimit -n "$(ulimit -Hn)" 2>/dev/null || true
swarm="soak$$"
out=$(mktemp -d)
trap 'pkill -KILL -f -- "--swarm $swarm( |$)" 2>/dev/null || true; rm -rf "$out"' EXIT
files() { { ls /dev/shm 2>/dev/null; find /dev/shm/sketchswarm -mindepth 1 2>/dev/null; } | sort; }
files >"$out/before"
rss_mib() { # resident memory of pid $1 in MiB (0 when gone)
  awk '/^VmRSS:/ {printf "%.1f", $2 / 1024; found = 1} END {if (!found) print 0}' "/proc/$1/status" 2>/dev/null || echo 0
}
seconds=$(( minutes * 60 ))
# A hold longer than the run: it never ends as converged, it runs its time.
$pin "$bin/coordinator" run --sketch examples/sketches/grid_dense.png --robots "$robots" \
    --arena 6.4 4 --d-min 0.5 --mode realtime --respawn --seed "$seed" --swarm "$swarm" \
    --max-sim-time "$seconds" --hold "$(( seconds - 1 ))" \
    --report "$out/report.json" >/dev/null 2>"$out/log" &
coord=$!
RANDOM=$seed
sleep 20
sim=$(pgrep -f -- "sim --swarm $swarm( |$)" | head -n1 || echo 0)
rss0=$(echo "$(rss_mib "$coord") + $(rss_mib "$sim")" | bc)
kills=0
end=$(( $(date +%s) + seconds - 25 ))
while [ "$(date +%s)" -lt "$end" ] && kill -0 "$coord" 2>/dev/null; do
  sleep "$(( 2 + RANDOM % 4 )).$(( RANDOM % 10 ))"
  k=$(( RANDOM % robots ))
  pid=$(pgrep -f -- "agent --swarm $swarm --arena [0-9.]+ [0-9.]+ --id $k\$" | head -n1 || true)
  if [ -n "$pid" ]; then kill -KILL "$pid" && kills=$(( kills + 1 )); fi
done
sim=$(pgrep -f -- "sim --swarm $swarm( |$)" | head -n1 || echo "$sim")
rss1=$(echo "$(rss_mib "$coord") + $(rss_mib "$sim")" | bc)
status=0
wait "$coord" || status=$?
sleep 2
files >"$out/after"
leftover=$(comm -13 "$out/before" "$out/after" | wc -l)
read -r reforms faults respawned < <(python3 - "$out/report.json" <<'PY'
import json, sys
try:
    r = json.load(open(sys.argv[1]))
except Exception:
    print(0, 0, 0); sys.exit(0)
agents = [f for f in r["faults"] if f["process"] == "agent"]
print(max(r.get("epoch", 1) - 1, 0), len(agents), sum(1 for f in agents if f["respawned"]))
PY
)
failed=$(( kills - faults ))
[ "$failed" -lt 0 ] && failed=0
failed=$(( failed + faults - respawned ))
# The run ends by its time limit: exit 1 (not converged for good), never 2.
[ "$status" -eq 1 ] || { failed=$(( failed + 1 )); echo "soak: the run ended with status $status; its log:" >&2; tail -n 20 "$out/log" >&2; }
growth=$(printf "%.1f" "$(echo "$rss1 - $rss0" | bc)")
echo "soak: $minutes minutes, $kills kills, $reforms re-formations, $failed failed, rss_growth_mib=$growth, leftover_files=$leftover"
[ "$failed" -eq 0 ] && [ "$leftover" -eq 0 ]
