"""Grasp hypotheses around an object surface (seed 001, eq. 2).

A hypothesis is a TCP pose in the object frame, T = (p - R·[0,0,1]ᵀ·d, R) with p a surface point
(area-weighted), R uniform on SO(3) and d ~ U[-0.04, 0.04] m. Each hypothesis has an integer id
and is drawn from its own block of the seed's counter-based (Philox) stream, so it is
reproducible from (seed, id) alone, on any worker, in any order. Other samplers implement the
same ``sample`` call.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Protocol

import numpy as np
from numpy.typing import ArrayLike

from grasplens.geometry.se3 import quat_canonical, quat_to_matrix, quaternions_from_uniforms

if TYPE_CHECKING:
    import trimesh
    from numpy.random._philox import _PhiloxState  # the TypedDict of Philox.state (stubs only)

    from grasplens.objects.surface import SurfaceMesh

__all__ = [
    "SAMPLER_VERSION",
    "Hypotheses",
    "NeighbourhoodSampler",
    "Sampler",
    "SurfaceSampler",
    "hypothesis_rng",
    "hypothesis_uniforms",
]


#: Bumped whenever the same (seed, id) would give a different pose or place it differently;
#: stored in run.json, so a database is never resumed with hypotheses drawn another way.
#: 3: poses are moved into the world row by row (the same bits alone or in a batch).
SAMPLER_VERSION = 3

#: Counter words that keep independent uses of one seed apart.
STREAM_HYPOTHESES, STREAM_NEIGHBOURHOOD = 0, 1


def _stream_state(seed: int, hypothesis_id: int, stream: int = STREAM_HYPOTHESES) -> _PhiloxState:
    """Philox state whose counter starts at the hypothesis's own block of the seed's stream."""
    if not 0 <= int(hypothesis_id) < 2**64:
        raise ValueError(f"hypothesis id {hypothesis_id} outside 0 .. 2**64 - 1")
    return {
        "bit_generator": "Philox",
        "state": {
            "counter": np.array([0, 0, int(hypothesis_id), stream], dtype=np.uint64),
            "key": np.array([int(seed) % 2**64, int(seed) // 2**64 % 2**64], dtype=np.uint64),
        },
        "buffer": np.zeros(4, dtype=np.uint64),
        "buffer_pos": 4,
        "has_uint32": 0,
        "uinteger": 0,
    }


def hypothesis_rng(
    seed: int, hypothesis_id: int, stream: int = STREAM_HYPOTHESES
) -> np.random.Generator:
    """The generator of one hypothesis: the user seed's Philox stream, at the id's own block.

    Philox is counter-based: the seed is its key and the id picks a block of 2**128 draws of
    the counter, so hypothesis streams never overlap and any id is reached in O(1).
    """
    bitgen = np.random.Philox(key=int(seed) % 2**64)
    bitgen.state = _stream_state(seed, hypothesis_id, stream)
    return np.random.Generator(bitgen)


def hypothesis_uniforms(
    seed: int, ids: np.ndarray, n: int, stream: int = STREAM_HYPOTHESES
) -> np.ndarray:
    """The first ``n`` U[0, 1) draws of each hypothesis's stream. Returns (len(ids), n).

    Equal, bit for bit, to ``hypothesis_rng(seed, i).random(n)`` for every id i: the Philox
    blocks of all ids are computed at once in numpy, the way NumPy's generator computes them one
    by one (a test compares the two).
    """
    id_list = [int(hid) for hid in ids]
    if not id_list:
        return np.empty((0, n))
    for hid in (min(id_list), max(id_list)):
        _stream_state(seed, hid, stream)  # raises for an id outside the counter's range
    blocks = -(-n // 4)  # Philox4x64 gives 4 words per counter value
    shape = (len(id_list), blocks)
    # NumPy increments the counter's first word before each block: blocks 1 .. `blocks`.
    counter = np.broadcast_to(np.arange(1, blocks + 1, dtype=np.uint64), shape)
    words = _philox4x64(
        int(seed) % 2**64,
        int(seed) // 2**64 % 2**64,
        (
            counter,
            np.zeros(shape, dtype=np.uint64),
            np.broadcast_to(np.array(id_list, dtype=np.uint64)[:, None], shape),
            np.full(shape, stream, dtype=np.uint64),
        ),
    )
    # NumPy's double: the top 53 bits of a word, times 2**-53.
    return (words.reshape(len(id_list), -1)[:, :n] >> np.uint64(11)) * 2.0**-53


# Philox4x64-10 constants (Salmon et al. 2011, "Parallel random numbers: as easy as 1, 2, 3").
_PHILOX_M = (np.uint64(0xD2E7470EE14C6C93), np.uint64(0xCA5A826395121157))
_PHILOX_W = (np.uint64(0x9E3779B97F4A7C15), np.uint64(0xBB67AE8584CAA73B))
_LOW32, _SHIFT32 = np.uint64(0xFFFFFFFF), np.uint64(32)


def _mulhilo(a: np.uint64, b: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """High and low 64-bit words of the 128-bit products a * b, from 32-bit halves."""
    a_lo, a_hi = a & _LOW32, a >> _SHIFT32
    b_lo, b_hi = b & _LOW32, b >> _SHIFT32
    lo_lo, lo_hi, hi_lo = a_lo * b_lo, a_lo * b_hi, a_hi * b_lo
    middle = (lo_lo >> _SHIFT32) + (lo_hi & _LOW32) + (hi_lo & _LOW32)
    high = a_hi * b_hi + (lo_hi >> _SHIFT32) + (hi_lo >> _SHIFT32) + (middle >> _SHIFT32)
    return high, a * b


def _philox4x64(key0: int, key1: int, counter: tuple[np.ndarray, ...]) -> np.ndarray:
    """The Philox4x64-10 block of each counter (four uint64 arrays) -> (..., 4) uint64."""
    k0, k1 = np.uint64(key0), np.uint64(key1)
    c0, c1, c2, c3 = counter
    with np.errstate(over="ignore"):  # all arithmetic is modulo 2**64
        for round_ in range(10):
            if round_:
                k0, k1 = k0 + _PHILOX_W[0], k1 + _PHILOX_W[1]
            hi0, lo0 = _mulhilo(_PHILOX_M[0], c0)
            hi1, lo1 = _mulhilo(_PHILOX_M[1], c2)
            c0, c1, c2, c3 = hi1 ^ c1 ^ k0, lo1, hi0 ^ c3 ^ k1, lo0
    return np.stack([c0, c1, c2, c3], axis=-1)


@dataclass(frozen=True, eq=False)
class Hypotheses:
    """A batch of grasp hypotheses, all arrays in the object frame.

    ids : (n,) int64. pos : (n, 3) float, m, TCP position. quat : (n, 4) float, wxyz, TCP
    orientation. surface : (n, 3) float, m, the sampled surface point p. offset : (n,) float, m, d.
    parent_ids : (n,) int64 or None, the hypothesis each one perturbs (neighbourhoods only).
    """

    ids: np.ndarray
    pos: np.ndarray
    quat: np.ndarray
    surface: np.ndarray
    offset: np.ndarray
    parent_ids: np.ndarray | None = None  # (n,) int64, for perturbed neighbours

    def __len__(self) -> int:
        return len(self.ids)


class Sampler(Protocol):
    """What the runner asks of a sampler: the hypotheses of ``ids`` on ``mesh`` for ``seed``,
    each reproducible from (seed, id) alone. ``mesh`` is an object's surface
    (:class:`~grasplens.objects.surface.SurfaceMesh`, what runs pass) or a ``trimesh.Trimesh``."""

    def sample(
        self, mesh: SurfaceMesh | trimesh.Trimesh, seed: int, ids: np.ndarray
    ) -> Hypotheses: ...


@dataclass(frozen=True)
class SurfaceSampler:
    """Eq. 2 of seed 001: surface point, uniform rotation, offset along the approach axis."""

    offset_range: tuple[float, float] = (-0.04, 0.04)

    def sample(self, mesh: SurfaceMesh | trimesh.Trimesh, seed: int, ids: np.ndarray) -> Hypotheses:
        """Hypotheses for ``ids`` on ``mesh`` (object frame; its faces' ``triangles`` and
        ``area_faces``).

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


