"""What the Rust runtime does to a law's output, in pure Python: the speed
cap, the collision barrier (with the right-hand slide round a robot in
the way), the single-integrator to unicycle map and the wheel limits;
and the go-to law of parked robots and of routes round stopped robots.

A line-for-line port of agent/src/law.rs (``saturate``, ``go_to``),
agent/src/barrier.rs, agent/src/deflect.rs, agent/src/unicycle.rs,
agent/src/route.rs and the step of agent/src/controller.rs, with the same
constants: a Python agent's robot drives as a Rust agent's would with the
same law. ``tests/tests/python_agents.rs`` compares the two on the same
inputs.

Why a port and not a call into the Rust code: the package then needs
nothing but the iceoryx2 wheel (no compiler, no shared library to build
and find), and the arithmetic is a few hundred floating-point operations
a step, which Python does in tens of microseconds. No numpy: the vectors
are two long.
"""

import math

# agent/src/barrier.rs BarrierParams::default()
SAFETY_RADIUS = 0.17
GAMMA = 100.0
WALL_MARGIN = 0.085
WALL_GAMMA = 100.0
TOLERANCE = 1e-12
MAX_ROWS = 8 + 4
# agent/src/params.rs
SENSING_RADIUS = 1.0
# agent/src/deflect.rs
DEFLECTION_BAND_M = 0.15
HEAD_ON_SIN = 0.26
BLOCKED_FRACTION = 0.3
MOVING_M_S = 0.01
# agent/src/route.rs
REACHED_M = 0.06
PASSED_M = 0.2
ROUTE_GAIN = 4.0
# msgs/src/robot_spec.rs RobotSpec::default() (the GRITSbot)
WHEEL_RADIUS = 0.016
BASE_LENGTH = 0.105
MAX_LINEAR_SPEED = 0.2
MAX_WHEEL_SPEED = 0.2 / 0.016
PROJECTION_DISTANCE = 0.05


def _finite(*vs):
    return all(math.isfinite(v) for v in vs)


def saturate(u, max_speed):
    """``u`` scaled down to at most ``max_speed`` (0 if anything is not finite)."""
    if not (_finite(u[0], u[1], max_speed) and max_speed > 0.0):
        return (0.0, 0.0)
    norm = math.hypot(u[0], u[1])
    if norm <= max_speed:
        return (u[0], u[1])
    s = max_speed / norm
    return (u[0] * s, u[1] * s)


def go_to(p, goal, gain, max_speed):
    """``saturate(gain * (goal - p), max_speed)``."""
    return saturate((gain * (goal[0] - p[0]), gain * (goal[1] - p[1])), max_speed)


class Arena:
    """The walls, metres, centred at the origin (``--arena W H``)."""

    def __init__(self, width=3.2, height=2.0):
        self.x_min, self.x_max = -width / 2.0, width / 2.0
        self.y_min, self.y_max = -height / 2.0, height / 2.0


class Constraints:
    """Half-planes ``normal . u <= bound`` on the velocity: four walls and
    one per robot read (agent/src/barrier.rs ``Constraints::for_robot``)."""

    def __init__(self, arena, position, readings):
        self.rows = []
        m = WALL_MARGIN
        walls = [
            ((1.0, 0.0), arena.x_max - m - position[0]),
            ((-1.0, 0.0), position[0] - (arena.x_min + m)),
            ((0.0, 1.0), arena.y_max - m - position[1]),
            ((0.0, -1.0), position[1] - (arena.y_min + m)),
        ]
        for normal, h in walls:
            self.push(normal, WALL_GAMMA * h * h * h)
        r2 = SAFETY_RADIUS * SAFETY_RADIUS
        for d in readings:
            dist = math.hypot(d[0], d[1])
            if not math.isfinite(dist) or dist < 1e-9:
                continue
            h = dist * dist - r2
            self.push((d[0] / dist, d[1] / dist), GAMMA * h * h * h / (4.0 * dist))

    def push(self, normal, bound):
        if len(self.rows) < MAX_ROWS:
            self.rows.append((normal, bound))
            return
        loosest = 0
        for i, r in enumerate(self.rows):
            if r[1] > self.rows[loosest][1]:
                loosest = i
        if bound < self.rows[loosest][1]:
            self.rows[loosest] = (normal, bound)

    def violation(self, u):
        worst = -math.inf
        for (n, b) in self.rows:
            worst = max(worst, n[0] * u[0] + n[1] * u[1] - b)
        return worst

    def clamp_along(self, d, v):
        lo, hi = -math.inf, math.inf
        for (n, b) in self.rows:
            c = n[0] * d[0] + n[1] * d[1]
            if c > 1e-12:
                hi = min(hi, b / c)
            elif c < -1e-12:
                lo = max(lo, b / c)
        return min(max(v, lo), hi) if lo <= hi else 0.0


