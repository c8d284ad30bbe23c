"""The guarded law (the coordinator's default `--law guarded`), one robot,
in Python: the paper's distance term plus a pull towards the placed shape
(each neighbour's offset q_i - q_j, and the robot's own target), which is
what keeps the formed shape from being a mirror image. Same equations as
agent/src/law.rs `guarded_velocity`.
"""

from sketchswarm import Agent

agent = Agent.from_env()
for tick in agent.ticks():
    x, y, _ = tick.me
    if tick.desired and not tick.neighbours:
        agent.set_velocity(0.0, 0.0)  # hears none of its neighbours: hold still
        continue
    k, kd = tick.gain, tick.displacement_gain
    vx, vy = kd * (tick.target[0] - x), kd * (tick.target[1] - y)
    for j, (xj, yj, _) in tick.neighbours.items():
        dx, dy = x - xj, y - yj
        err = dx * dx + dy * dy - tick.desired[j] ** 2
        ox, oy = tick.offsets[j]
        vx += -k * err * dx - kd * (dx - ox)
        vy += -k * err * dy - kd * (dy - oy)
    agent.set_velocity(vx, vy)
