"""Grasp hypotheses around an object surface (seed 001, eq. 2).

A hypothesis is a TCP pose in the object frame, T = (p - R·[0,0,1]ᵀ·d, R) with p a surface point
(area-weighted), R uniform on SO(3) and d ~ U[-0.04, 0.04] m. Each hypothesis has an integer id
and is drawn from its own generator seeded by (seed, id), so it is reproducible from those two
numbers alone, on any worker, in any order. Other samplers implement the same ``sample`` call.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import trimesh

from grasplens.geometry.se3 import quat_to_matrix, quaternions_from_uniforms

__all__ = ["Hypotheses", "SurfaceSampler", "hypothesis_rng"]


def hypothesis_rng(seed: int, hypothesis_id: int) -> np.random.Generator:
    """The generator of one hypothesis: a child of the user seed, keyed by the id."""
    return np.random.default_rng(np.random.SeedSequence([int(seed), int(hypothesis_id)]))


@dataclass(frozen=True, eq=False)
class Hypotheses:
    """A batch of grasp hypotheses, all arrays in the object frame.

    ids : (n,) int64. pos : (n, 3) float, m, TCP position. quat : (n, 4) float, wxyz, TCP
    orientation. surface : (n, 3) float, m, the sampled surface point p. offset : (n,) float, m, d.
    """

    ids: np.ndarray
    pos: np.ndarray
    quat: np.ndarray
    surface: np.ndarray
    offset: np.ndarray

    def __len__(self) -> int:
        return len(self.ids)


@dataclass(frozen=True)
class SurfaceSampler:
    """Eq. 2 of seed 001: surface point, uniform rotation, offset along the approach axis."""

    offset_range: tuple[float, float] = (-0.04, 0.04)

    def sample(self, mesh: trimesh.Trimesh, seed: int, ids: np.ndarray) -> Hypotheses:
        """Hypotheses for ``ids`` on ``mesh`` (object frame).

        ids : (n,) int. The draws of hypothesis i come from ``hypothesis_rng(seed, i)`` in a
        fixed order (face, barycentric pair, rotation (3), offset), so a batch never shifts them.
        """
        ids = np.asarray(ids, dtype=np.int64).reshape(-1)
        # Seven uniforms per hypothesis from its own generator; the maths below is vectorised.
        draws = [hypothesis_rng(seed, int(hid)).random(7) for hid in ids]
        uniforms = np.array(draws).reshape(-1, 7)
        quat = quaternions_from_uniforms(uniforms[:, 3:6])
        low, high = self.offset_range
        offset = low + (high - low) * uniforms[:, 6]
        cum_area = np.cumsum(mesh.area_faces)
        faces = np.searchsorted(cum_area, uniforms[:, 0] * cum_area[-1], side="right")
        faces = np.minimum(faces, len(cum_area) - 1)
        # Uniform point in a triangle: fold the unit square onto it.
        u, v = uniforms[:, 1], uniforms[:, 2]
        fold = u + v > 1
        u, v = np.where(fold, 1 - u, u), np.where(fold, 1 - v, v)
        tri = mesh.triangles[faces]
        surface = (
            tri[:, 0] + u[:, None] * (tri[:, 1] - tri[:, 0]) + v[:, None] * (tri[:, 2] - tri[:, 0])
        )
        approach = quat_to_matrix(quat)[:, :, 2]
        pos = surface - approach * offset[:, None]
        return Hypotheses(ids=ids, pos=pos, quat=quat, surface=surface, offset=offset)
