#!/usr/bin/env bash
# Steps per second of our runtime (one sim process + N agent processes over
# iceoryx2, lockstep) against the Robotarium's own Python simulator running
# the same formation centrally in one Python process.
#
# Usage: scripts/bench-vs-robotarium.sh            (N = 20 and N = 100)
#        scripts/bench-vs-robotarium.sh 20         (only the sizes named)
#        BENCH_REPS=5 scripts/bench-vs-robotarium.sh
#
# For each N, both sides get the same start and the same formation:
#   1. initial poses from the Robotarium's own generator
#      (rps.utilities.misc.generate_initial_conditions, spacing 0.2 m, seed 1),
#      written as a CSV that both sides read (`--initial`);
#   2. `coordinator plan --initial ... --json`: targets, placed targets,
#      edges, assignment, parked robots. The Python side reads this plan.
#      N = 20: examples/sketches/letter_a.png in the 3.2 x 2 m arena (7
#      targets, 13 robots park). N = 100: letter_a gives 7 targets at any N
#      and grid_dense.png gives only 20-24 in 3.2 x 2 m at d_min 0.35, so N =
#      100 uses grid_dense.png with --arena 6.4 4 (d_min 0.35: 100 targets),
#      initial poses in a 5 x 3 m box, and the same 6.4 x 4 m walls on the
#      Robotarium side (barrier boundary rows and its boundary check);
#   3. only if robots park: an untimed run of ours with --record, from which
#      scripts/robotarium/formation_bench.py recovers each parked robot's spot
#      (the plan JSON does not carry the spots);
#   4. ours: a convergence run (`coordinator run`, default 1 s hold) for the
#      steps to converge, then BENCH_REPS pairs of a 1-step run and a long
#      fixed-length run (`--hold 1e9 --max-sim-time T`, same start, same
#      plan). The report's wall time includes process start-up and shutdown,
#      and there is no field for the stepping phase alone, so ours is
#      (steps_long - steps_1) / (wall_long - wall_1), medians over the pairs:
#      start-up and shutdown cancel;
#   5. the Robotarium: scripts/robotarium/formation_bench.py run, headless,
#      the agents' law in numpy, the Robotarium's single-integrator barrier
#      certificate with boundary, its si-to-unicycle mapping, its step(),
#      until converged (the same criterion and hold), and at N <= 50 on to as
#      many steps as ours' long run; steps/s over the timed loop.
# Everything runs pinned to CPUs 0,1 (taskset). Prints one line per N:
#   bench-vs-robotarium: N=20 ours X steps/s, robotarium Y steps/s, ratio R
# followed by indented detail lines. Work files: target/bench-robotarium/.
set -euo pipefail

root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$root"
venv="$root/target/robotarium-venv"
req="$root/scripts/robotarium/requirements.txt"
bench_py="$root/scripts/robotarium/formation_bench.py"
out="$root/target/bench-robotarium"
reps="${BENCH_REPS:-3}"
mkdir -p "$out"

say() { echo "bench-vs-robotarium: $*" >&2; }
die() {
    say "$*"
    exit 1
}