def solve(nominal, constraints, speed_limit):
    """The velocity closest to ``nominal`` within the speed disc that
    meets every row (agent/src/barrier.rs ``solve``): ``(u, status)``,
    status "nominal", "modified" or "infeasible"."""
    s = speed_limit if (math.isfinite(speed_limit) and speed_limit > 0.0) else 0.0
    nom = nominal if _finite(nominal[0], nominal[1]) else (0.0, 0.0)
    if (math.hypot(nom[0], nom[1]) <= s * (1.0 + TOLERANCE) + TOLERANCE
            and constraints.violation(nom) <= TOLERANCE):
        return nom, "nominal"
    feasible = None  # (u, dist2)
    fallback = [(0.0, 0.0), math.inf, math.inf]

    def consider(u):
        nonlocal feasible
        if not _finite(u[0], u[1]):
            return
        norm2 = u[0] * u[0] + u[1] * u[1]
        if norm2 > s * s:
            k = s / math.sqrt(norm2)
            u = (u[0] * k, u[1] * k)
        dist2 = (u[0] - nom[0]) ** 2 + (u[1] - nom[1]) ** 2
        if feasible is not None and dist2 >= feasible[1]:
            return
        excess = constraints.violation(u)
        if excess <= TOLERANCE:
            feasible = (u, dist2)
        elif excess < fallback[1] or (excess == fallback[1] and dist2 < fallback[2]):
            fallback[0], fallback[1], fallback[2] = u, excess, dist2

    consider(nom)
    consider((0.0, 0.0))
    rows = constraints.rows
    for k, (an, ab) in enumerate(rows):
        if ab > s:
            continue
        e = an[0] * nom[0] + an[1] * nom[1] - ab
        consider((nom[0] - e * an[0], nom[1] - e * an[1]))
        t2 = s * s - ab * ab
        if t2 >= 0.0:
            t = math.sqrt(t2)
            foot = (ab * an[0], ab * an[1])
            along = (-an[1] * t, an[0] * t)
            consider((foot[0] + along[0], foot[1] + along[1]))
            consider((foot[0] - along[0], foot[1] - along[1]))
        for (cn, cb) in rows[k + 1:]:
            if cb > s:
                continue
            det = an[0] * cn[1] - an[1] * cn[0]
            if abs(det) < 1e-12:
                continue
            consider(((ab * cn[1] - an[1] * cb) / det, (an[0] * cb - ab * cn[0]) / det))
    if feasible is not None:
        return feasible[0], "modified"
    return fallback[0], "infeasible"


def deflect(nominal, offsets):
    """Slide past every robot in the way: on the side the nominal velocity
    already passes it, to its right when nearly head on
    (agent/src/deflect.rs)."""
    reach = SAFETY_RADIUS + DEFLECTION_BAND_M
    out = [nominal[0], nominal[1]]
    for d in offsets:
        dist = math.hypot(d[0], d[1])
        if not (1e-9 < dist < reach):
            continue
        dx, dy = d[0] / dist, d[1] / dist
        toward = nominal[0] * dx + nominal[1] * dy
        if toward <= 0.0:
            continue
        weight = min(max((reach - dist) / DEFLECTION_BAND_M, 0.0), 1.0)
        across = dx * nominal[1] - dy * nominal[0]
        speed = math.hypot(nominal[0], nominal[1])
        turn = -1.0 if across > HEAD_ON_SIN * speed else 1.0
        out[0] += turn * weight * toward * dy
        out[1] -= turn * weight * toward * dx
    return (out[0], out[1])


