#!/usr/bin/env bash
# Scale on two cores: N agent processes (each its own OS process) in
# lockstep, for each N, plus a realtime run for the 30 Hz period's jitter.
#
# Usage: scripts/stress.sh [--robots 20,100,200,500] [--realtime N[,N...]] [--realtime-time S]
#                          [--out DIR] [--quiet]
# Each realtime run lasts S simulated (and wall-clock) seconds, 30 unless given.
# On a terminal a line on stderr says which run starts (--quiet: none).
# SKETCHSWARM_BIN_DIR=DIR uses the binaries in DIR (examples in DIR/examples)
# instead of building release ones (the test suite runs it on its debug build).
#
# One line per N on stdout:
#   stress: N=100 steps_per_s=X p50_us=A p99_us=B agent_private_mib=M startup_s=S converged=yes|no
# then one line per realtime size,
#   stress: realtime N=500 period_p50_us=A period_p99_us=B (target 33333) steps=S
# the wake-up chain bound, and a Markdown table
# (also written to DIR/table.md, with DIR/table.csv and the figure
# DIR/stress.png: cost per step against N; with realtime sizes, also
# DIR/realtime.csv and DIR/realtime.png: the period's p50 and p99 against
# N). DIR defaults to target/stress.
#
# Every run uses a lattice sketch with d_min 0.3 m, in an arena that gives
# at least N targets (see setup_for below). A size whose swarm cannot have
# enough open files here is not run, and its line says so and why.
set -euo pipefail
cd "$(dirname "$0")/.."
sizes=20,100,200,500 realtime_n=200 realtime_s=30 out=target/stress quiet=0
while [ $# -gt 0 ]; do
  case "$1" in
    --quiet|-q) quiet=1; shift ;;
    --robots) sizes=$2; shift 2 ;;
    --realtime) realtime_n=$2; shift 2 ;;
    --realtime-time) realtime_s=$2; shift 2 ;;
    --out) out=$2; shift 2 ;;
    *) echo "usage: scripts/stress.sh [--robots 20,100,200,500] [--realtime N[,N...]] [--realtime-time S] [--out DIR] [--quiet]" >&2; exit 2 ;;
  esac
done
mkdir -p "$out"

