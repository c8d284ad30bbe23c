"""The same formation run as `coordinator run`, centrally, in one Python
process, on the Robotarium's own Python simulator (PyPI package
`robotarium-python-simulator` 0.0.0, module `rps`).

Used by scripts/bench-vs-robotarium.sh; see README.md beside this file.

Subcommands:

  initial  random initial poses from the Robotarium's own generator
           (rps.utilities.misc.generate_initial_conditions), as a CSV
           `x,y,theta` that `coordinator plan/run --initial` read too;
  spots    the parking spot of every spare robot, recovered from a recorded
           `coordinator run` (the plan JSON names the parked robots but not
           their spots);
  run      the formation run itself: our agents' law (agent/src/law.rs,
           agent/src/controller.rs) in numpy, the Robotarium's barrier
           certificate, its single-integrator to unicycle mapping and its
           `Robotarium.step()`, until every edge is within 0.025 m of its
           length for `--hold` simulated seconds, or a step cap; timed;
  compare  reads both sides' results and prints the benchmark lines.
"""

import argparse
import csv
import json
import math
import os
import statistics
import sys
import time

import numpy as np

# The package imports matplotlib at module level; never try a GUI backend.
os.environ.setdefault("MPLBACKEND", "Agg")

import rps.robotarium as robotarium  # noqa: E402
from rps.utilities.barrier_certificates import (  # noqa: E402
    create_single_integrator_barrier_certificate_with_boundary,
)
from rps.utilities.misc import generate_initial_conditions  # noqa: E402
from rps.utilities.transformations import create_si_to_uni_mapping  # noqa: E402

# --- What our runtime uses by default (read from the Rust sources) --------
# coordinator/src/plan/formation.rs, FormationParams::default():
GUARDED_GAIN = 10.0  # k of the distance term under the guarded law
PAPER_GAIN = 10.0  # k under the paper's law
DISPLACEMENT_GAIN = 2.0  # k_d of the displacement term and k_t of the target term
MAX_SPEED = 0.15  # speed cap of the single-integrator velocity, m/s
MARGIN = 0.2  # arena margin of the planner (parking grid), m
PARK_GAIN = 1.0  # Formation::assignments: a parked robot's go-to gain, 1/s
PARK_STEP = 0.3  # coordinator/src/plan/formation/parking.rs: STEP
# agent/src/barrier.rs, BarrierParams::default():
SAFETY_RADIUS = 0.17
BARRIER_GAIN = 100.0
# agent/src/unicycle.rs, RobotParams::default():
PROJECTION_DISTANCE = 0.05
# coordinator/src/runtime/convergence.rs:
EDGE_TOLERANCE_M = 0.025
# The Robotarium's (and our sim's) time step, s.
DT = 0.033


def read_initial(path):
    rows = []
    with open(path, newline="") as f:
        for line in f:
            line = line.strip()
            if line:
                rows.append([float(v) for v in line.split(",")])
    poses = np.zeros((3, len(rows)))
    for i, r in enumerate(rows):
        poses[: len(r), i] = r
    return poses


def cmd_initial(a):
    np.random.seed(a.seed)
    poses = generate_initial_conditions(a.robots, spacing=a.spacing, width=a.box[0], height=a.box[1])
    with open(a.out, "w") as f:
        for i in range(a.robots):
            f.write(f"{poses[0, i]:.17g},{poses[1, i]:.17g},{poses[2, i]:.17g}\n")


