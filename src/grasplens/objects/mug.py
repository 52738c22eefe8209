"""The built-in mug: its watertight mesh, the primitives it collides through, and its cache.

:func:`mug_mesh` builds the mug with trimesh and manifold3d (two booleans: a cup with a half
torus handle on +x); :func:`mug_parts` approximates it with MuJoCo primitives (wall boxes, a
bottom cylinder, handle capsules); :func:`mug_arrays` keeps the centred mesh in the objects'
cache, so that a run on the mug does not import trimesh once it has been built on a machine.
Not for turning a spec into an object (:func:`grasplens.objects.builtin.builtin_geometry`).
"""

from __future__ import annotations

import dataclasses
import functools
import io
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from grasplens.errors import MeshError
from grasplens.geometry.se3 import matrix_to_quat
from grasplens.objects.cache import cache_file, write_cache
from grasplens.objects.model import CollisionPart
from grasplens.objects.surface import SurfaceMesh, centre_on_bounds

if TYPE_CHECKING:
    import trimesh

__all__ = ["MUG", "MugSize", "mug_arrays", "mug_mesh", "mug_parts"]


@dataclass(frozen=True)
class MugSize:
    """Dimensions of the built-in mug, metres.

    The handle is a half torus in the xz plane on the +x side: ``handle_radius`` is the radius
    of its centre line, ``handle_tube`` the radius of its cross-section.
    """

    radius: float = 0.04
    height: float = 0.095
    wall: float = 0.005
    bottom: float = 0.006
    handle_radius: float = 0.028
    handle_tube: float = 0.006


MUG = MugSize()


def _quat_z_to(direction: np.ndarray) -> tuple[float, float, float, float]:
    """wxyz quaternion rotating +z onto ``direction`` (3,)."""
    z = np.asarray(direction, float) / np.linalg.norm(direction)
    helper = np.array([1.0, 0.0, 0.0]) if abs(z[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    x = np.cross(helper, z)
    x /= np.linalg.norm(x)
    rot = np.column_stack([x, np.cross(z, x), z])
    w, qx, qy, qz = (float(v) for v in matrix_to_quat(rot))
    return w, qx, qy, qz


def mug_mesh(size: MugSize = MUG) -> trimesh.Trimesh:
    """Watertight mug mesh (cup axis = z through the origin, z from -height/2 to +height/2)."""
    return _mug_mesh(size).copy()  # a copy: the caller may change it


@functools.lru_cache(maxsize=4)
def _mug_mesh(size: MugSize) -> trimesh.Trimesh:
    """The mug's mesh, built once per process (two booleans: about 10 ms, every run)."""
    import trimesh

    outer = trimesh.creation.cylinder(radius=size.radius, height=size.height, sections=64)
    cavity_height = size.height - size.bottom + 0.01  # pokes out of the rim: clean boolean
    cavity = trimesh.creation.cylinder(
        radius=size.radius - size.wall, height=cavity_height, sections=64
    )
    cavity.apply_translation((0.0, 0.0, -size.height / 2 + size.bottom + cavity_height / 2))
    handle = trimesh.creation.torus(
        size.handle_radius, size.handle_tube, major_sections=48, minor_sections=16
    )
    handle.apply_transform(trimesh.transformations.rotation_matrix(np.pi / 2, (1, 0, 0)))
    handle.apply_translation((size.radius, 0.0, 0.0))
    try:
        body = trimesh.boolean.union([outer, handle], engine="manifold")
        mesh = trimesh.boolean.difference([body, cavity], engine="manifold")
    except Exception as exc:  # manifold3d missing or failing: say which
        raise MeshError(
            f"cannot build a mug of {size} with manifold3d: {exc}; expected positive sizes "
            "with wall < radius"
        ) from exc
    return mesh


def mug_parts(size: MugSize = MUG, *, n_wall: int = 18, n_handle: int = 5) -> list[CollisionPart]:
    """Primitives approximating :func:`mug_mesh`: wall boxes, a bottom cylinder, handle capsules."""
    parts = []
    wall_height = size.height - size.bottom
    mid_radius = size.radius - size.wall / 2
    # Slightly wider than the polygon side so neighbouring boxes overlap and leave no gap.
    half_chord = mid_radius * np.tan(np.pi / n_wall) * 1.05
    z_wall = -size.height / 2 + size.bottom + wall_height / 2
    for angle in 2 * np.pi * np.arange(n_wall) / n_wall:
        half = np.array([np.cos(angle / 2), 0.0, 0.0, np.sin(angle / 2)])
        parts.append(
            CollisionPart(
                "box",
                (size.wall / 2, half_chord, wall_height / 2),
                (mid_radius * np.cos(angle), mid_radius * np.sin(angle), z_wall),
                tuple(half),
            )
        )
    parts.append(
        CollisionPart(
            "cylinder",
            (size.radius, size.bottom / 2),
            (0.0, 0.0, -size.height / 2 + size.bottom / 2),
        )
    )
    # The handle's outer half-circle, from the bottom joint (-90 deg) to the top one (+90 deg).
    angles = np.linspace(-np.pi / 2, np.pi / 2, n_handle + 1)
    points = np.stack(
        [
            size.radius + size.handle_radius * np.cos(angles),
            np.zeros_like(angles),
            size.handle_radius * np.sin(angles),
        ],
        axis=1,
    )
    for a, b in zip(points[:-1], points[1:], strict=True):
        parts.append(
            CollisionPart(
                "capsule",
                (size.handle_tube, float(np.linalg.norm(b - a)) / 2),
                tuple((a + b) / 2),
                _quat_z_to(b - a),
            )
        )
    return parts


# Bumped when what the mug's cache file holds, or how it is made, changes.
_MUG_CACHE_FORMAT = 1


def _mug_cache_key(size: MugSize) -> dict[str, object]:
    from importlib.metadata import version

    # The libraries that build it: another version may mesh it differently.
    libraries = {name: version(name) for name in ("trimesh", "manifold3d")}
    return {"format": _MUG_CACHE_FORMAT, "size": dataclasses.asdict(size), **libraries}


@functools.lru_cache(maxsize=4)
def mug_arrays(size: MugSize = MUG) -> dict[str, np.ndarray]:
    """The centred mug's vertices, faces and hull vertices, and the shift that centred it:
    from the objects' cache, else built by trimesh and stored there (np.savez keeps every bit).

    Centred as every built-in is: its bounding box's centre at the origin. ``vertices`` (V, 3)
    float, ``faces`` (F, 3) int, ``hull`` (H, 3) float (metres, object frame), ``shift`` (3,)
    float (metres, added to :func:`mug_mesh`'s vertices and to :func:`mug_parts`' positions).
    The arrays are shared: do not change them.
    """
    file = cache_file("mug", _mug_cache_key(size), ".npz")
    names = ("vertices", "faces", "hull", "shift")
    try:
        with np.load(file) as stored:
            return {name: stored[name] for name in names}
    except (OSError, ValueError, KeyError):  # missing or damaged: build it again
        pass
    mesh = mug_mesh(size)
    shift = centre_on_bounds(mesh)
    surface = SurfaceMesh.of(mesh)
    arrays = {"vertices": surface.vertices, "faces": surface.faces,
              "hull": surface.hull_vertices, "shift": shift}  # fmt: skip
    buffer = io.BytesIO()
    np.savez(buffer, vertices=arrays["vertices"], faces=arrays["faces"], hull=arrays["hull"],
             shift=shift)  # fmt: skip
    try:
        write_cache(file, lambda handle: handle.write(buffer.getvalue()))
    except OSError:  # a read-only cache folder only costs the next run the booleans
        pass
    return arrays