if [[ $# -ge 1 ]]; then
    sizes=("$@")
else
    sizes=(20 100)
fi

command -v taskset >/dev/null 2>&1 || die "taskset not found: apt-get install util-linux"
taskset -c 0,1 true 2>/dev/null || die "cannot pin to CPUs 0,1 (taskset -c 0,1 failed)"
pin=(taskset -c "0,1")

# 100 agents open many iceoryx2 services (as .ci/run does).
ulimit -n 65536 2>/dev/null || ulimit -n "$(ulimit -Hn)" || true

say "building (cargo build --release --workspace --bins)"
cargo build --release --workspace --bins
coord="$root/target/release/coordinator"

# The Python side: a venv of its own, reused while requirements.txt is
# unchanged.
stamp="$venv/.requirements-installed"
if [[ ! -x "$venv/bin/python" ]]; then
    python3 -m venv "$venv" || die "python3 -m venv $venv failed: install python3-venv (apt-get install python3-venv)"
fi
if [[ ! -f "$stamp" ]] || ! cmp -s "$req" "$stamp"; then
    say "installing robotarium-python-simulator and its pinned dependencies into $venv"
    if ! "$venv/bin/pip" install --quiet --disable-pip-version-check -r "$req" >"$out/pip.log" 2>&1; then
        cat "$out/pip.log" >&2
        die "pip could not install the PyPI package robotarium-python-simulator==0.0.0 with the pins of scripts/robotarium/requirements.txt (numpy, scipy, cvxopt, matplotlib). Check that PyPI is reachable and that wheels exist for $("$venv/bin/python" -V 2>&1); delete $venv to start over, or adjust the pins (scripts/robotarium/README.md says which versions worked)."
    fi
    cp "$req" "$stamp"
fi
export MPLBACKEND=Agg
if ! "$venv/bin/python" -c 'import rps.robotarium, rps.utilities.barrier_certificates, rps.utilities.transformations, rps.utilities.misc, cvxopt' 2>"$out/import.log"; then
    cat "$out/import.log" >&2
    rm -f "$stamp"
    die "the package robotarium-python-simulator is installed in $venv but does not import (see above): delete $venv and rerun, or fix the pins in scripts/robotarium/requirements.txt"
fi
py() { "${pin[@]}" "$venv/bin/python" "$bench_py" "$@"; }

# `coordinator run` exits 0 when converged, 1 when not (expected for the
# fixed-length runs), 2 on an error.
ours_run() {
    local log="$1"
    shift
    local rc=0
    "${pin[@]}" "$coord" run "$@" >"$log" 2>&1 || rc=$?
    if [[ $rc -ge 2 ]]; then
        cat "$log" >&2
        die "coordinator run failed (exit $rc): $*"
    fi
}

say "machine: $(nproc) CPUs, $(sed -n 's/^model name[[:space:]]*: //p' /proc/cpuinfo | head -n 1); $(date -u '+%Y-%m-%d %H:%M UTC')"

for n in "${sizes[@]}"; do
    if [[ "$n" -le 50 ]]; then
        sketch=examples/sketches/letter_a.png
        arena=(3.2 2)
        box=(2.5 1.5)
        fixed_t=200 # simulated s of the long run: ~6000 steps
        py_min_steps=1 # set below to the long run's step count
        py_max_steps=3637
    else
        sketch=examples/sketches/grid_dense.png
        arena=(6.4 4)
        box=(5.0 3.0)
        fixed_t=120 # ~3600 steps
        py_min_steps=0 # the Robotarium takes ~0.5 s a step here: stop at convergence
        py_max_steps=910 # ~30 s simulated
    fi
    d="$out/n$n"
    mkdir -p "$d"
    common=(--sketch "$sketch" --robots "$n" --arena "${arena[@]}" --d-min 0.35)
    load_before="$(uptime | sed 's/.*load average: //')"
    say "N=$n: $sketch, arena ${arena[*]} m, load average $load_before"

    py initial --robots "$n" --seed 1 --box "${box[@]}" --out "$d/initial.csv"
    "$coord" plan "${common[@]}" --initial "$d/initial.csv" --json "$d/plan.json" >"$d/plan.log" 2>&1 ||
        { cat "$d/plan.log" >&2; die "coordinator plan failed for N=$n"; }
    read -r targets parked < <("$venv/bin/python" -c '
import json, sys
p = json.load(open(sys.argv[1]))
print(p["n"], len(p.get("parked", [])))' "$d/plan.json")
    say "N=$n: $targets targets, $parked robots park"

    spots=()
    if [[ "$parked" -gt 0 ]]; then
        ours_run "$d/calibrate.log" "${common[@]}" --initial "$d/initial.csv" --hold 1e9 \
            --max-sim-time 40 --record "$d/calibrate.csv" --report "$d/calibrate.json"
        py spots --plan "$d/plan.json" --record "$d/calibrate.csv" --initial "$d/initial.csv" \
            --arena "${arena[@]}" --out "$d/spots.csv" >&2
        spots=(--spots "$d/spots.csv")
    fi

    ours_run "$d/conv.log" "${common[@]}" --initial "$d/initial.csv" --report "$d/conv.json"
    "$venv/bin/python" -c '
import json, sys
a = json.load(open(sys.argv[1]))["assignment"]
b = json.load(open(sys.argv[2]))["assignment"]
sys.exit(0 if a == b else 1)' "$d/plan.json" "$d/conv.json" ||
        say "WARNING: N=$n: the run's assignment differs from the plan's; the two sides do not run the same formation"

    shorts=()
    longs=()
    pair() {
        local k="$1"
        ours_run "$d/short$k.log" "${common[@]}" --initial "$d/initial.csv" --hold 1e9 \
            --max-sim-time 0.033 --report "$d/short$k.json"
        ours_run "$d/long$k.log" "${common[@]}" --initial "$d/initial.csv" --hold 1e9 \
            --max-sim-time "$fixed_t" --report "$d/long$k.json"
        shorts+=("$d/short$k.json")
        longs+=("$d/long$k.json")
    }
    # Interleaved: one pair of ours, the Robotarium, the other pairs.
    pair 1
    if [[ "$py_min_steps" -gt 0 ]]; then
        py_min_steps="$("$venv/bin/python" -c 'import json,sys; print(json.load(open(sys.argv[1]))["steps"])' "$d/long1.json")"
        [[ "$py_min_steps" -gt "$py_max_steps" ]] && py_max_steps="$py_min_steps"
    fi
    py run --plan "$d/plan.json" --initial "$d/initial.csv" "${spots[@]}" --arena "${arena[@]}" \
        --hold 1 --min-steps "$py_min_steps" --max-steps "$py_max_steps" --json "$d/robotarium.json" >&2
    for ((k = 2; k <= reps; k++)); do
        pair "$k"
    done

    "$venv/bin/python" "$bench_py" compare --n "$n" --ours-conv "$d/conv.json" \
        --ours-short "${shorts[@]}" --ours-long "${longs[@]}" --robotarium "$d/robotarium.json" \
        --summary "$d/summary.json"
    echo "  load average (1, 5, 15 min) before N=$n: $load_before; after: $(uptime | sed 's/.*load average: //')"
done