# The sketch and arena (metres) that give at least N targets at d_min 0.3
# (measured with `coordinator plan`: grid_dense.png gives 33, 134, 303 and
# 507 targets, grid_huge.png 1,024; examples/sketches/README.md).
setup_for() {
  local n=$1
  if [ "$n" -le 33 ]; then echo "grid_dense 3.2 2"
  elif [ "$n" -le 134 ]; then echo "grid_dense 6.4 4"
  elif [ "$n" -le 303 ]; then echo "grid_dense 9.6 6"
  elif [ "$n" -le 507 ]; then echo "grid_dense 12 8"
  elif [ "$n" -le 1024 ]; then echo "grid_huge 20 12.5"
  else echo "stress: N=$n is more than the 1,024 robots a swarm can have" >&2; exit 2
  fi
}
for n in ${sizes//,/ } ${realtime_n//,/ }; do setup_for "$n" >/dev/null; done

# The sim holds about 12 descriptors per robot (iceoryx2 segments and event
# sockets; docs/scale.md section 6), and the coordinator refuses a swarm
# whose need (16 per robot plus 256: coordinator/src/runtime/fd_limit.rs,
# keep the two in step) is over the hard limit: raise the soft limit to the
# hard one, and name the sizes that cannot run here.
hard=$(ulimit -Hn)
ulimit -n "$hard"
# Whether N robots fit under the hard limit; if not, prints why on stdout.
fits() {
  local n=$1 need=$(( $1 * 16 + 256 ))
  if [ "$hard" != unlimited ] && [ "$hard" -lt "$need" ]; then
    echo "needs about $need open files but the hard limit is $hard (raise it, e.g. 'ulimit -Hn $need' as root or LimitNOFILE in systemd)"
    return 1
  fi
}

if [ -n "${SKETCHSWARM_BIN_DIR:-}" ]; then
  bin=$SKETCHSWARM_BIN_DIR
else
  echo "stress: building (release)..." >&2
  cargo build --release --workspace --bins >/dev/null 2>&1 || cargo build --release --workspace --bins
  cargo build --release -p sim --example wakeup_chain >/dev/null 2>&1 || cargo build --release -p sim --example wakeup_chain
  cargo build --release -p coordinator --example stress_figure >/dev/null 2>&1 || cargo build --release -p coordinator --example stress_figure
  bin=${CARGO_TARGET_DIR:-target}/release
fi
pin=""
if command -v taskset >/dev/null; then pin="taskset -c 0,1"; else echo "stress: taskset not found; not pinned" >&2; fi
trap 'pkill -KILL -f -- "--swarm stress$$-" 2>/dev/null || true' EXIT

# The first-principles bound: one agent's bare wake-up chain.
chain=$($pin "$bin/examples/wakeup_chain" 20000)
bound_us=$(sed -E 's/.*p50_us=([0-9.]+).*/\1/' <<<"$chain")
echo "$chain"

echo "n,wall_ms,cpu_ms,bound_ms" >"$out/table.csv"
: >"$out/rows.md"
# On a terminal, which run is going and how long the finished ones took
# (--quiet leaves it out). Larger N take longer, so no estimate is given.
progress() {
  if [ "$quiet" = 0 ] && [ -t 2 ]; then
    printf 'stress: %s (%d s so far)\n' "$1" "$(( $(date +%s) - stress_started ))" >&2
  fi
}
stress_started=$(date +%s)
for n in ${sizes//,/ }; do
  if ! why=$(fits "$n"); then
    echo "stress: N=$n not run: $why"
    continue
  fi
  progress "lockstep N = $n"
  read -r sketch w h <<<"$(setup_for "$n")"
  report="$out/lockstep-$n.json"
  rm -f "$report"
  status=0
  $pin "$bin/coordinator" run --sketch "examples/sketches/$sketch.png" --robots "$n" \
      --arena "$w" "$h" --d-min 0.3 --mode lockstep --seed 1 --max-sim-time 300 \
      --swarm "stress$$-$n" --report "$report" >"$out/lockstep-$n.log" 2>&1 || status=$?
  if [ ! -f "$report" ]; then
    echo "stress: N=$n failed (exit $status); see $out/lockstep-$n.log:" >&2
    tail -n 5 "$out/lockstep-$n.log" >&2
    echo "stress: N=$n steps_per_s=0 p50_us=0 p99_us=0 agent_private_mib=0 startup_s=0 converged=no"
    continue
  fi
  python3 - "$report" "$n" "$bound_us" "$w x $h" "$out" <<'PY'
import json, sys
r = json.load(open(sys.argv[1])); n = int(sys.argv[2]); bound_us = float(sys.argv[3])
arena, out = sys.argv[4], sys.argv[5]
sps = r["steps_per_s"]
wall_ms = 1000.0 / sps if sps > 0 else float("nan")
cpu_ms = (r["cpu_s_per_step"] or 0.0) * 1000.0
mem, mem_max = r["agent_private_mib_mean"] or 0.0, r["agent_private_mib_max"] or 0.0
bound_ms = n * bound_us / 1000.0
conv_t = r["convergence_time_s"]
print(f"stress: N={n} steps_per_s={sps:.0f} p50_us={r['step_latency_p50_us']} "
      f"p99_us={r['step_latency_p99_us']} agent_private_mib={mem:.1f} "
      f"startup_s={r['startup_s']:.2f} converged={'yes' if r['converged'] else 'no'}")
with open(f"{out}/table.csv", "a") as f:
    f.write(f"{n},{wall_ms:.4f},{cpu_ms:.4f},{bound_ms:.4f}\n")
with open(f"{out}/rows.md", "a") as f:
    f.write(f"| {n} | {arena} | {r['targets']} | {sps:.0f} | {r['step_latency_p50_us']} / "
            f"{r['step_latency_p99_us']} | {cpu_ms / 1000.0:.4f} | {mem:.1f} (max {mem_max:.1f}) | "
            f"{r['startup_s']:.2f} | {f'{conv_t:.1f}' if conv_t is not None else 'not formed'} / "
            f"{r['wall_time_s']:.1f} | {wall_ms / bound_ms:.1f}x |\n")
PY
done

# Realtime: does the 30 Hz period hold?
echo "n,period_p50_us,period_p99_us" >"$out/realtime.csv"
for n in ${realtime_n//,/ }; do
  if ! why=$(fits "$n"); then
    echo "stress: realtime N=$n not run: $why"
    continue
  fi
  progress "realtime N = $n"
  read -r sketch w h <<<"$(setup_for "$n")"
  report="$out/realtime-$n.json"
  rm -f "$report"
  $pin "$bin/coordinator" run --sketch "examples/sketches/$sketch.png" --robots "$n" \
      --arena "$w" "$h" --d-min 0.3 --mode realtime --seed 1 --max-sim-time "$realtime_s" \
      --swarm "stress$$-rt$n" --report "$report" >"$out/realtime-$n.log" 2>&1 || true
  if [ -f "$report" ]; then
    python3 - "$report" "$n" "$out" <<'PY'
import json, sys
r = json.load(open(sys.argv[1])); n = sys.argv[2]
print(f"stress: realtime N={n} period_p50_us={r['step_period_p50_us']} "
      f"period_p99_us={r['step_period_p99_us']} (target 33333) steps={r['stepping_steps']}")
with open(f"{sys.argv[3]}/realtime.csv", "a") as f:
    f.write(f"{n},{r['step_period_p50_us']},{r['step_period_p99_us']}\n")
PY
  else
    echo "stress: realtime N=$n failed; see $out/realtime-$n.log" >&2
  fi
done

{
  echo "| N | arena (m) | targets | lockstep steps/s | step latency p50 / p99 (us) | CPU s per step | agent private MiB | start-up s | converge: sim s / wall s | step / (N x chain) |"
  echo "|---|---|---|---|---|---|---|---|---|---|"
  cat "$out/rows.md"
} | tee "$out/table.md"
if [ "$(wc -l <"$out/table.csv")" -le 1 ]; then
  echo "stress: no lockstep run finished; no table or figure" >&2
  exit 1
elif [ "$(wc -l <"$out/realtime.csv")" -gt 1 ]; then
  "$bin/examples/stress_figure" "$out/table.csv" "$out/stress.png" "$out/realtime.csv" "$out/realtime.png" >/dev/null
  echo "stress: table in $out/table.md, figures in $out/stress.png and $out/realtime.png"
else
  "$bin/examples/stress_figure" "$out/table.csv" "$out/stress.png" >/dev/null
  echo "stress: table in $out/table.md, figure in $out/stress.png"
fi
