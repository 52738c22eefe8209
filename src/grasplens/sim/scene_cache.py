"""The typed cache that each compiled :class:`~grasplens.sim.scene.Scene` carries for its trials.

What every trial of one scene would otherwise work out again (views into its ``MjData``, each
preshape's start configuration, trial plan and overlap pre-filter) is made at first use by the
module that needs it (:mod:`grasplens.sim.trial`, :mod:`grasplens.sim.batch`) and kept here
under a name and a type. Everything in it is a function of the scene alone, so a cache never
changes a result. Not for state that changes between trials. The records are defined here, not
beside the code that fills them, so that the scene can hold them without importing that code.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Protocol

import mujoco
import numpy as np

__all__ = ["OverlapTest", "SceneCache", "TrialPlan", "TrialViews"]


@dataclass(frozen=True)
class TrialPlan:
    """What every trial of one (scene, preshape) does the same way, worked out once."""

    close_ctrl: np.ndarray  # (a,) ctrl of the gripper's actuators while closing
    opening_cmd: float  # finger opening the closing target asks for, m
    max_close: int  # steps
    min_close: int  # steps before fingers may count as stopped
    lift_speeds: np.ndarray  # (chunks,) lift actuator ctrl of each chunk of the lift, m/s
    hold_steps: int
    grip_squeeze: float  # N, the squeeze a hold after closing needs to count as a grip
    shake_speeds: np.ndarray = field(default_factory=lambda: np.zeros(0))  # (chunks,) m/s


@dataclass(frozen=True, eq=False)
class TrialViews:
    """What a trial reads or writes every few steps, fetched once per scene.

    Each attribute access on MjData or MjModel builds a new array wrapper; these arrays are
    views into buffers MuJoCo never moves while the scene lives. Contacts and constraint
    forces live in MjData's arena, whose size changes every step: they are read afresh.
    """

    data: mujoco.MjData  # the MjData these views belong to
    qpos: np.ndarray  # (nq,)
    qvel: np.ndarray  # (nv,)
    ctrl: np.ndarray  # (nu,)
    warnings: np.ndarray  # (mjNWARNING,) MuJoCo's warning counts
    speed: np.ndarray  # (nv,) scratch: |qvel| at the last check
    object_qpos: np.ndarray  # (7,) the object's free joint: position m, quaternion wxyz
    tcp_pos: np.ndarray  # (3,) m, world frame
    tcp_rot_t: np.ndarray  # (3, 3) world -> TCP frame
    tcp_body_pos: np.ndarray  # (3,) m, the TCP body's position in its parent (model)
    tcp_body_quat: np.ndarray  # (4,) wxyz, likewise
    pair_sign: np.ndarray  # (ngeom, ngeom) +1/-1 finger-object contact by geom order, else 0
    pair_finger: np.ndarray  # (ngeom, ngeom) int16 finger of a finger-object pair, else -1


class OverlapTest(Protocol):
    """What a batch asks of its pre-filter (:class:`grasplens.sim.prefilter.OverlapFilter`)."""

    def sure_object_overlap(
        self, pos_world_tcp: np.ndarray, quat_world_tcp: np.ndarray
    ) -> np.ndarray:
        """(B, 3) m and (B, 4) wxyz world TCP poses -> (B,) bool, True where surely colliding."""
        ...

    def sure_environment_collision(
        self, pos_world_tcp: np.ndarray, quat_world_tcp: np.ndarray
    ) -> np.ndarray:
        """(B, 3) m and (B, 4) wxyz world TCP poses -> (B,) bool, True where surely colliding
        with the context's elements only (never where :meth:`sure_object_overlap` is True)."""
        ...


@dataclass(eq=False)
class SceneCache:
    """What the trials of one scene make once and share (see the module docstring).

    views : the trial's views into the scene's arrays; made again when the scene's ``MjData``
        is replaced.
    qpos0 : per preshape, the read-only (nq,) qpos a trial starts from
        (:func:`grasplens.sim.protocol.initial_qpos`).
    plans : per preshape, the closing and lifting every trial does the same way.
    overlap_filters : per preshape, the vectorised overlap pre-filter of a batch.
    """

    views: TrialViews | None = None
    qpos0: dict[str, np.ndarray] = field(default_factory=dict)
    plans: dict[str, TrialPlan] = field(default_factory=dict)
    overlap_filters: dict[str, OverlapTest] = field(default_factory=dict)