def solve_or_slide(nominal, constraints, offsets, cap):
    """The barrier's answer; when it leaves the robot held up, the answer
    for the velocity turned to the right of the robots in the way."""
    u, status = solve(nominal, constraints, cap)
    want = math.hypot(nominal[0], nominal[1])
    if not (want > MOVING_M_S and math.hypot(u[0], u[1]) < BLOCKED_FRACTION * want):
        return u, status
    side = deflect(nominal, offsets)
    return solve(saturate(side, cap), constraints, cap)


def si_to_uni(u, theta):
    """Single integrator to unicycle through a point 0.05 m ahead."""
    s, c = math.sin(theta), math.cos(theta)
    return c * u[0] + s * u[1], (-s * u[0] + c * u[1]) / PROJECTION_DISTANCE


def limit_wheels(v, w):
    """Both scaled by one factor so no wheel exceeds 12.5 rad/s."""
    half = w * BASE_LENGTH / 2.0
    right, left = (v + half) / WHEEL_RADIUS, (v - half) / WHEEL_RADIUS
    worst = max(abs(right), abs(left))
    if worst <= MAX_WHEEL_SPEED:
        return v, w
    s = MAX_WHEEL_SPEED / worst * (1.0 - 1e-12)
    return v * s, w * s


def _near(readings):
    r2 = SENSING_RADIUS * SENSING_RADIUS
    return [d for d in readings if d[0] * d[0] + d[1] * d[1] <= r2]


def velocity_command(u, pose, readings, max_speed, arena):
    """A single-integrator velocity ``u`` (m/s) of the robot at
    ``pose = (x, y, theta)`` to the unicycle command ``(v, w)`` the Rust
    runtime would send: cap, barrier and slide, unicycle map, wheel limits,
    and the forward speed certified along the heading."""
    p = (pose[0], pose[1])
    near = _near(readings)
    constraints = Constraints(arena, p, near)
    cap = min(max_speed, MAX_LINEAR_SPEED)
    nominal = saturate(u, cap)
    filtered, _ = solve_or_slide(nominal, constraints, near, cap)
    v, w = si_to_uni(filtered, pose[2])
    v, w = limit_wheels(v, w)
    v = constraints.clamp_along((math.cos(pose[2]), math.sin(pose[2])), v)
    if not _finite(v, w):
        return 0.0, 0.0
    return v, w


def unicycle_command(v, w, pose, readings, arena):
    """A unicycle command ``(v, w)`` of the robot at ``pose`` through the
    wheel limits and the barrier's bound on forward speed, no speed cap
    beyond the robot's own (agent/src/controller.rs ``unicycle``): how a
    robot waiting to set off along a path turns in place."""
    constraints = Constraints(arena, (pose[0], pose[1]), _near(readings))
    v, w = limit_wheels(v, w)
    v = constraints.clamp_along((math.cos(pose[2]), math.sin(pose[2])), v)
    return v, w


class RouteProgress:
    """How far along its route round stopped robots a robot is
    (agent/src/route.rs); starts over with every epoch."""

    def __init__(self):
        self.epoch = None
        self.leg = 0
        self.leg_start = (0.0, 0.0)

    def advance(self, assignment, p):
        if not _finite(p[0], p[1]):
            return
        if assignment.epoch != self.epoch:
            self.epoch, self.leg, self.leg_start = assignment.epoch, 0, p
        route = assignment.route_list()
        while self.leg < len(route):
            w = route[self.leg]
            to_p = (p[0] - w[0], p[1] - w[1])
            dist = math.hypot(to_p[0], to_p[1])
            leg = (w[0] - self.leg_start[0], w[1] - self.leg_start[1])
            beyond = to_p[0] * leg[0] + to_p[1] * leg[1] > 0.0
            if not (dist < REACHED_M or (beyond and dist < PASSED_M)):
                break
            self.leg += 1
            self.leg_start = w

    def waypoint(self, assignment):
        route = assignment.route_list()
        if assignment.epoch != self.epoch:
            return route[0] if route else None
        return route[self.leg] if self.leg < len(route) else None