@dataclass(frozen=True)
class NeighbourhoodSampler:
    """Small perturbations of parent hypotheses: their neighbourhood (seed 001, introduction).

    Neighbour j of parent hypothesis p has id ``p * k + j`` (j < k). Its pose is the parent's
    (from ``base``, reproducible from the seed) moved by a translation ~ N(0, translation²) per
    axis and turned by a rotation vector ~ N(0, rotation²) per axis, both in the object frame,
    drawn from the seed's neighbourhood stream at the neighbour's id — as if the object had
    been displaced a little before the same grasp.

    translation : standard deviation, metres. rotation : standard deviation, radians.
    """

    k: int = 10
    translation: float = 0.005
    rotation: float = 0.05
    base: Sampler = SurfaceSampler()  # any sampler with the same ``sample`` call

    def neighbour_ids(self, parents: ArrayLike) -> np.ndarray:
        """(len(parents) * k,) ids of the neighbours of ``parents``."""
        parents = np.asarray(parents, dtype=np.int64).reshape(-1, 1)
        return (parents * self.k + np.arange(self.k)).reshape(-1)

    def sample(self, mesh: SurfaceMesh | trimesh.Trimesh, seed: int, ids: np.ndarray) -> Hypotheses:
        from scipy.spatial.transform import Rotation

        ids = np.asarray(ids, dtype=np.int64).reshape(-1)
        parent_ids = ids // self.k
        parents = self.base.sample(mesh, seed, parent_ids)
        # Six uniforms per neighbour → six standard normals (Box-Muller on pairs).
        u = hypothesis_uniforms(seed, ids, 6, STREAM_NEIGHBOURHOOD)
        radius = np.sqrt(-2.0 * np.log1p(-u[:, 0::2]))
        angle = 2.0 * np.pi * u[:, 1::2]
        normals = np.concatenate([radius * np.cos(angle), radius * np.sin(angle)], axis=1)
        shift = self.translation * normals[:, :3]
        turn = Rotation.from_rotvec(self.rotation * normals[:, 3:])
        parent_rot = Rotation.from_quat(parents.quat[:, [1, 2, 3, 0]])  # scipy is xyzw
        quat_xyzw = (turn * parent_rot).as_quat()
        quat = quat_canonical(quat_xyzw[:, [3, 0, 1, 2]])
        return Hypotheses(
            ids=ids,
            pos=parents.pos + shift,
            quat=quat,
            surface=parents.surface,
            offset=parents.offset,
            parent_ids=parent_ids,
        )
