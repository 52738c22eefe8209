"""Grasp hypotheses around an object surface (seed 001, eq. 2).

A hypothesis is a TCP pose in the object frame, T = (p - R·[0,0,1]ᵀ·d, R) with p a surface point
(area-weighted), R uniform on SO(3) and d ~ U[-0.04, 0.04] m. Each hypothesis has an integer id
and is drawn from its own block of the seed's counter-based (Philox) stream, so it is
reproducible from (seed, id) alone, on any worker, in any order. Other samplers implement the
same ``sample`` call.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import trimesh

from grasplens.geometry.se3 import quat_to_matrix, quaternions_from_uniforms

__all__ = ["Hypotheses", "SurfaceSampler", "hypothesis_rng", "hypothesis_uniforms"]


def _stream_state(seed: int, hypothesis_id: int) -> dict:
    """Philox state whose counter starts at the hypothesis's own block of the seed's stream."""
    if not 0 <= int(hypothesis_id) < 2**64:
        raise ValueError(f"hypothesis id {hypothesis_id} outside 0 .. 2**64 - 1")
    return {
        "bit_generator": "Philox",
        "state": {
            "counter": np.array([0, 0, int(hypothesis_id), 0], dtype=np.uint64),
            "key": np.array([int(seed) % 2**64, int(seed) // 2**64 % 2**64], dtype=np.uint64),
        },
        "buffer": np.zeros(4, dtype=np.uint64),
        "buffer_pos": 4,
        "has_uint32": 0,
        "uinteger": 0,
    }


def hypothesis_rng(seed: int, hypothesis_id: int) -> np.random.Generator:
    """The generator of one hypothesis: the user seed's Philox stream, at the id's own block.

    Philox is counter-based: the seed is its key and the id picks a block of 2**128 draws of
    the counter, so hypothesis streams never overlap and any id is reached in O(1).
    """
    bitgen = np.random.Philox(key=int(seed) % 2**64)
    bitgen.state = _stream_state(seed, hypothesis_id)
    return np.random.Generator(bitgen)


def hypothesis_uniforms(seed: int, ids: np.ndarray, n: int) -> np.ndarray:
    """The first ``n`` U[0, 1) draws of each hypothesis's stream. Returns (len(ids), n).

    Equal to ``hypothesis_rng(seed, i).random(n)`` for every id i, but one generator serves
    the whole batch (only its counter moves), which is several times faster.
    """
    bitgen = np.random.Philox(key=int(seed) % 2**64)
    generator = np.random.Generator(bitgen)
    out = np.empty((len(ids), n))
    for k, hid in enumerate(ids):
        bitgen.state = _stream_state(seed, int(hid))
        out[k] = generator.random(n)
    return out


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
        # Seven uniforms per hypothesis from its own stream; the maths below is vectorised.
        uniforms = hypothesis_uniforms(seed, ids, 7)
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
