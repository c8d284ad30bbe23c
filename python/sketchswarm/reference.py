"""The shared reference a robot follows while the formed shape travels
along a path (docs/path.md): the coordinator's ``Motion``, received once
on the swarm-wide ``motion`` service and evaluated here at the simulated
time of the robot's own pose. A line-for-line port of
agent/src/reference.rs and of ``Motion::at`` / ``MotionState`` in
msgs/src/motion.rs, with the same constants, so that a Python robot
travels as a Rust one does.

What the package does with it (agent.py), as agent/src/controller.rs
does for a Rust law:

- the robot's place ``q_i`` (``tick.target``) becomes
  ``pivot + r(t) + R(phi(t)) (q_i - pivot)`` and each neighbour's placed
  offset ``q_i - q_j`` (``tick.offsets``) turns with it,
  ``R(phi(t)) (q_i - q_j)``;
- while the reference moves, ``tick.me`` and ``tick.neighbours`` are the
  robots' points projected up to 0.05 m ahead of their centres (faded in
  and out over ``LEAD_RAMP_S``), the point the unicycle map moves exactly;
- the velocity your law sets is scaled by ``Moved.feedback_scale()``
  (half at full look-ahead) and the place's own velocity is added as a
  feed-forward term before the cap, the barrier and the unicycle map;
- while the reference waits, a robot at its place first turns in place to
  face the way its place will set off (your loop is not run that step).
"""

import bisect
import math

from .control import PROJECTION_DISTANCE
from .payloads import MAX_MOTION_SAMPLES, ROLE_FORMATION

# agent/src/reference.rs
MOVING_FEEDBACK = 0.5
LEAD_RAMP_S = 1.0
SET_OFF_NEAR_M = 0.03
SET_OFF_ALIGNED_RAD = 0.1


class State:
    """The reference at one moment (msgs/src/motion.rs ``MotionState``):
    the shape's offset and turn and their rates."""

    __slots__ = ("offset", "turn", "velocity", "turn_rate")

    def __init__(self, offset=(0.0, 0.0), turn=0.0, velocity=(0.0, 0.0), turn_rate=0.0):
        self.offset = offset
        self.turn = turn
        self.velocity = velocity
        self.turn_rate = turn_rate

    def rotate(self, d):
        """A displacement turned by the shape's turn."""
        s, c = math.sin(self.turn), math.cos(self.turn)
        return (c * d[0] - s * d[1], s * d[0] + c * d[1])

    def place(self, pivot, q):
        """Where place ``q`` is now, ``pivot + r + R(phi) (q - pivot)``, and
        its velocity ``dr/dt + dphi/dt J R(phi) (q - pivot)``."""
        d = self.rotate((q[0] - pivot[0], q[1] - pivot[1]))
        at = (pivot[0] + self.offset[0] + d[0], pivot[1] + self.offset[1] + d[1])
        v = (self.velocity[0] - self.turn_rate * d[1], self.velocity[1] + self.turn_rate * d[0])
        return at, v


class Motion:
    """A received ``payloads.Motion`` as plain Python numbers: ``epoch``,
    ``start_s``, ``pivot``, ``samples`` ``[(t, (x, y), turn), ...]``."""

    def __init__(self, m):
        n = min(m.len, MAX_MOTION_SAMPLES)
        self.len = m.len
        self.epoch = m.epoch
        self.start_s = m.start_s
        self.pivot = (m.pivot[0], m.pivot[1])
        self.flags = m.flags
        self.samples = [(s.t, (s.offset[0], s.offset[1]), s.turn)
                        for s in (m.samples[i] for i in range(n))]
        self.times = [s[0] for s in self.samples]
        # The runs of moving segments, (from, to), for the look-ahead.
        self.runs = []
        start = None
        for k in range(len(self.samples) - 1):
            a, b = self.samples[k], self.samples[k + 1]
            moving = b[1] != a[1] or b[2] != a[2]
            if moving and start is None:
                start = a[0]
            last = k + 2 == len(self.samples)
            if start is not None and (not moving or last):
                self.runs.append((start, b[0] if moving else a[0]))
                start = None

    def validate(self):
        """``None`` if the motion may be followed, else why not
        (``Motion::validate``): 1 to 64 samples, every number finite, times
        non-negative and non-decreasing."""
        if self.len == 0 or self.len > MAX_MOTION_SAMPLES:
            return "no samples, or more than a motion carries"
        numbers = [self.start_s, self.pivot[0], self.pivot[1]]
        for t, o, turn in self.samples:
            numbers += [t, o[0], o[1], turn]
        if not all(math.isfinite(v) for v in numbers):
            return "non-finite number"
        if self.times[0] < 0.0 or any(b < a for a, b in zip(self.times, self.times[1:])):
            return "sample times go backwards"
        return None

    def at(self, time_s):
        """The reference at simulated time ``time_s`` (``Motion::at``): at
        rest before the first sample and after the last, linear between."""
        s = self.samples
        t = time_s - self.start_s
        if t < s[0][0]:
            return State(s[0][1], s[0][2])
        k = bisect.bisect_right(self.times, t)
        if k >= len(s):
            return State(s[-1][1], s[-1][2])
        a, b = s[k - 1], s[k]
        span = b[0] - a[0]
        if span <= 0.0:
            return State(b[1], b[2])
        f = (t - a[0]) / span
        return State(
            (a[1][0] + f * (b[1][0] - a[1][0]), a[1][1] + f * (b[1][1] - a[1][1])),
            a[2] + f * (b[2] - a[2]),
            ((b[1][0] - a[1][0]) / span, (b[1][1] - a[1][1]) / span),
            (b[2] - a[2]) / span,
        )

    def lead(self, time_s):
        """The look-ahead at ``time_s``, 0 to 1: over every run of moving
        segments faded in from its start and out until ``LEAD_RAMP_S``
        after its end; the largest over the runs."""
        t = time_s - self.start_s
        lead = 0.0
        for a, b in self.runs:
            f = min((t - a) / LEAD_RAMP_S, (b + LEAD_RAMP_S - t) / LEAD_RAMP_S)
            lead = max(lead, min(max(f, 0.0), 1.0))
        return lead

    def set_off(self, time_s, q):
        """While the reference rests at ``time_s`` (before its first sample
        or on a segment that does not move), the direction in which place
        ``q`` moves on the next moving segment, radians; None while it
        moves or after its end."""
        s = self.samples
        t = time_s - self.start_s
        k = bisect.bisect_right(self.times, t)
        if k >= len(s):
            return None
        resting = k == 0 or (s[k - 1][1] == s[k][1] and s[k - 1][2] == s[k][2])
        if not resting:
            return None
        first = max(k, 1)
        at = s[first - 1]
        b = next((j for j in range(first, len(s)) if s[j][1] != at[1] or s[j][2] != at[2]), None)
        if b is None:
            return None
        a, b = s[b - 1], s[b]
        span = max(b[0] - a[0], 1e-9)
        state = State(a[1], a[2],
                      ((b[1][0] - a[1][0]) / span, (b[1][1] - a[1][1]) / span),
                      (b[2] - a[2]) / span)
        _, v = state.place(self.pivot, q)
        return math.atan2(v[1], v[0]) if math.hypot(v[0], v[1]) > 1e-6 else None


