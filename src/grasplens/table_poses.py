"""The two table poses of seed 001's protocol: which stable pose is ``side`` and which ``upright``.

The paper shows them in Fig. 6 but gives no rule, so :func:`choose_poses` applies this one: among
the stable poses a ``table:K`` context can name (the 8 most probable), **upright** is the most
probable pose whose object +z axis is within :data:`AXIS_TOLERANCE` degrees of world +z (the
object stands on its base: the cereal box on its small end, the can on its bottom, the cup on
its foot), and **side** is the most probable pose whose object z axis is within
:data:`AXIS_TOLERANCE` degrees of horizontal (lying on its side: the box on its largest face,
the can on its curved side, the cup on its wall). This needs meshes whose +z is the object's
up, as for the built-ins (cylinder and mug stand along +z) and the YCB models. When no pose is
within the tolerance (a sphere), the pose nearest to it is taken and marked ``nearest``; when
both labels choose the same pose, both are that one context (:mod:`grasplens.reproduce` notes
it). Not for computing stable poses (:func:`grasplens.objects.stable_poses`) or running the
reproduction.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

__all__ = ["AXIS_TOLERANCE", "PoseChoice", "choose_poses"]

#: Degrees: how far the object's z axis may be from vertical (upright) or horizontal (side).
AXIS_TOLERANCE = 30.0


@dataclass(frozen=True)
class PoseChoice:
    """The stable pose chosen for one of the paper's table contexts.

    object : the paper's object name.
    label : ``side`` or ``upright``.
    index : the stable pose's rank (0 = most probable): the context is ``table:<index>``.
    probability : its share of random drops, 0-1.
    z_angle : degrees between the object's +z axis and world +z in this pose.
    down : (3,) float, object frame: the object direction that points down onto the table.
    nearest : no pose was within :data:`AXIS_TOLERANCE`; this is the closest.
    """

    object: str
    label: str
    index: int
    probability: float
    z_angle: float
    down: tuple[float, float, float]
    nearest: bool = False

    @property
    def context(self) -> str:
        return f"table:{self.index}"

    def describe(self) -> str:
        down = ", ".join(f"{v:+.2f}" for v in self.down)
        rule = " (nearest: none within the tolerance)" if self.nearest else ""
        return (
            f"{self.object} {self.label}: {self.context}, probability {self.probability:.3f}, "
            f"object z {self.z_angle:.0f} deg from up, object ({down}) down{rule}"
        )

    def to_dict(self) -> dict[str, Any]:
        return {
            "object": self.object,
            "label": self.label,
            "context": self.context,
            "index": self.index,
            "probability": self.probability,
            "z_angle_deg": self.z_angle,
            "down_object_frame": list(self.down),
            "nearest": self.nearest,
        }


def choose_poses(model: Any, name: str) -> tuple[PoseChoice, PoseChoice]:
    """(side, upright) of ``model`` (an ObjectModel) by the rule in the module docstring.

    name : the paper's object name the choices are labelled with.
    """
    from grasplens.objects import stable_poses

    poses = stable_poses(model)  # the ones table:K can name
    cosines = np.array([p.transform.rotation[2, 2] for p in poses])  # object z . world z
    limit = math.cos(math.radians(AXIS_TOLERANCE))
    # Upright: +z up; side: z horizontal (|cos| small). Scores: larger is better.
    scores = {"upright": cosines, "side": -np.abs(cosines)}
    within = {
        "upright": cosines >= limit,
        "side": np.abs(cosines) <= math.sin(math.radians(AXIS_TOLERANCE)),
    }
    chosen = []
    for label in ("side", "upright"):
        ok = np.flatnonzero(within[label])
        nearest = not len(ok)
        if nearest:  # the best score; ties go to the more probable (lower index)
            best = scores[label].max()
            ok = np.flatnonzero(scores[label] >= best - 1e-9)
        i = int(ok[0])  # poses are sorted by probability
        rotation = poses[i].transform.rotation
        down = rotation.T @ np.array([0.0, 0.0, -1.0])
        chosen.append(
            PoseChoice(
                object=name,
                label=label,
                index=poses[i].index,
                probability=float(poses[i].probability),
                z_angle=float(np.degrees(np.arccos(np.clip(cosines[i], -1.0, 1.0)))),
                down=(float(down[0]), float(down[1]), float(down[2])),
                nearest=nearest,
            )
        )
    return chosen[0], chosen[1]
