"""The swarm's payloads as ctypes structures, byte for byte as
docs/protocol.md lays them out (and as the Rust ``#[repr(C)]`` types in
``msgs/`` are). Each carries the same iceoryx2 type name as its Rust
twin (``type_name()``), so iceoryx2 lets a Python process open the
services the Rust processes created, and refuses it if a size or an
alignment differed. ``tests/tests/python_agents.rs`` checks sizes and
offsets against the Rust types.
"""

import ctypes

MAX_PROXIMITY = 8
MAX_NEIGHBOURS = 16
MAX_ROUTE = 8
RETIRED_WORDS = 16
MAX_MOTION_SAMPLES = 64

FLAG_HALTED = 1

ROLE_IDLE = 0
ROLE_FORMATION = 1
ROLE_PARK = 2

LAW_PAPER = 0
LAW_GUARDED = 1

TARGET_NONE = 0xFFFF_FFFF


class Pose(ctypes.Structure):
    """One robot's pose at one step (in a ``Sensor`` sample, and in the
    coordinator's snapshot): 64 bytes."""

    _fields_ = [
        ("step", ctypes.c_uint64),
        ("time_s", ctypes.c_double),
        ("x", ctypes.c_double),
        ("y", ctypes.c_double),
        ("theta", ctypes.c_double),
        ("v", ctypes.c_double),
        ("w", ctypes.c_double),
        ("robot", ctypes.c_uint32),
        ("flags", ctypes.c_uint32),
    ]

    @staticmethod
    def type_name():
        return "sketchswarm::Pose"


class ProximityReading(ctypes.Structure):
    """Another robot's centre minus this one's, metres: 16 bytes."""

    _fields_ = [("dx", ctypes.c_double), ("dy", ctypes.c_double)]

    @staticmethod
    def type_name():
        return "sketchswarm::ProximityReading"


class Proximity(ctypes.Structure):
    """The robots within 0.5 m, nearest first (in robot K's ``Sensor``
    samples): 144 bytes."""

    _fields_ = [
        ("step", ctypes.c_uint64),
        ("robot", ctypes.c_uint32),
        ("count", ctypes.c_uint32),
        ("readings", ProximityReading * MAX_PROXIMITY),
    ]

    @staticmethod
    def type_name():
        return "sketchswarm::Proximity"


class Sensor(ctypes.Structure):
    """What robot K's agent receives each step on ``robot/K/sensor`` (sim
    -> agent K only): its own pose, its proximity reading and the poses of
    the robots its last command asked for (its graph neighbours), all of
    one step: 1248 bytes."""

    _fields_ = [
        ("step", ctypes.c_uint64),
        ("robot", ctypes.c_uint32),
        ("neighbour_count", ctypes.c_uint32),
        ("own", Pose),
        ("proximity", Proximity),
        ("neighbours", Pose * MAX_NEIGHBOURS),
    ]

    @staticmethod
    def type_name():
        return "sketchswarm::Sensor"

    def neighbour_list(self):
        """The valid neighbour poses, in the order asked."""
        return [self.neighbours[i] for i in range(min(self.neighbour_count, MAX_NEIGHBOURS))]

    def neighbour(self, robot):
        """The pose of robot ``robot`` if this sample carries it, else
        ``None`` (as ``Sensor::neighbour``)."""
        for p in self.neighbour_list():
            if p.robot == robot:
                return p
        return None


class Command(ctypes.Structure):
    """A unicycle command for one step (agent K -> sim), and the robots
    whose poses K's next sensor samples should carry (its assignment's
    neighbours, in order): 104 bytes."""

    _fields_ = [
        ("step", ctypes.c_uint64),
        ("epoch", ctypes.c_uint64),
        ("v", ctypes.c_double),
        ("w", ctypes.c_double),
        ("robot", ctypes.c_uint32),
        ("neighbour_count", ctypes.c_uint32),
        ("neighbours", ctypes.c_uint32 * MAX_NEIGHBOURS),
    ]

    @staticmethod
    def type_name():
        return "sketchswarm::Command"

    def set_neighbours(self, robots):
        """Asks for the poses of ``robots`` (at most ``MAX_NEIGHBOURS``; as
        ``Command::with_neighbours``)."""
        self.neighbour_count = 0
        for r in list(robots)[:MAX_NEIGHBOURS]:
            self.neighbours[self.neighbour_count] = r
            self.neighbour_count += 1
        return self

    def neighbour_list(self):
        """The robots asked for."""
        return [self.neighbours[i] for i in range(min(self.neighbour_count, MAX_NEIGHBOURS))]


class Neighbour(ctypes.Structure):
    """A graph neighbour J with d_ij and q_i - q_j: 32 bytes."""

    _fields_ = [
        ("robot", ctypes.c_uint32),
        ("_reserved", ctypes.c_uint32),
        ("desired_distance", ctypes.c_double),
        ("offset", ctypes.c_double * 2),
    ]

    @staticmethod
    def type_name():
        return "sketchswarm::Neighbour"


