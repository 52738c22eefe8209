"""Frozen SE3 poses (position + unit quaternion, wxyz as MuJoCo) and uniform SO(3) sampling.

Not a general Lie-group library: only what grasp sampling, scene building and storage need.
Quaternions are stored with w >= 0 so that identical rotations compare equal.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from grasplens.errors import GeometryError

__all__ = [
    "SE3",
    "matrix_to_quat",
    "quat_canonical",
    "quat_multiply",
    "quat_to_matrix",
    "quaternions_from_uniforms",
    "random_quaternion",
    "rotate",
]


def _unit(q: np.ndarray) -> np.ndarray:
    """q / |q|, leaving quaternions already unit to rounding (|q| within 1e-15 of 1) as they are.

    Dividing by a norm of 1 ± 1 ulp changes the last bits, so renormalising is not idempotent; a
    pose passed through SE3 again must keep its exact bits (a replayed trial must be the trial).
    """
    norm = np.linalg.norm(q, axis=-1, keepdims=True)
    return np.where(np.abs(norm - 1.0) <= 1e-15, q, q / norm)


def quat_canonical(quat: np.ndarray) -> np.ndarray:
    """Normalise quaternions and pick the sign of q or -q so that identical rotations are equal.

    The first non-zero component (in w, x, y, z order) is made positive: w >= 0, and for half
    turns (w == 0) the next component decides. quat : (..., 4) float, wxyz.
    """
    q = _unit(np.asarray(quat, dtype=float))
    # Components within rounding of zero are zero, so their sign cannot flip the choice.
    q = _unit(np.where(np.abs(q) < 1e-15, 0.0, q))
    first = np.argmax(q != 0.0, axis=-1)[..., None]
    sign = np.where(np.take_along_axis(q, first, axis=-1) < 0.0, -1.0, 1.0)
    return q * sign


def quat_to_matrix(quat: np.ndarray) -> np.ndarray:
    """Rotation matrices of unit quaternions. quat : (..., 4) wxyz → (..., 3, 3)."""
    q = np.asarray(quat, dtype=float)
    w, x, y, z = np.moveaxis(q, -1, 0)
    m = np.stack(
        [
            1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w),
            2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w),
            2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y),
        ],
        axis=-1,
    )  # fmt: skip
    return m.reshape(q.shape[:-1] + (3, 3))


def matrix_to_quat(rot: np.ndarray) -> np.ndarray:
    """Unit quaternion (wxyz, w >= 0) of a rotation matrix. rot : (3, 3)."""
    r = np.asarray(rot, dtype=float)
    tr = np.trace(r)
    if tr > 0:
        s = np.sqrt(tr + 1.0) * 2
        q = [0.25 * s, (r[2, 1] - r[1, 2]) / s, (r[0, 2] - r[2, 0]) / s, (r[1, 0] - r[0, 1]) / s]
    elif r[0, 0] > r[1, 1] and r[0, 0] > r[2, 2]:
        s = np.sqrt(1.0 + r[0, 0] - r[1, 1] - r[2, 2]) * 2
        q = [(r[2, 1] - r[1, 2]) / s, 0.25 * s, (r[0, 1] + r[1, 0]) / s, (r[0, 2] + r[2, 0]) / s]
    elif r[1, 1] > r[2, 2]:
        s = np.sqrt(1.0 + r[1, 1] - r[0, 0] - r[2, 2]) * 2
        q = [(r[0, 2] - r[2, 0]) / s, (r[0, 1] + r[1, 0]) / s, 0.25 * s, (r[1, 2] + r[2, 1]) / s]
    else:
        s = np.sqrt(1.0 + r[2, 2] - r[0, 0] - r[1, 1]) * 2
        q = [(r[1, 0] - r[0, 1]) / s, (r[0, 2] + r[2, 0]) / s, (r[1, 2] + r[2, 1]) / s, 0.25 * s]
    return quat_canonical(np.array(q))


def rotate(rot: np.ndarray, points: np.ndarray) -> np.ndarray:
    """R·p for each point, element by element. rot : (3, 3). points : (n, 3) or (3,).

    Each row's result is the same whatever else is in the batch. A matrix product is not: BLAS
    may round a lone row differently from the same row among many, and one rounding bit is
    enough to change a chaotic grasp trial.
    """
    p = np.asarray(points, dtype=float)
    r = np.asarray(rot, dtype=float)
    return p[..., 0:1] * r[:, 0] + p[..., 1:2] * r[:, 1] + p[..., 2:3] * r[:, 2]


def quat_multiply(q1: np.ndarray, q2: np.ndarray) -> np.ndarray:
    """Hamilton products q1 * q2 (rotation q2 then q1). q1, q2 : (..., 4) wxyz, broadcast."""
    w1, x1, y1, z1 = np.moveaxis(np.asarray(q1, dtype=float), -1, 0)
    w2, x2, y2, z2 = np.moveaxis(np.asarray(q2, dtype=float), -1, 0)
    return np.stack(
        [
            w1 * w2 - x1 * x2 - y1 * y2 - z1 * z2,
            w1 * x2 + x1 * w2 + y1 * z2 - z1 * y2,
            w1 * y2 - x1 * z2 + y1 * w2 + z1 * x2,
            w1 * z2 + x1 * y2 - y1 * x2 + z1 * w2,
        ],
        axis=-1,
    )


def random_quaternion(rng: np.random.Generator, n: int | None = None) -> np.ndarray:
    """Quaternions uniform on SO(3), wxyz with w >= 0. Returns (4,) for n None, else (n, 4)."""
    u = rng.random(3 if n is None else (n, 3))
    return quaternions_from_uniforms(u)


def quaternions_from_uniforms(u: np.ndarray) -> np.ndarray:
    """Shoemake's map from three U[0, 1) numbers to a quaternion uniform on SO(3).

    u : (..., 3) float in [0, 1). Returns (..., 4) wxyz with w >= 0.
    """
    u = np.asarray(u, dtype=float)
    u1, u2, u3 = u[..., 0], u[..., 1], u[..., 2]
    a, b = np.sqrt(1.0 - u1), np.sqrt(u1)
    q = np.stack(
        [
            a * np.sin(2 * np.pi * u2),
            a * np.cos(2 * np.pi * u2),
            b * np.sin(2 * np.pi * u3),
            b * np.cos(2 * np.pi * u3),
        ],
        axis=-1,
    )
    # Shoemake gives (x, y, z, w); reorder to MuJoCo's wxyz.
    return quat_canonical(q[..., [3, 0, 1, 2]])


@dataclass(frozen=True)
class SE3:
    """A rigid transform ``T_a_b`` mapping points in frame b to frame a.

    pos : (3,) float, metres. quat : (4,) float, unit quaternion wxyz with w >= 0.
    """

    pos: tuple[float, float, float] = (0.0, 0.0, 0.0)
    quat: tuple[float, float, float, float] = (1.0, 0.0, 0.0, 0.0)

    def __post_init__(self) -> None:
        pos = np.asarray(self.pos, dtype=float).reshape(-1)
        quat = np.asarray(self.quat, dtype=float).reshape(-1)
        if pos.shape != (3,) or quat.shape != (4,):
            raise GeometryError(
                f"SE3 needs pos (3,) and quat (4,), got {pos.shape} and {quat.shape}"
            )
        if not (np.all(np.isfinite(pos)) and np.all(np.isfinite(quat))) or not np.any(quat):
            raise GeometryError(
                f"SE3 needs finite values and a non-zero quaternion, got {pos}, {quat}"
            )
        object.__setattr__(self, "pos", tuple(float(v) for v in pos))
        object.__setattr__(self, "quat", tuple(float(v) for v in quat_canonical(quat)))

    @classmethod
    def from_matrix(cls, matrix: np.ndarray) -> SE3:
        """From a (4, 4) homogeneous matrix."""
        m = np.asarray(matrix, dtype=float)
        if m.shape != (4, 4):
            raise GeometryError(f"SE3.from_matrix needs a (4, 4) matrix, got shape {m.shape}")
        return cls(tuple(m[:3, 3]), tuple(matrix_to_quat(m[:3, :3])))

    @property
    def rotation(self) -> np.ndarray:
        """(3, 3) rotation matrix."""
        return quat_to_matrix(np.array(self.quat))

    @property
    def translation(self) -> np.ndarray:
        """(3,) translation, metres."""
        return np.array(self.pos)

    def as_matrix(self) -> np.ndarray:
        """(4, 4) homogeneous matrix."""
        m = np.eye(4)
        m[:3, :3] = self.rotation
        m[:3, 3] = self.pos
        return m

    def inverse(self) -> SE3:
        rot_t = self.rotation.T
        return SE3.from_matrix(
            np.block([[rot_t, (-rot_t @ self.translation)[:, None]], [0, 0, 0, 1]])
        )

    def __matmul__(self, other: SE3) -> SE3:
        return SE3.from_matrix(self.as_matrix() @ other.as_matrix())

    def apply(self, points: np.ndarray) -> np.ndarray:
        """Transform points. points : (n, 3) or (3,) float, frame b → frame a."""
        return rotate(self.rotation, points) + self.translation
