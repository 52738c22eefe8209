"""Top-down grasp hypotheses for flat objects on a table (seed 000, III).

The soft hand of seed 000 is lowered onto a planar shape lying on a table, its approach axis
straight down, and closed there. :class:`TopDownSampler` draws such poses: the TCP above the
centre of the object's footprint shifted by a uniform offset in world x and y, turned by a
uniform yaw about the vertical, at a height given as a fraction of the object's thickness (the
fingertips at mid-thickness by default). Draws come from each hypothesis's own Philox block
(stream ``STREAM_TOP_DOWN``), so a pose is reproducible from (seed, id) alone. Not for objects in
free float or for poses with tilt (see :class:`grasplens.sim.sampler.SurfaceSampler`).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from grasplens.errors import ConfigError
from grasplens.geometry.se3 import SE3, quat_canonical, quat_multiply, rotate
from grasplens.sim.sampler import Hypotheses, hypothesis_uniforms

if TYPE_CHECKING:
    import trimesh

    from grasplens.objects.surface import SurfaceMesh

__all__ = ["STREAM_TOP_DOWN", "TopDownSampler"]

#: Counter word of the top-down draws (0 and 1 are the surface and neighbourhood samplers').
STREAM_TOP_DOWN = 2


@dataclass(frozen=True)
class TopDownSampler:
    """TCP poses straight down onto an object resting in ``pose_world_obj``.

    offset_range : (low, high), metres: the TCP's shift from the footprint centre, drawn
        independently along world x and y.
    yaw_range : (low, high), radians: rotation of the hand about the vertical.
    height_fraction : where the TCP (for the soft hand: the open fingertips) sits between the
        object's lowest (0) and highest (1) point in the world, 0.5 = mid-thickness.
    pose_world_obj : T_world_obj of the object as the scene places it; it MUST be the context's
        pose (``scene.pose_world_obj``, e.g. ``stable_poses(obj)[k].transform`` for ``table:k``
        or ``bin:k``), because the sampler sees only the mesh and returns poses in the object
        frame. None means the object frame is the world frame.

    The footprint centre is the mesh's centre of mass projected on the table: for a plate of
    uniform thickness it is the centroid of the footprint polygon. ``surface`` is where the
    vertical through the TCP first meets the object from above (the top face); where it misses
    the object (an offset beside a star's point) it is the surface point nearest to the TCP.
    ``offset`` is 0.
    """

    offset_range: tuple[float, float] = (-0.03, 0.03)
    yaw_range: tuple[float, float] = (0.0, 2 * np.pi)
    height_fraction: float = 0.3
    pose_world_obj: SE3 | None = None

    def __post_init__(self) -> None:
        for field_name in ("offset_range", "yaw_range"):
            low, high = getattr(self, field_name)
            if not (np.isfinite(low) and np.isfinite(high) and low <= high):
                raise ConfigError(
                    f"top-down sampler {field_name}=({low!r}, {high!r}); expected finite "
                    "(low, high) with low <= high"
                )
        if not (np.isfinite(self.height_fraction) and 0 <= self.height_fraction <= 1):
            raise ConfigError(
                f"top-down sampler height_fraction={self.height_fraction!r}; expected 0 to 1"
            )

    def sample(self, mesh: SurfaceMesh | trimesh.Trimesh, seed: int, ids: np.ndarray) -> Hypotheses:
        """Hypotheses for ``ids`` on ``mesh`` (object frame); poses in the object frame.

        ids : (n,) int. Three draws per hypothesis, in order: x offset, y offset, yaw.
        """
        from grasplens.objects.surface import as_trimesh

        mesh = as_trimesh(mesh)  # its centre of mass, rays and nearest points are trimesh's
        ids = np.asarray(ids, dtype=np.int64).reshape(-1)
        pose = self.pose_world_obj or SE3()
        rot, shift = pose.rotation, pose.translation
        verts_world = mesh.vertices @ rot.T + shift
        bottom, top = verts_world[:, 2].min(), verts_world[:, 2].max()
        centre = rot @ np.asarray(mesh.center_mass) + shift

        u = hypothesis_uniforms(seed, ids, 3, STREAM_TOP_DOWN)
        low, high = self.offset_range
        xy = centre[:2] + low + (high - low) * u[:, :2]
        yaw = self.yaw_range[0] + (self.yaw_range[1] - self.yaw_range[0]) * u[:, 2]
        z = bottom + self.height_fraction * (top - bottom)
        pos_world = np.column_stack([xy, np.full(len(ids), z)])
        # Rz(yaw) · Rx(pi): the TCP's +z (approach) points down, its x axis at angle yaw.
        quat_world = np.column_stack(
            [np.zeros(len(ids)), np.cos(yaw / 2), np.sin(yaw / 2), np.zeros(len(ids))]
        )
        inverse = pose.inverse()
        pos = rotate(rot.T, pos_world - shift)  # row by row: independent of the batch
        quat = quat_canonical(quat_multiply(np.array(inverse.quat), quat_world))
        surface = rotate(rot.T, _surface_below(mesh, verts_world, pos_world, top) - shift)
        return Hypotheses(ids=ids, pos=pos, quat=quat, surface=surface, offset=np.zeros(len(ids)))


def _surface_below(
    mesh: trimesh.Trimesh, verts_world: np.ndarray, points_world: np.ndarray, top: float
) -> np.ndarray:
    """First hit of a downward ray above each point, or the nearest surface point (world, m).

    verts_world : (v, 3) mesh vertices in the world. points_world : (n, 3). Returns (n, 3).
    """
    import trimesh

    world_mesh = trimesh.Trimesh(verts_world, mesh.faces, process=False)
    origins = points_world.copy()
    origins[:, 2] = top + 0.01
    directions = np.tile([0.0, 0.0, -1.0], (len(origins), 1))
    out, _, _ = trimesh.proximity.closest_point(world_mesh, points_world)
    locations, rays, _ = world_mesh.ray.intersects_location(origins, directions)
    for k in range(len(origins)):
        hits = locations[rays == k]
        if len(hits):
            out[k] = hits[np.argmax(hits[:, 2])]
    return out
