"""One robot's process in Python: the ports of docs/protocol.md over
iceoryx2's own Python bindings, and a Robotarium-like loop.

    from sketchswarm import Agent
    agent = Agent.from_env()
    for tick in agent.ticks():
        x, y, theta = tick.me
        ...
        agent.set_velocity(vx, vy)

The package answers everything a robot's process must answer by itself,
as the Rust agent does: the assignment and its echo on ``held``, an idle
robot's (0, 0), a parked robot's drive to its spot, a route round
stopped robots, the 1 s heartbeat, SIGTERM and SIGINT (``ticks()`` ends),
and a swarm that is gone (``ticks()`` ends). Your loop body runs only for
a robot in the formation, once a step.

As the Rust agent (agent/src/ports.rs), it attaches only to its own
robot's services (``robot/K/sensor``, ``cmd``, ``assignment``, ``held``)
and the swarm-wide ``sim/tick``, ``sim/cmd_ready`` and ``motion``: its
graph neighbours' poses reach it inside its own sensor samples, because
every command it sends asks for them.
"""

import math
import os
import time

import iceoryx2 as iox

from . import control
from .payloads import (
    ROLE_FORMATION,
    ROLE_IDLE,
    ROLE_PARK,
    Assignment,
    Command,
    Motion,
    Proximity,
    Sensor,
)
from .reference import Reference, turn_in_place

# As msgs/src/limits.rs.
MAX_ROBOTS = 1024
MAX_NEIGHBOURS = 16
# A robot's sensor service: its agent, a restarted agent's new port, a
# bridge and a few observers.
SENSOR_MAX_SUBSCRIBERS = 8
# Nodes that may attach to one per-robot service.
ROBOT_SERVICE_MAX_NODES = 12
# The swarm-wide sim/tick event: every agent and a few observers.
TICK_MAX_LISTENERS = MAX_ROBOTS + 16
# iceoryx2's root directory for the swarm's records and event sockets, in
# memory rather than iceoryx2's default on the disk (msgs/src/ipc.rs ROOT).
IOX_ROOT = "/dev/shm/sketchswarm/iox2/"
# msgs/src/limits.rs MOTION_MAX_SUBSCRIBERS: every agent and a few observers.
MOTION_MAX_SUBSCRIBERS = MAX_ROBOTS + 8

LIVENESS_CHECK_S = 1.0
SILENCE_S = 5.0
CHECK_EVERY_S = 2.0

_SERVICE = iox.ServiceType.Ipc


class Tick:
    """What robot K knows at one step (all in the arena frame: metres, x
    right, y up, headings counter-clockwise from +x).

    - ``robot``: K; ``step``, ``time_s``: the step and its simulated time;
    - ``me``: own pose ``(x, y, theta)``;
    - ``neighbours``: ``{J: (x, y, theta)}`` for each graph neighbour J
      whose pose the step's sensor sample carried (a neighbour of a new
      assignment is first asked for in this step's command, so it is
      absent until the next sample);
    - ``desired``: ``{J: d_ij}``, the desired distance to every listed
      neighbour (metres); ``offsets``: ``{J: (dx, dy)}``, q_i - q_j of the
      placed shape;
    - ``target``: ``(x, y)``, this robot's place in the placed shape;
    - ``proximity``: ``[(dx, dy), ...]``, the robots within 0.5 m relative
      to this one, nearest first;
    - ``gain``, ``displacement_gain``, ``max_speed``: the assignment's
      numbers (the paper's k, the guarded law's k_d, the speed cap);
    - ``epoch``, ``law`` (0 paper, 1 guarded): of the assignment;
      ``assignment``: the raw ctypes ``Assignment``.

    While the formed shape travels along a path (``run --path``,
    docs/path.md), ``target`` and ``offsets`` are the moved ones, and
    ``me`` and ``neighbours`` are the robots' points up to 0.05 m ahead of
    their centres; the package adds the shape's own velocity to what your
    law sets (reference.py).
    """

    __slots__ = (
        "robot", "step", "time_s", "me", "neighbours", "desired", "offsets",
        "target", "proximity", "gain", "displacement_gain", "max_speed",
        "epoch", "law", "assignment",
    )

    def __repr__(self):
        return (f"Tick(robot={self.robot}, step={self.step}, me={self.me}, "
                f"neighbours={self.neighbours}, target={self.target})")


