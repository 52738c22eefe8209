"""Stable resting poses of an object on a horizontal plane, with their probabilities.

A table context places the object in one of these poses. :func:`stable_poses` wraps
:func:`trimesh.poses.compute_stable_poses` (quasi-static: the probability of a pose is the
share of random drop orientations that settle on it), without its random perturbation so the
result is the same on every call and every worker, and caches it per object. Not a dynamic drop
simulation: bouncing and rolling are ignored.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
import trimesh

from grasplens.errors import ConfigError
from grasplens.geometry.se3 import SE3

if TYPE_CHECKING:
    from grasplens.objects.model import ObjectModel

__all__ = ["StablePose", "stable_poses"]


@dataclass(frozen=True)
class StablePose:
    """One resting pose of an object on the plane z = 0.

    index : rank by probability, 0 = most probable.
    transform : ``T_world_obj``; the object's lowest point is at z = 0 and its centre of mass
        is above the world origin (x = y = 0).
    probability : share of random orientations that settle here, in [0, 1].
    """

    index: int
    transform: SE3
    probability: float


class _Key:
    """Hashes an object by its geometry and centre of mass, carrying the mesh along."""

    def __init__(self, obj: ObjectModel) -> None:
        self.mesh = obj.mesh
        self.com = np.array(obj.com, dtype=float)
        self.value = (obj.mesh_hash, tuple(np.round(self.com, 12)))

    def __hash__(self) -> int:
        return hash(self.value)

    def __eq__(self, other: object) -> bool:
        return isinstance(other, _Key) and self.value == other.value


@functools.lru_cache(maxsize=128)
def _compute(key: _Key) -> tuple[StablePose, ...]:
    # Resting depends only on the convex hull; giving it directly skips trimesh's own hull.
    hull = key.mesh.convex_hull
    transforms, probabilities = trimesh.poses.compute_stable_poses(
        hull, center_mass=key.com, sigma=0.0, n_samples=1
    )
    order = np.argsort(-np.asarray(probabilities), kind="stable")
    poses = []
    for rank, i in enumerate(order):
        matrix = np.array(transforms[i], dtype=float)
        rotated = hull.vertices @ matrix[:3, :3].T
        com_world = matrix[:3, :3] @ key.com
        matrix[:3, 3] = (-com_world[0], -com_world[1], -rotated[:, 2].min())
        poses.append(StablePose(rank, SE3.from_matrix(matrix), float(probabilities[i])))
    return tuple(poses)


def stable_poses(obj: ObjectModel, *, max_poses: int = 8) -> tuple[StablePose, ...]:
    """The most probable resting poses of ``obj`` on the plane z = 0.

    Parameters
    ----------
    obj : the object; its mesh (object frame, metres) and centre of mass are used.
    max_poses : keep at most this many, the most probable first.

    Returns
    -------
    Poses sorted by probability, descending; ``index`` is the rank. Deterministic and cached
    per (mesh hash, centre of mass).
    """
    if int(max_poses) != max_poses or max_poses < 1:
        raise ConfigError(f"max_poses {max_poses!r} is invalid; expected an integer >= 1")
    return _compute(_Key(obj))[: int(max_poses)]
