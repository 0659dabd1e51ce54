"""Simulators of the seeds' test benches (parameters: docs/simulators.md).

- ``homodiff.sim.craft``: the CRAFT cable-driven parallel robot ([S], [M] §2).
- ``homodiff.sim.pneumatic``: the electro-pneumatic actuator ([P] §V, eq. 14).
"""

from . import craft, pneumatic  # noqa: F401

__all__ = ["craft", "pneumatic"]