def parking_grid(arena, margin=MARGIN, step=PARK_STEP):
    """The planner's parking spots before filtering (parking.rs)."""
    w, h = arena
    x0, y0 = -w / 2 + margin, -h / 2 + margin
    nx = int(math.floor((w - 2 * margin) / step)) + 1
    ny = int(math.floor((h - 2 * margin) / step)) + 1
    return [(x0 + (k % nx) * step, y0 + (k // nx) * step) for k in range(nx * ny)]


def cmd_spots(a):
    """Each parked robot's spot: its recorded final position (after a long
    run) snapped to the nearest candidate the planner can choose, a point of
    its 0.3 m parking grid or the robot's own start."""
    plan = json.load(open(a.plan))
    start = read_initial(a.initial)
    last = {}
    with open(a.record, newline="") as f:
        for row in csv.DictReader(f):
            last[int(row["robot"])] = (float(row["x"]), float(row["y"]))
    grid = parking_grid(a.arena)
    worst = 0.0
    with open(a.out, "w") as f:
        for r in plan.get("parked", []):
            p = last[r]
            cands = grid + [(start[0, r], start[1, r])]
            c = min(cands, key=lambda q: math.dist(q, p))
            d = math.dist(c, p)
            if d > 0.03:
                print(
                    f"formation_bench spots: robot {r} ended {d:.3f} m from any planner spot; "
                    "using where it ended",
                    file=sys.stderr,
                )
                c = p
            worst = max(worst, min(d, 0.03))
            f.write(f"{r},{c[0]:.17g},{c[1]:.17g}\n")
    print(f"spots: {len(plan.get('parked', []))} parked robots, worst snap {worst * 1000:.1f} mm")


def saturate(u, cap):
    """agent::law::saturate, row-wise on an (m, 2) array."""
    norm = np.hypot(u[:, 0], u[:, 1])
    bad = ~np.isfinite(norm)
    scale = np.where(norm > cap, cap / np.where(norm > 0, norm, 1.0), 1.0)
    out = u * scale[:, None]
    out[bad] = 0.0
    return out


class Formation:
    """The plan of `coordinator plan --json`, as arrays."""

    def __init__(self, plan, spots_path, n_robots):
        self.law = plan["law"]
        self.robot_for_target = np.array(plan["assignment"], dtype=int)
        placed = plan["placed_targets"] if self.law == "guarded" else plan["targets"]
        self.placed = np.array(placed, dtype=float)
        e = np.array(plan["edges"], dtype=float).reshape(-1, 3)
        self.ei = e[:, 0].astype(int)
        self.ej = e[:, 1].astype(int)
        self.d2 = e[:, 2] ** 2
        self.d = e[:, 2]
        self.offset = self.placed[self.ei] - self.placed[self.ej]
        self.parked = np.array(plan.get("parked", []), dtype=int)
        self.spots = np.zeros((len(self.parked), 2))
        if len(self.parked):
            if not spots_path:
                sys.exit("formation_bench run: the plan parks robots: pass --spots")
            spot_of = {}
            with open(spots_path) as f:
                for line in f:
                    r, x, y = line.strip().split(",")
                    spot_of[int(r)] = (float(x), float(y))
            self.spots = np.array([spot_of[int(r)] for r in self.parked])
        self.n_robots = n_robots

    def velocities(self, xy):
        """Every robot's single-integrator velocity (2 x N): the agents' law
        (agent/src/controller.rs, Controller::try_command) before the barrier."""
        dxi = np.zeros((2, self.n_robots))
        p = xy[:, self.robot_for_target].T  # (n, 2), target order
        e = p[self.ei] - p[self.ej]
        err = np.einsum("ij,ij->i", e, e) - self.d2
        if self.law == "guarded":
            # anchored_velocity: -k sum (|e|^2 - d^2) e - k_d sum (e - off) + k_t (t - p)
            g = -GUARDED_GAIN * err[:, None] * e - DISPLACEMENT_GAIN * (e - self.offset)
        else:
            # paper_velocity: -k sum (|e|^2 - d^2) e
            g = -PAPER_GAIN * err[:, None] * e
        u = np.zeros_like(p)
        np.add.at(u, self.ei, g)
        np.add.at(u, self.ej, -g)
        if self.law == "guarded":
            u += DISPLACEMENT_GAIN * (self.placed - p)
        dxi[:, self.robot_for_target] = saturate(u, MAX_SPEED).T
        if len(self.parked):
            # law::go_to(p, spot, gain 1.0, cap), then the cap again.
            q = xy[:, self.parked].T
            dxi[:, self.parked] = saturate(PARK_GAIN * (self.spots - q), MAX_SPEED).T
        return dxi

    def max_edge_error(self, xy):
        p = xy[:, self.robot_for_target].T
        e = p[self.ei] - p[self.ej]
        if len(e) == 0:
            return 0.0
        return float(np.max(np.abs(np.hypot(e[:, 0], e[:, 1]) - self.d)))


def make_robotarium(poses, arena):
    n = poses.shape[1]
    # show_figure=False: headless, nothing is drawn. sim_in_real_time=False:
    # Robotarium.step() otherwise busy-waits until 0.033 s of wall time have
    # passed since the previous step (it does so only when it also draws, but
    # we switch both off so the loop runs as fast as the code allows).
    kw = dict(show_figure=False, sim_in_real_time=False)
    if n <= 50:
        return robotarium.Robotarium(number_of_robots=n, initial_conditions=poses.copy(), **kw)
    # RobotariumABC asserts 0 <= N <= 50 (the real testbed's fleet). Build it
    # for one robot and then set the fleet: step(), get_poses(),
    # set_velocities() and _validate() all work on number_of_robots, poses
    # and velocities and on nothing sized at construction.
    r = robotarium.Robotarium(number_of_robots=1, initial_conditions=poses[:, :1].copy(), **kw)
    r.number_of_robots = n
    r.poses = poses.copy()
    r.velocities = np.zeros((2, n))
    w, h = arena
    r.boundaries = [-w / 2, -h / 2, w, h]  # used by _validate() only
    return r


def cmd_run(a):
    plan = json.load(open(a.plan))
    poses = read_initial(a.initial)
    n = poses.shape[1]
    if plan["robots"] != n:
        sys.exit(f"formation_bench run: the plan is for {plan['robots']} robots, the CSV has {n}")
    f = Formation(plan, a.spots, n)
    w, h = a.arena
    r = make_robotarium(poses, a.arena)
    # The Robotarium's single-integrator barrier certificate with its
    # rectangular boundary rows: one QP (cvxopt) over all robots per step,
    # safety radius and gain as our agents' BarrierParams (0.17 m, 100), the
    # speed threshold at our cap (0.15 m/s).
    barrier = create_single_integrator_barrier_certificate_with_boundary(
        barrier_gain=BARRIER_GAIN,
        safety_radius=SAFETY_RADIUS,
        magnitude_limit=MAX_SPEED,
        boundary_points=np.array([-w / 2, w / 2, -h / 2, h / 2]),
    )
    # The Robotarium's single-integrator to unicycle mapping, l = 0.05 m
    # (default angular limit pi rad/s); like our agents we feed it
    # velocities computed at the robot centres.
    si_to_uni, _uni_to_si = create_si_to_uni_mapping(projection_distance=PROJECTION_DISTANCE)
    ids = np.arange(n)

    t_law = t_barrier = t_step = t_check = 0.0
    since = None
    converged_step = None
    converged_at = None
    steps = 0
    err = f.max_edge_error(poses[:2])
    x = r.get_poses()
    wall0 = time.perf_counter()
    loop_conv = None
    while steps < a.max_steps:
        t0 = time.perf_counter()
        dxi = f.velocities(x[:2, :])
        t1 = time.perf_counter()
        dxi = barrier(dxi, x[:2, :])
        t2 = time.perf_counter()
        dxu = si_to_uni(dxi, x)
        r.set_velocities(ids, dxu)
        r.step()
        x = r.get_poses()
        t3 = time.perf_counter()
        steps += 1
        # coordinator/src/runtime/convergence.rs, ConvergenceWatch.
        now = steps * DT
        err = f.max_edge_error(x[:2, :])
        if converged_step is None:
            if err <= EDGE_TOLERANCE_M:
                if since is None:
                    since = now
                if now - since >= a.hold:
                    converged_at = since
                    converged_step = steps
                    loop_conv = time.perf_counter() - wall0
            else:
                since = None
        t4 = time.perf_counter()
        t_law += t1 - t0
        t_barrier += t2 - t1
        t_step += t3 - t2
        t_check += t4 - t3
        if converged_step is not None and steps >= a.min_steps:
            break
    loop = time.perf_counter() - wall0
    # Robotarium._validate() counts, per step, robots outside the arena, pairs
    # closer than one robot diameter (0.11 m) and wheel-limit violations
    # (this version's step() only counts those, it does not clip the wheels).
    errors = r._errors if isinstance(r._errors, dict) else {}
    collisions = int(errors.get("collision", 0))
    actuator = int(errors.get("actuator", 0))
    boundary = int(errors.get("boundary", 0))
    out = {
        "robots": n,
        "targets": int(len(f.robot_for_target)),
        "edges": int(len(f.d)),
        "parked": int(len(f.parked)),
        "law": f.law,
        "steps": steps,
        "converged": converged_step is not None,
        "converged_step": converged_step,
        "convergence_time_s": converged_at,
        "max_edge_error_m": err,
        "loop_wall_s": loop,
        "steps_per_s": steps / loop,
        "steps_per_s_to_convergence": (converged_step / loop_conv) if loop_conv else None,
        "law_s": t_law,
        "barrier_s": t_barrier,
        "map_and_step_s": t_step,
        "check_s": t_check,
        "robotarium_collision_iterations": collisions,
        "robotarium_actuator_iterations": actuator,
        "robotarium_boundary_iterations": boundary,
        "numpy": np.__version__,
    }
    with open(a.json, "w") as fh:
        json.dump(out, fh, indent=1)
    print(
        f"robotarium: N={n} {steps} steps in {loop:.2f} s ({steps / loop:.1f} steps/s); "
        f"converged {'at step ' + str(converged_step) if converged_step else 'no'}; "
        f"per step: law {t_law / steps * 1e3:.2f} ms, barrier {t_barrier / steps * 1e3:.2f} ms, "
        f"map+step {t_step / steps * 1e3:.2f} ms"
    )


def cmd_compare(a):
    """Prints the benchmark line (and detail lines) for one N."""

    def load(p):
        return json.load(open(p))

    conv = load(a.ours_conv)
    short = [load(p) for p in a.ours_short]
    long_ = [load(p) for p in a.ours_long]
    py = load(a.robotarium)
    w1 = statistics.median(d["wall_time_s"] for d in short)
    spread = max(d["wall_time_s"] for d in short) - min(d["wall_time_s"] for d in short)
    s1 = statistics.median(d["steps"] for d in short)
    sk = statistics.median(d["steps"] for d in long_)
    # One rate per (1-step run, long run) pair; start-up and shutdown cancel
    # within a pair. The median of the pairs is ours.
    each = []
    invalid = 0
    for c, b in zip(short, long_):
        dt = b["wall_time_s"] - c["wall_time_s"]
        if dt > 0:
            each.append((b["steps"] - c["steps"]) / dt)
        else:
            invalid += 1  # the 1-step run took longer than the long run: a stall
    if not each:
        sys.exit("formation_bench compare: every 1-step run took longer than its long run; rerun")
    ours = statistics.median(each)
    walls = "; ".join(
        f"{c['wall_time_s']:.2f} s / {b['wall_time_s']:.2f} s" for c, b in zip(short, long_)
    )
    conv_stepping = conv["wall_time_s"] - w1
    theirs = py["steps_per_s"]
    print(f"bench-vs-robotarium: N={a.n} ours {ours:.1f} steps/s, robotarium {theirs:.2f} steps/s, ratio {ours / theirs:.1f}")
    print(
        f"  ours: stepping phase only = (steps of a {int(sk)}-step run - steps of a {int(s1)}-step run) / "
        f"(difference of their wall times), median of {len(each)} pairs "
        f"[{', '.join(f'{v:.0f}' for v in each)}]"
        + (f" ({invalid} pair(s) dropped: the 1-step run took longer than the long one)" if invalid else "")
        + f"; start-up and shutdown excluded (wall of 1-step / long run: {walls})"
    )
    if conv_stepping > 3 * spread and conv_stepping > 0:
        conv_rate = f"~{conv['steps'] / conv_stepping:.0f} steps/s with the 1-step run's time subtracted"
    else:
        conv_rate = "too short to time apart from start-up (its stepping is within the start-up's spread)"
    print(
        f"  ours: convergence run {conv['steps']} steps ({'converged' if conv['converged'] else 'NOT converged'} "
        f"at {conv['convergence_time_s'] or float('nan'):.3f} s + {a.hold:g} s hold), wall {conv['wall_time_s']:.2f} s with start-up, "
        f"{conv_rate}; contacts {conv['contacts']}, "
        f"step latency p50 {conv['step_latency_p50_us']} us"
    )
    cs = py["converged_step"]
    print(
        f"  robotarium: {py['steps']} steps timed ({'converged at step ' + str(cs) if cs else 'did NOT converge'}"
        f"{', then ran on to ' + str(py['steps']) if cs and py['steps'] > cs else ''}), "
        f"{py['steps_per_s']:.2f} steps/s over them"
        + (
            f", {py['steps_per_s_to_convergence']:.2f} steps/s up to convergence"
            if py["steps_per_s_to_convergence"]
            else ""
        )
        + f"; per step: law {py['law_s'] / py['steps'] * 1e3:.2f} ms, barrier {py['barrier_s'] / py['steps'] * 1e3:.2f} ms, "
        f"map+step {py['map_and_step_s'] / py['steps'] * 1e3:.2f} ms; "
        f"Robotarium's own checks: {py['robotarium_collision_iterations']} collision, "
        f"{py['robotarium_actuator_iterations']} wheel-limit, {py['robotarium_boundary_iterations']} boundary counts"
    )
    if a.summary:
        row = {
            "n": a.n,
            "ours_steps_per_s": ours,
            "ours_pairs": each,
            "ours_pairs_dropped": invalid,
            "ours_startup_s": w1,
            "ours_fixed_steps": sk,
            "ours_conv_steps": conv["steps"],
            "ours_conv_converged": conv["converged"],
            "ours_conv_stepping_s": conv_stepping,
            "ours_startup_spread_s": spread,
            "ours_conv_wall_s": conv["wall_time_s"],
            "robotarium_steps_per_s": theirs,
            "robotarium_steps": py["steps"],
            "robotarium_converged_step": cs,
            "ratio": ours / theirs,
        }
        with open(a.summary, "w") as fh:
            json.dump(row, fh, indent=1)


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = p.add_subparsers(dest="cmd", required=True)

    s = sub.add_parser("initial")
    s.add_argument("--robots", type=int, required=True)
    s.add_argument("--seed", type=int, default=1)
    s.add_argument("--box", type=float, nargs=2, default=[2.5, 1.5], metavar=("W", "H"))
    s.add_argument("--spacing", type=float, default=0.2)
    s.add_argument("--out", required=True)
    s.set_defaults(fn=cmd_initial)

    s = sub.add_parser("spots")
    s.add_argument("--plan", required=True)
    s.add_argument("--record", required=True)
    s.add_argument("--initial", required=True)
    s.add_argument("--arena", type=float, nargs=2, default=[3.2, 2.0], metavar=("W", "H"))
    s.add_argument("--out", required=True)
    s.set_defaults(fn=cmd_spots)

    s = sub.add_parser("run")
    s.add_argument("--plan", required=True)
    s.add_argument("--initial", required=True)
    s.add_argument("--spots")
    s.add_argument("--arena", type=float, nargs=2, default=[3.2, 2.0], metavar=("W", "H"))
    s.add_argument("--hold", type=float, default=1.0, help="criterion held this long, simulated s")
    s.add_argument("--max-steps", type=int, default=3637, help="step cap (default 120 s)")
    s.add_argument("--min-steps", type=int, default=0, help="keep stepping after convergence up to this many")
    s.add_argument("--json", required=True)
    s.set_defaults(fn=cmd_run)

    s = sub.add_parser("compare")
    s.add_argument("--n", type=int, required=True)
    s.add_argument("--hold", type=float, default=1.0)
    s.add_argument("--ours-conv", required=True)
    s.add_argument("--ours-short", nargs="+", required=True)
    s.add_argument("--ours-long", nargs="+", required=True)
    s.add_argument("--robotarium", required=True)
    s.add_argument("--summary")
    s.set_defaults(fn=cmd_compare)

    a = p.parse_args()
    a.fn(a)


if __name__ == "__main__":
    main()