def _config():
    cfg = iox.config.default()
    cfg.global_cfg.root_path = iox.Path.new(IOX_ROOT)
    # As msgs/src/ipc.rs config() sets them (these matter when this process
    # is the first to open a service).
    ev = cfg.defaults.event
    ev.max_listeners = 16
    ev.max_notifiers = MAX_ROBOTS + 16
    ev.max_nodes = MAX_ROBOTS + 32
    ev.event_id_max_value = MAX_ROBOTS + 16
    ps = cfg.defaults.publish_subscribe
    ps.max_subscribers = SENSOR_MAX_SUBSCRIBERS
    ps.max_nodes = ROBOT_SERVICE_MAX_NODES
    # Room for 4 gone publishers per subscriber, not 128: 460 KiB of heap
    # per subscriber otherwise (msgs/src/ipc.rs EXPIRED_CONNECTIONS).
    ps.subscriber_expired_connection_buffer = 4
    # A member of a swarm leaves dead nodes to the coordinator and the sim.
    node = cfg.global_cfg.node
    node.cleanup_dead_nodes_on_creation = False
    node.cleanup_dead_nodes_on_destruction = False
    # Nor when it opens a service (msgs/src/ipc.rs create_member_node says why).
    cfg.global_cfg.service.cleanup_dead_nodes_on_open = False
    return cfg


class Names:
    """Service names under ``sketchswarm/NAME/`` (msgs/src/names.rs)."""

    def __init__(self, swarm):
        self.swarm = swarm
        self.root = f"sketchswarm/{swarm}"

    def robot(self, k, what):
        return f"{self.root}/robot/{k}/{what}"

    def sensor(self, k):
        return self.robot(k, "sensor")

    def command(self, k):
        return self.robot(k, "cmd")

    def assignment(self, k):
        return self.robot(k, "assignment")

    def held(self, k):
        return self.robot(k, "held")

    def tick(self):
        return f"{self.root}/sim/tick"

    def cmd_ready(self):
        return f"{self.root}/sim/cmd_ready"

    def motion(self):
        return f"{self.root}/motion"

    def agent_node(self, k):
        return f"{self.swarm}-agent-{k}"

    def sim_node(self):
        return f"{self.swarm}-sim"

    def coordinator_node(self):
        return f"{self.swarm}-coordinator"

    def bridge_node_prefix(self):
        return f"{self.swarm}-tool-bridge"


