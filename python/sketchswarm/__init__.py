"""sketchswarm: join a sketchswarm swarm as one robot's process, in Python.

See docs/python.md (and examples/python/) for the API, docs/protocol.md
for the bytes on the wire.
"""

from .agent import Agent, Tick
from . import control, payloads

__all__ = ["Agent", "Tick", "control", "payloads"]
__version__ = "0.1.0"
