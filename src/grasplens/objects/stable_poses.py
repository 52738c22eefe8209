"""Stable resting poses of an object on a horizontal plane, with their probabilities.

A table context places the object in one of these poses. :func:`stable_poses` wraps
:func:`trimesh.poses.compute_stable_poses` (quasi-static: the probability of a pose is the
share of random drop orientations that settle on it), without its random perturbation so the
result is the same on every call and every worker, and caches it per object. Not a dynamic drop
simulation: bouncing and rolling are ignored. The poses are also kept on disk, beside the convex
decompositions (:func:`grasplens.objects.cache.cache_directory`), keyed by the mesh hash,
the centre of mass and trimesh's version, so a new process does not compute them again (nor
import trimesh: the version is read from the package's metadata).
"""

from __future__ import annotations

import functools
import json
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from grasplens.errors import ConfigError
from grasplens.geometry.se3 import SE3
from grasplens.objects.cache import cache_file, write_cache

if TYPE_CHECKING:
    from grasplens.objects.model import ObjectModel
    from grasplens.objects.surface import SurfaceMesh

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
    """Hashes an object by its geometry and centre of mass, carrying the surface along."""

    def __init__(self, obj: ObjectModel) -> None:
        self.surface: SurfaceMesh = obj.surface
        self.com = np.array(obj.com, dtype=float)
        self.value = (obj.mesh_hash, tuple(np.round(self.com, 12)))

    def __hash__(self) -> int:
        return hash(self.value)

    def __eq__(self, other: object) -> bool:
        return isinstance(other, _Key) and self.value == other.value


# Bumped when what is cached, or how it is computed, changes.
_CACHE_FORMAT = 3
# Probabilities that agree to this many decimals are a tie (the faces of a symmetric object
# differ by rounding only); ties are ordered by the direction that points down.
_TIE_DECIMALS = 9


def _cache_file(key: _Key) -> Path:
    from importlib.metadata import version

    payload = {
        "format": _CACHE_FORMAT,
        "key": [key.value[0], list(key.value[1])],
        "trimesh": version("trimesh"),  # trimesh.__version__, without importing trimesh
    }
    return cache_file("stable-poses", payload, ".json")


def _read_cache(file: Path) -> tuple[StablePose, ...] | None:
    try:
        entries = json.loads(file.read_text())
        return tuple(
            StablePose(i, SE3(tuple(e["pos"]), tuple(e["quat"])), e["probability"])
            for i, e in enumerate(entries)
        )
    except (OSError, ValueError, KeyError, TypeError):  # missing or damaged: recompute
        return None


def _write_cache(file: Path, poses: tuple[StablePose, ...]) -> None:
    # JSON floats round-trip exactly and SE3 keeps a unit quaternion's bits, so a cached pose
    # is the computed one, bit for bit.
    entries = [
        {"pos": list(p.transform.pos), "quat": list(p.transform.quat), "probability": p.probability}
        for p in poses
    ]
    data = json.dumps(entries).encode()
    try:
        write_cache(file, lambda handle: handle.write(data))
    except OSError:  # a read-only cache folder only costs the next run the computation
        pass


@functools.lru_cache(maxsize=128)
def _compute(key: _Key) -> tuple[StablePose, ...]:
    """Ranked stable poses: from this process's memory, the disk cache, or trimesh."""
    file = _cache_file(key)
    cached = _read_cache(file)
    if cached is not None:
        return cached
    poses = _from_trimesh(key)
    _write_cache(file, poses)
    return poses


def _from_trimesh(key: _Key) -> tuple[StablePose, ...]:
    import trimesh

    # Resting depends only on the convex hull; giving it directly skips trimesh's own hull. It
    # is taken about the centre of mass, and ties are broken by the face that points down, so
    # the poses do not depend on where the mesh lies in its file (a cube's six equal faces
    # came out in a different order once the cube was moved).
    hull = key.surface.trimesh.convex_hull
    centred = trimesh.Trimesh(hull.vertices - key.com, hull.faces, process=False)
    transforms, probabilities = trimesh.poses.compute_stable_poses(
        centred, center_mass=np.zeros(3), sigma=0.0, n_samples=1
    )
    rotations = [np.array(t, dtype=float)[:3, :3] for t in transforms]
    # Rounded, so that tied poses carry one probability and the ranking is exactly descending.
    rounded = [round(float(p), _TIE_DECIMALS) for p in probabilities]
    # The object-frame direction that points down in each pose: -(third row of R).
    downs = [np.round(-r[2], _TIE_DECIMALS) + 0.0 for r in rotations]
    order = sorted(range(len(rotations)), key=lambda i: (-rounded[i], *downs[i].tolist()))
    poses = []
    for rank, i in enumerate(order):
        matrix = np.eye(4)
        matrix[:3, :3] = rotations[i]
        rotated = hull.vertices @ matrix[:3, :3].T
        com_world = matrix[:3, :3] @ key.com
        matrix[:3, 3] = (-com_world[0], -com_world[1], -rotated[:, 2].min())
        poses.append(StablePose(rank, SE3.from_matrix(matrix), rounded[i]))
    return tuple(poses)


def stable_poses(obj: ObjectModel, *, max_poses: int = 8) -> tuple[StablePose, ...]:
    """The most probable resting poses of ``obj`` on the plane z = 0.

    Parameters
    ----------
    obj : the object; its mesh (object frame, metres) and centre of mass are used.
    max_poses : keep at most this many, the most probable first.

    Returns
    -------
    Poses sorted by probability (rounded to 9 decimals), descending; ``index`` is the rank.
    Equal probabilities (symmetric faces) are ordered by the object-frame direction that points
    down, so the ranking does not depend on where the mesh lies in its file. Deterministic and
    cached per (mesh hash, centre of mass), in memory and on disk.
    """
    if int(max_poses) != max_poses or max_poses < 1:
        raise ConfigError(f"max_poses {max_poses!r} is invalid; expected an integer >= 1")
    return _compute(_Key(obj))[: int(max_poses)]