class Moved:
    """An assignment moved by the motion at one moment: ``target``,
    ``offsets`` ``{J: (dx, dy)}``, ``feed_forward`` (m/s), ``lead`` (0 to
    1) and ``set_off`` (radians, or None)."""

    __slots__ = ("target", "offsets", "feed_forward", "lead", "set_off")

    def feedback_scale(self):
        """The factor on the law's velocity: 1 at rest down to
        ``MOVING_FEEDBACK`` at full look-ahead."""
        return 1.0 - (1.0 - MOVING_FEEDBACK) * self.lead

    def drive(self, u):
        """The velocity to send for the law's ``u``: the feed-forward plus
        the scaled feedback (agent/src/controller.rs)."""
        scale = self.feedback_scale()
        return (self.feed_forward[0] + scale * u[0], self.feed_forward[1] + scale * u[1])

    def ahead(self, pose):
        """``pose`` ``(x, y, theta)`` with its point moved ``lead`` times
        the projection distance (0.05 m) along its heading."""
        d = self.lead * PROJECTION_DISTANCE
        return (pose[0] + d * math.cos(pose[2]), pose[1] + d * math.sin(pose[2]), pose[2])


def turn_in_place(own, place, towards):
    """A robot within ``SET_OFF_NEAR_M`` of its place and more than
    ``SET_OFF_ALIGNED_RAD`` off the direction ``towards`` turns in place:
    the angular speed to do so (4 times the angle, at most 2 rad/s); None
    when it is aligned or not at its place yet."""
    near = math.hypot(own[0] - place[0], own[1] - place[1]) <= SET_OFF_NEAR_M
    off = _rem_euclid(towards - own[2] + math.pi, math.tau) - math.pi
    if near and abs(off) > SET_OFF_ALIGNED_RAD:
        return min(max(4.0 * off, -2.0), 2.0)
    return None


def _rem_euclid(x, m):
    """Rust's ``f64::rem_euclid`` for a positive ``m``."""
    r = math.fmod(x, m)
    return r + m if r < 0.0 else r


class Reference:
    """The motion a robot holds (none until the coordinator sends one)."""

    def __init__(self):
        self.motion = None

    def set(self, payload):
        """Holds the received ``payloads.Motion`` from now on if it
        validates; returns why not otherwise (the held one is kept)."""
        m = Motion(payload)
        why = m.validate()
        if why is None:
            self.motion = m
        return why

    def apply(self, assignment, time_s):
        """The assignment moved at ``time_s`` (a :class:`Moved`) when the
        motion is of its epoch and the robot holds a place in the
        formation; None otherwise (parked and idle robots stay put)."""
        m = self.motion
        if m is None or m.epoch != assignment.epoch or assignment.role != ROLE_FORMATION:
            return None
        state = m.at(time_s)
        q = (assignment.target[0], assignment.target[1])
        moved = Moved()
        moved.target, moved.feed_forward = state.place(m.pivot, q)
        moved.offsets = {n.robot: state.rotate((n.offset[0], n.offset[1]))
                         for n in assignment.neighbour_list()}
        moved.lead = m.lead(time_s)
        moved.set_off = m.set_off(time_s, q)
        return moved