class Assignment(ctypes.Structure):
    """What robot K is asked to do (coordinator -> agent K, echoed on
    ``held``): 712 bytes."""

    _fields_ = [
        ("epoch", ctypes.c_uint64),
        ("robot", ctypes.c_uint32),
        ("role", ctypes.c_uint32),
        ("law", ctypes.c_uint32),
        ("neighbour_count", ctypes.c_uint32),
        ("gain", ctypes.c_double),
        ("displacement_gain", ctypes.c_double),
        ("max_speed", ctypes.c_double),
        ("target_index", ctypes.c_uint32),
        ("route_len", ctypes.c_uint32),
        ("target", ctypes.c_double * 2),
        ("neighbours", Neighbour * MAX_NEIGHBOURS),
        ("route", (ctypes.c_double * 2) * MAX_ROUTE),
    ]

    @staticmethod
    def type_name():
        return "sketchswarm::Assignment"

    @classmethod
    def idle(cls, robot):
        """Epoch 0, role idle: what a robot holds before its first one."""
        a = cls()
        a.robot = robot
        a.target_index = TARGET_NONE
        return a

    def neighbour_list(self):
        return [self.neighbours[i] for i in range(min(self.neighbour_count, MAX_NEIGHBOURS))]

    def route_list(self):
        return [(self.route[i][0], self.route[i][1]) for i in range(min(self.route_len, MAX_ROUTE))]

    def validate(self):
        """``None`` if the assignment may be acted on, else why not (as
        ``Assignment::validate`` in msgs/src/coordinator_to_agent.rs)."""
        if self.role not in (ROLE_IDLE, ROLE_FORMATION, ROLE_PARK):
            return "unknown role"
        if self.law not in (LAW_PAPER, LAW_GUARDED):
            return "unknown law"
        if self.neighbour_count > MAX_NEIGHBOURS:
            return "too many neighbours"
        if self.route_len > MAX_ROUTE:
            return "too many waypoints"
        numbers = [self.gain, self.displacement_gain, self.max_speed, self.target[0], self.target[1]]
        numbers += [c for w in self.route_list() for c in w]
        if not all(_finite(v) for v in numbers):
            return "non-finite number"
        if self.gain < 0.0 or self.displacement_gain < 0.0 or self.max_speed < 0.0:
            return "negative gain or speed"
        for n in self.neighbour_list():
            if n.robot == self.robot:
                return "a robot cannot be its own neighbour"
            if not (_finite(n.desired_distance) and n.desired_distance > 0.0
                    and _finite(n.offset[0]) and _finite(n.offset[1])):
                return "bad neighbour distance or offset"
        return None


class SimControl(ctypes.Structure):
    """Coordinator -> sim (a robot's process never opens it): 272 bytes."""

    _fields_ = [
        ("seq", ctypes.c_uint64),
        ("command", ctypes.c_uint32),
        ("pause_at_step", ctypes.c_uint32),
        ("retired", ctypes.c_uint64 * RETIRED_WORDS),
        ("bridged", ctypes.c_uint64 * RETIRED_WORDS),
    ]

    @staticmethod
    def type_name():
        return "sketchswarm::SimControl"


class SimStatus(ctypes.Structure):
    """Sim -> coordinator, the snapshot's user header: 88 bytes."""

    _fields_ = [
        ("step", ctypes.c_uint64),
        ("time_s", ctypes.c_double),
        ("contacts", ctypes.c_uint64),
        ("rejected_commands", ctypes.c_uint64),
        ("clamped_commands", ctypes.c_uint64),
        ("halted", ctypes.c_uint32),
        ("robots", ctypes.c_uint32),
        ("step_latency_us", ctypes.c_uint64),
        ("responsive", ctypes.c_uint32),
        ("paused", ctypes.c_uint32),
        ("min_epoch", ctypes.c_uint64),
        ("epoch_lagging", ctypes.c_uint32),
        ("mode", ctypes.c_uint32),
        ("step_period_us", ctypes.c_uint64),
    ]

    @staticmethod
    def type_name():
        return "sketchswarm::SimStatus"


class MotionSample(ctypes.Structure):
    """One sample of a motion's reference: seconds after ``start_s``, the
    shape's offset (m) and turn about the pivot (rad): 32 bytes."""

    _fields_ = [
        ("t", ctypes.c_double),
        ("offset", ctypes.c_double * 2),
        ("turn", ctypes.c_double),
    ]

    @staticmethod
    def type_name():
        return "sketchswarm::MotionSample"


class Motion(ctypes.Structure):
    """Coordinator -> every agent, once per motion of the formed shape
    (docs/path.md; reference.py evaluates it): 2088 bytes."""

    FLAG_TURN = 1

    _fields_ = [
        ("epoch", ctypes.c_uint64),
        ("start_s", ctypes.c_double),
        ("pivot", ctypes.c_double * 2),
        ("flags", ctypes.c_uint32),
        ("len", ctypes.c_uint32),
        ("samples", MotionSample * MAX_MOTION_SAMPLES),
    ]

    @staticmethod
    def type_name():
        return "sketchswarm::Motion"


ALL = [Pose, ProximityReading, Proximity, Sensor, Command, Neighbour, Assignment, SimControl, SimStatus,
       MotionSample, Motion]


def _finite(v):
    return v == v and v not in (float("inf"), float("-inf"))


def layout():
    """Every payload's type name, size, alignment and each field's
    ``[offset, size]``: what the layout test compares with the Rust types."""
    out = {}
    for t in ALL:
        out[t.__name__] = {
            "type_name": t.type_name(),
            "size": ctypes.sizeof(t),
            "align": ctypes.alignment(t),
            "fields": {name: [getattr(t, name).offset, getattr(t, name).size]
                       for name, _ in t._fields_},
        }
    return out
