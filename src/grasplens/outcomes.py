"""The outcomes of a grasp trial (RobWork's taxonomy, trimmed), shared by simulation and storage.

- ``success``: the fingers squeezed the object after closing (a grip, see
  :mod:`grasplens.sim.grip`), and it is still between them after the lift and moved with them.
- ``caged``: held through the lift like a success, but without a grip after closing: hooked,
  wedged or enclosed. Seed 001 does not count it; count ``HELD_OUTCOMES`` to include it.
- ``failure_missed``: no finger touches the object after closing (never held).
- ``failure_dropped``: held, then lost during the lift or hold.
- ``collision``: the open gripper overlaps the environment (e.g. the table); not simulated.
- ``object_collision``: the open gripper overlaps the object; not simulated, left out of analyses.
- ``sim_failure``: MuJoCo warning, NaN or divergence; recorded with its reason, never raised.
"""

from __future__ import annotations

__all__ = ["COLLISION_OUTCOMES", "HELD_OUTCOMES", "OUTCOMES"]

OUTCOMES: tuple[str, ...] = (
    "success",
    "caged",
    "failure_missed",
    "failure_dropped",
    "collision",
    "object_collision",
    "sim_failure",
)

#: Hypotheses that were not simulated because the open gripper overlapped something.
COLLISION_OUTCOMES: tuple[str, ...] = ("collision", "object_collision")

#: The object was still held after the lift: gripped (``success``) or not (``caged``).
HELD_OUTCOMES: tuple[str, ...] = ("success", "caged")