class Agent:
    """Robot ``robot``'s process in swarm ``swarm``: opens its ports at
    once (the node ``NAME-agent-K``, which is how the sim and the
    coordinator know it lives)."""

    def __init__(self, swarm, robot, arena=(3.2, 2.0)):
        if not (0 <= robot < MAX_ROBOTS):
            raise ValueError(f"robot {robot} is not a robot of any swarm: ids go from 0 to {MAX_ROBOTS - 1}")
        iox.set_log_level(iox.LogLevel.Error)
        self.robot = robot
        self.names = Names(swarm)
        self.arena = control.Arena(*arena)
        self._cfg = _config()
        self.node = (iox.NodeBuilder.new()
                     .name(iox.NodeName.new(self.names.agent_node(robot)))
                     .config(self._cfg)
                     .signal_handling_mode(iox.SignalHandlingMode.Disabled)
                     .create(_SERVICE))
        n = self.names
        self._sensor = self._pubsub(n.sensor(robot), Sensor, 1, SENSOR_MAX_SUBSCRIBERS,
                                    ROBOT_SERVICE_MAX_NODES, 1, 2).subscriber_builder().create()
        self._tick = self._event(n.tick(), 4, TICK_MAX_LISTENERS).listener_builder().create()
        self._command = self._pubsub(n.command(robot), Command, 1, 4, 8, 0, 4) \
            .publisher_builder().create()
        self._ready = self._event(n.cmd_ready(), MAX_ROBOTS + 16, 8).notifier_builder() \
            .default_event_id(iox.EventId.new(robot)).create()
        self._assignment_sub = self._pubsub(n.assignment(robot), Assignment, 1, 4, 8, 1, 2) \
            .subscriber_builder().create()
        self._held = self._pubsub(n.held(robot), Assignment, 1, 4, 8, 1, 2) \
            .publisher_builder().create()
        self._motion = self._pubsub(n.motion(), Motion, 1, MOTION_MAX_SUBSCRIBERS,
                                    MOTION_MAX_SUBSCRIBERS + 8, 1, 1).subscriber_builder().create()
        self._reference = Reference()
        self._moved = None
        self.rejected_motions = 0
        self.assignment = Assignment.idle(robot)
        self._own = None
        self._prox = Proximity()
        # The newest valid sensor sample (its neighbour poses).
        self._sample = Sensor()
        self._route = control.RouteProgress()
        self._wanted = None
        now = time.monotonic()
        self._last_tick = now
        self._last_heard = now
        self._next_look = now
        self._ticked = False
        self._parent = os.getppid()
        self.rejected_assignments = 0
        self.rejected_poses = 0
        self.steps = 0

    @classmethod
    def from_env(cls):
        """The robot of ``SKETCHSWARM_ROBOT`` in the swarm of
        ``SKETCHSWARM_SWARM``, arena ``SKETCHSWARM_ARENA`` ("W H", metres;
        default "3.2 2.0"): what ``coordinator run --agent-cmd`` sets."""
        try:
            swarm = os.environ["SKETCHSWARM_SWARM"]
            robot = int(os.environ["SKETCHSWARM_ROBOT"])
        except (KeyError, ValueError) as e:
            raise SystemExit(
                "sketchswarm: set SKETCHSWARM_SWARM (the swarm name) and SKETCHSWARM_ROBOT "
                "(this robot's id); `coordinator run --agent-cmd CMD` sets both") from e
        arena = os.environ.get("SKETCHSWARM_ARENA", "3.2 2.0").split()
        return cls(swarm, robot, (float(arena[0]), float(arena[1])))

    # --- services, opened with exactly the Rust processes' settings ---------

    def _pubsub(self, name, payload, publishers, subscribers, nodes, history, buffer):
        return (self.node.service_builder(iox.ServiceName.new(name))
                .publish_subscribe(payload)
                .max_publishers(publishers)
                .max_subscribers(subscribers)
                .max_nodes(nodes)
                .history_size(history)
                .subscriber_max_buffer_size(buffer)
                .enable_safe_overflow(True)
                .open_or_create())

    def _event(self, name, notifiers, listeners):
        return (self.node.service_builder(iox.ServiceName.new(name))
                .event()
                .max_notifiers(notifiers)
                .max_listeners(listeners)
                .max_nodes(notifiers + listeners + 8)
                .event_id_max_value(MAX_ROBOTS + 16)
                .open_or_create())

    # --- what your law calls ------------------------------------------------

    def set_velocity(self, vx, vy):
        """This step's single-integrator velocity, m/s (arena frame): the
        package caps it at the assignment's ``max_speed``, filters it
        through the collision barrier and maps it to the unicycle, as the
        Rust runtime does. A non-finite velocity holds the robot still."""
        self._wanted = ("velocity", float(vx), float(vy))

    def set_unicycle(self, v, w):
        """This step's raw unicycle command (m/s, rad/s), sent as it is: no
        barrier; the sim clamps it to the wheel limits and refuses (and
        counts) a non-finite one."""
        self._wanted = ("unicycle", float(v), float(w))

    # --- the loop -------------------------------------------------------------

    def ticks(self):
        """Yields a :class:`Tick` every step this robot holds a place in
        the formation; between ticks it sleeps in the kernel. Ends on
        SIGTERM or SIGINT, or when the swarm's sim and coordinator are both
        gone. Whatever was last set with :meth:`set_velocity` or
        :meth:`set_unicycle` during the body is this step's command; nothing
        set means stand still."""
        waitset = (iox.WaitSetBuilder.new()
                   .signal_handling_mode(iox.SignalHandlingMode.HandleTerminationRequests)
                   .create(_SERVICE))
        tick_guard = waitset.attach_notification(self._tick)
        interval_guard = waitset.attach_interval(iox.Duration.from_secs_f64(LIVENESS_CHECK_S))
        while True:
            ids, result = waitset.wait_and_process()
            if result in (iox.WaitSetRunResult.TerminationRequest,
                          iox.WaitSetRunResult.StopRequest):
                return
            if result == iox.WaitSetRunResult.Interrupt:
                # SIGINT, or a stop and continue (SIGSTOP/SIGCONT) which
                # breaks the wait off alike: SIGINT ends the run.
                return
            ticked = any(i.has_event_from(tick_guard) for i in ids)
            if any(i.has_event_from(interval_guard) for i in ids):
                self._read_assignment()
                if self.assignment.epoch > 0:
                    self._held.send_copy(self.assignment)
                if self._orphaned():
                    return
            if not ticked:
                continue
            self._tick.try_wait()
            self._last_tick = time.monotonic()
            self._ticked = True
            tick = self._on_tick()
            if tick is None:
                continue
            self._wanted = None
            yield tick
            self._answer_law(tick)

    def close(self):
        """Drops every port and the node (also done at exit)."""
        for name in ("_sensor", "_tick", "_command", "_ready",
                     "_assignment_sub", "_held", "_motion"):
            port = getattr(self, name, None)
            if port is not None:
                port.delete()
                setattr(self, name, None)
        if getattr(self, "node", None) is not None:
            self.node = None

    # --- one step ---------------------------------------------------------

    def _on_tick(self):
        self._read_assignment()
        k = self.robot
        while True:
            s = self._sensor.receive()
            if s is None:
                break
            sample = s.payload().contents
            if sample.robot == k and sample.own.robot == k and _finite_pose(sample.own):
                self._sample = _copy(sample, Sensor)
                self._own = self._sample.own
                self._prox = self._sample.proximity
            else:
                # A sample for another robot, or a non-finite own pose.
                self.rejected_poses += 1
        own = self._own
        if own is None:
            return None
        a = self.assignment
        p = (own.x, own.y)
        self._route.advance(a, p)
        readings = [(self._prox.readings[i].dx, self._prox.readings[i].dy)
                    for i in range(min(self._prox.count, 8))]
        cap = min(a.max_speed, control.MAX_LINEAR_SPEED)
        waypoint = self._route.waypoint(a)
        if a.role in (ROLE_FORMATION, ROLE_PARK) and waypoint is not None:
            u = control.go_to(p, waypoint, control.ROUTE_GAIN, cap)
            self._send(own, *control.velocity_command(u, (own.x, own.y, own.theta), readings, a.max_speed, self.arena))
            return None
        if a.role == ROLE_PARK:
            u = control.go_to(p, (a.target[0], a.target[1]), a.gain, cap)
            self._send(own, *control.velocity_command(u, (own.x, own.y, own.theta), readings, a.max_speed, self.arena))
            return None
        if a.role != ROLE_FORMATION:
            self._send(own, 0.0, 0.0)
            return None
        moved = self._moved = self._travel(own, a, readings)
        if moved is False:
            return None
        t = Tick()
        t.robot = k
        t.step = own.step
        t.time_s = own.time_s
        t.me = (own.x, own.y, own.theta)
        t.neighbours = {}
        t.desired = {}
        t.offsets = {}
        carried = {}  # robot -> its first pose in the sample (Sensor::neighbour)
        for q in self._sample.neighbour_list():
            carried.setdefault(q.robot, q)
        for n in a.neighbour_list():
            t.desired[n.robot] = n.desired_distance
            t.offsets[n.robot] = (n.offset[0], n.offset[1])
            # A neighbour the sample does not carry (asked for only in the
            # last command, after a new assignment) is left out this step.
            q = carried.get(n.robot)
            if q is not None and _finite_pose(q):
                t.neighbours[n.robot] = (q.x, q.y, q.theta)
        t.target = (a.target[0], a.target[1])
        t.proximity = readings
        t.gain = a.gain
        t.displacement_gain = a.displacement_gain
        t.max_speed = a.max_speed
        t.epoch = a.epoch
        t.law = a.law
        t.assignment = a
        if moved is not None:
            t.target = moved.target
            t.offsets = moved.offsets
            t.me = moved.ahead(t.me)
            t.neighbours = {j: moved.ahead(q) for j, q in t.neighbours.items()}
        return t

    def _travel(self, own, a, readings):
        """The formation robot's assignment moved by the motion it holds
        (reference.py), None when there is none to follow, or False when
        the robot, waiting to set off, turned in place this step."""
        while True:
            s = self._motion.receive()
            if s is None:
                break
            why = self._reference.set(s.payload().contents)
            if why is not None:
                self.rejected_motions += 1
        moved = self._reference.apply(a, own.time_s)
        if moved is None or moved.set_off is None:
            return moved
        pose = (own.x, own.y, own.theta)
        w = turn_in_place(pose, moved.target, moved.set_off)
        if w is None:
            return moved
        self._send(own, *control.unicycle_command(0.0, w, pose, readings, self.arena))
        return False

    def _answer_law(self, tick):
        own = self._own
        wanted = self._wanted
        self._wanted = None
        if wanted is None:
            v, w = 0.0, 0.0
        elif wanted[0] == "unicycle":
            v, w = wanted[1], wanted[2]
        elif math.isfinite(wanted[1]) and math.isfinite(wanted[2]):
            u = (wanted[1], wanted[2])
            if self._moved is not None:
                u = self._moved.drive(u)
            v, w = control.velocity_command(u, (own.x, own.y, own.theta), tick.proximity,
                                            self.assignment.max_speed, self.arena)
        else:
            v, w = 0.0, 0.0
        self._send(own, v, w)

    def _send(self, own, v, w):
        c = Command()
        c.step = own.step
        c.epoch = self.assignment.epoch
        c.v = v
        c.w = w
        c.robot = self.robot
        # Asks for the poses of the assignment's neighbours, in order, in
        # the next sensor samples (as the Rust Controller::answer).
        c.set_neighbours(n.robot for n in self.assignment.neighbour_list())
        self._command.send_copy(c)
        self._ready.notify()
        self.steps += 1

    def _read_assignment(self):
        newest = None
        while True:
            s = self._assignment_sub.receive()
            if s is None:
                break
            newest = _copy(s.payload().contents, Assignment)
        if newest is None:
            return
        self._last_heard = time.monotonic()
        if newest.epoch == self.assignment.epoch:
            return
        why = newest.validate() if newest.robot == self.robot else "assignment for another robot"
        if why is not None:
            self.rejected_assignments += 1
            return
        self.assignment = newest
        self._held.send_copy(newest)

    def _orphaned(self):
        # Before the first tick, no node listing (it grows with the swarm
        # and, done by hundreds of agents waiting together, starved the
        # sim): the agent ends only if the process that started it is gone.
        if not self._ticked:
            return os.getppid() != self._parent
        now = time.monotonic()
        if (now - self._last_tick < SILENCE_S or now - self._last_heard < SILENCE_S
                or now < self._next_look):
            return False
        self._next_look = now + CHECK_EVERY_S
        wanted = (self.names.sim_node(), self.names.coordinator_node())
        bridge = self.names.bridge_node_prefix()
        for state in iox.Node.list(_SERVICE, self._cfg):
            if isinstance(state, iox.NodeState.Alive):
                details = state._0.details
                if details is None:
                    continue
                name = details.name.as_str()
                if name in wanted or name.startswith(bridge):
                    return False
        return True


def _finite_pose(p):
    return all(math.isfinite(v) for v in (p.time_s, p.x, p.y, p.theta, p.v, p.w))


def _copy(src, t):
    """A copy of a received payload (the sample's memory is the sender's
    and goes back when the sample is dropped)."""
    out = t()
    import ctypes
    ctypes.memmove(ctypes.byref(out), ctypes.byref(src), ctypes.sizeof(t))
    return out
