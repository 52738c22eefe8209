"""The outcomes of a grasp trial (RobWork's taxonomy, trimmed), shared by simulation and storage.

- ``success``: the object is still between the fingers after the lift and moved with them.
- ``failure_missed``: no finger touches the object after closing (never held).
- ``failure_dropped``: held, then lost during the lift or hold.
- ``collision``: the open gripper overlaps the environment (e.g. the table); not simulated.
- ``object_collision``: the open gripper overlaps the object; not simulated, left out of analyses.
- ``sim_failure``: MuJoCo warning, NaN or divergence; recorded with its reason, never raised.
"""

from __future__ import annotations

__all__ = ["COLLISION_OUTCOMES", "OUTCOMES"]

OUTCOMES: tuple[str, ...] = (
    "success",
    "failure_missed",
    "failure_dropped",
    "collision",
    "object_collision",
    "sim_failure",
)

#: Hypotheses that were not simulated because the open gripper overlapped something.
COLLISION_OUTCOMES: tuple[str, ...] = ("collision", "object_collision")
