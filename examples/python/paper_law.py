"""The paper's distance-based formation law, one robot, in Python.

    dp_i/dt = -k * sum_j (|p_i - p_j|^2 - d_ij^2) (p_i - p_j)

over the robot's graph neighbours j (Karam, Kuo, Egerstedt). Run it for
every robot of a swarm with

    coordinator run --sketch examples/sketches/letter_a.png --robots 7 \
        --law paper --agent-cmd "$PWD/.venv/bin/python examples/python/paper_law.py"
"""

from sketchswarm import Agent

agent = Agent.from_env()  # robot id and swarm name from the environment
for tick in agent.ticks():  # once a step; ends when the run ends
    x, y, _ = tick.me
    vx = vy = 0.0
    for j, (xj, yj, _) in tick.neighbours.items():
        dx, dy = x - xj, y - yj
        err = dx * dx + dy * dy - tick.desired[j] ** 2
        vx -= tick.gain * err * dx
        vy -= tick.gain * err * dy
    agent.set_velocity(vx, vy)  # the barrier and the unicycle map are applied for you
