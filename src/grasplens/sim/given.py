"""Grasp poses given in a file, evaluated instead of sampled (``simulate --hypotheses-from``).

A user who already has grasps (from ACRONYM, a planner, a learned model) puts them in a file and
grasplens simulates exactly those. Supported files, every pose the gripper frame in the object
frame, metres:

- CSV or Parquet (``.csv``, ``.parquet``, ``.pq``): columns ``x y z qw qx qy qz`` (position,
  unit quaternion wxyz) and optionally ``id`` (distinct integers >= 0; default the row number
  0 .. N-1). Other columns are ignored.
- NPY (``.npy``): an (N, 4, 4) float array of homogeneous transforms; ids 0 .. N-1.
- ACRONYM grasp files (``.h5``, ``.hdf5``, read by :mod:`grasplens.database.acronym`):
  ``grasps/transforms`` (N, 4, 4); ids 0 .. N-1, or for a file grasplens exported its
  ``grasplens/hypothesis_id`` when those are distinct (one preshape). ACRONYM's own success
  labels are not used here.

``tcp_offset`` is grasplens' TCP in that gripper frame (T_gripper_tcp): the simulated pose is
``pose_obj_tcp = pose_obj_gripper @ tcp_offset``. grasplens' TCP has +z along the approach and
the fingers closing along ±x (see :mod:`grasplens.grippers.base`); a file written for another
hand frame needs the offset from that frame to the point between the fingertips.

A bad row (NaN, a quaternion whose norm is off 1 by more than 1e-6, a transform that is not
rigid, a repeated or negative id, a missing column) is a one-line :class:`ConfigError` naming the
file, the row and the value; norms within 1e-6 of 1 are normalised. This module reads and looks
up poses; it does not simulate.
"""

from __future__ import annotations

import hashlib
import io
import os
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from grasplens.errors import ConfigError
from grasplens.geometry.se3 import (
    SE3,
    matrix_to_quat,
    quat_canonical,
    quat_multiply,
    quat_to_matrix,
)
from grasplens.sim.sampler import Hypotheses

if TYPE_CHECKING:
    import trimesh

    from grasplens.objects.surface import SurfaceMesh

__all__ = [
    "GIVEN_FORMATS",
    "MAX_POSE_DISTANCE",
    "POSE_COLUMNS",
    "GivenPoses",
    "GivenSampler",
    "read_given_poses",
    "tcp_offset_pose",
]

#: The columns a CSV or Parquet file of poses must have (object frame, m; quaternion wxyz).
POSE_COLUMNS = ("x", "y", "z", "qw", "qx", "qy", "qz")
#: How far a quaternion's norm or a rotation's orthonormality may be off before a row is refused.
TOLERANCE = 1e-6
#: m: the farthest a given TCP may be from the object's origin, on each axis. Objects are at
#: most 2 m across (grasplens.objects.loading.MAX_EXTENT_M), so a TCP 10 m away grasps
#: nothing; a larger value is a slip of units (mm for m) and overflows the simulation.
MAX_POSE_DISTANCE = 10.0
_MAX_ID = 2**63 - 1


@dataclass(frozen=True, eq=False)
class GivenPoses:
    """Grasp poses read from a file, already moved to grasplens' TCP.

    ids : (n,) int64, distinct, >= 0, in file order. pos : (n, 3) float, m, TCP position in the
    object frame. quat : (n, 4) float, wxyz (w >= 0), TCP orientation in the object frame.
    path : the file's absolute path. sha256 : hex sha256 of the bytes the poses were read from.
    """

    ids: np.ndarray
    pos: np.ndarray
    quat: np.ndarray
    path: str
    sha256: str

    def __len__(self) -> int:
        return len(self.ids)

    def rows(self, ids: np.ndarray) -> np.ndarray:
        """(len(ids),) indices into the arrays of the poses with ``ids``.

        Raises
        ------
        ConfigError
            An id is not in the file.
        """
        ids = np.asarray(ids, dtype=np.int64).reshape(-1)
        order = np.argsort(self.ids, kind="stable")
        sorted_ids = self.ids[order]
        where = np.searchsorted(sorted_ids, ids).clip(max=max(len(sorted_ids) - 1, 0))
        found = sorted_ids[where] == ids if len(sorted_ids) else np.zeros(len(ids), dtype=bool)
        if not np.all(found):
            missing = int(ids[~found][0])
            raise ConfigError(
                f"hypothesis id {missing} is not in {self.path!r}; expected one of its ids "
                f"({len(self)} poses, ids {int(sorted_ids[0])} .. {int(sorted_ids[-1])})"
            )
        return order[where]


@dataclass(frozen=True, eq=False)
class GivenSampler:
    """The sampler of a run on given poses: hypothesis ``id`` is the file's pose ``id``.

    The seed is not used (nothing is drawn). ``surface`` is the mesh point nearest to the TCP and
    ``offset`` the distance from the TCP to it along the approach axis (+z of the TCP), so that a
    pose on eq. 2's form (TCP = p - d·approach) gives back its p and d.
    """

    poses: GivenPoses

    def sample(self, mesh: SurfaceMesh | trimesh.Trimesh, seed: int, ids: np.ndarray) -> Hypotheses:
        """The given poses of ``ids`` (n,) int; poses in the object frame."""
        ids = np.asarray(ids, dtype=np.int64).reshape(-1)
        rows = self.poses.rows(ids)
        pos, quat = self.poses.pos[rows], self.poses.quat[rows]
        if len(ids):
            import trimesh

            from grasplens.objects.surface import as_trimesh

            surface, _, _ = trimesh.proximity.closest_point(as_trimesh(mesh), pos)
        else:
            surface = np.empty((0, 3))
        approach = quat_to_matrix(quat)[:, :, 2] if len(ids) else np.empty((0, 3))
        offset = np.einsum("ij,ij->i", surface - pos, approach)
        return Hypotheses(ids=ids, pos=pos, quat=quat, surface=surface, offset=offset)


def read_given_poses(path: str | os.PathLike[str], tcp_offset: SE3 | None = None) -> GivenPoses:
    """The poses in ``path`` (a CSV, Parquet, NPY or ACRONYM file, by its suffix), moved to the
    TCP by ``tcp_offset`` (T_gripper_tcp; None: the file's frame is the TCP).

    Raises
    ------
    ConfigError
        The file cannot be read, has an unknown suffix, holds no poses, or a row is bad (the
        message names the file, the row and the value).
    """
    file = Path(path).expanduser().resolve()
    suffix = file.suffix.lower()
    reader = GIVEN_FORMATS.get(suffix)
    if reader is None:
        raise ConfigError(
            f"hypotheses file {str(file)!r} has suffix {suffix or '(none)'!r}; expected one of "
            f"{', '.join(GIVEN_FORMATS)}"
        )
    try:
        data = file.read_bytes()
    except OSError as exc:
        raise ConfigError(f"cannot read hypotheses file {str(file)!r}: {exc}") from exc
    name = str(file)
    ids, pos, quat = reader(name, data)
    if not len(ids):
        raise ConfigError(f"hypotheses file {name!r} holds no poses; expected at least one")
    if tcp_offset is not None:
        pos = rotate_rows(quat, tcp_offset.translation) + pos
        quat = quat_canonical(quat_multiply(quat, np.array(tcp_offset.quat)))
    far = np.flatnonzero(np.abs(pos).max(axis=1) > MAX_POSE_DISTANCE)
    if len(far):
        i = int(far[0])
        shown = ", ".join(f"{v:g}" for v in pos[i])
        raise ConfigError(
            f"hypotheses file {name!r}: pose {i} (id {int(ids[i])}) puts the TCP at ({shown}) m "
            f"in the object frame; expected within ±{MAX_POSE_DISTANCE:g} m of the object's "
            "origin on each axis (are the positions in millimetres?)"
        )
    return GivenPoses(
        ids=ids, pos=pos, quat=quat, path=name, sha256=hashlib.sha256(data).hexdigest()
    )


def rotate_rows(quat: np.ndarray, vector: np.ndarray) -> np.ndarray:
    """R(q_i)·v for each row. quat : (n, 4) wxyz. vector : (3,). Returns (n, 3)."""
    rot = quat_to_matrix(quat)
    v = np.asarray(vector, dtype=float)
    return rot[:, :, 0] * v[0] + rot[:, :, 1] * v[1] + rot[:, :, 2] * v[2]


def tcp_offset_pose(values: tuple[float, ...] | list[float]) -> SE3:
    """T_gripper_tcp from (x, y, z) metres or (x, y, z, qw, qx, qy, qz) (unit quaternion, wxyz).

    Raises
    ------
    ConfigError
        Not 3 or 7 finite numbers, or the quaternion's norm is off 1 by more than 1e-6.
    """
    v = np.asarray(values, dtype=float).reshape(-1)
    if v.shape not in ((3,), (7,)) or not np.all(np.isfinite(v)):
        raise ConfigError(
            f"tcp offset {list(values)!r}; expected x,y,z or x,y,z,qw,qx,qy,qz (finite numbers, "
            "metres and a unit quaternion)"
        )
    if np.abs(v[:3]).max() > MAX_POSE_DISTANCE:
        raise ConfigError(
            f"tcp offset {list(values)!r}; expected a position within ±{MAX_POSE_DISTANCE:g} m "
            "on each axis (metres, in the file's gripper frame)"
        )
    quat = v[3:] if len(v) == 7 else np.array([1.0, 0.0, 0.0, 0.0])
    if abs(np.linalg.norm(quat) - 1.0) > 1e-6:
        raise ConfigError(
            f"tcp offset quaternion {quat.tolist()} has norm {np.linalg.norm(quat):.9g}; "
            "expected a unit quaternion (qw, qx, qy, qz)"
        )
    return SE3(tuple(v[:3]), tuple(quat))


def _read_table(name: str, data: bytes, parquet: bool) -> tuple[np.ndarray, ...]:
    import pandas as pd

    try:
        if parquet:
            import pyarrow.parquet as pq

            frame = pq.read_table(io.BytesIO(data)).to_pandas()
        else:
            frame = pd.read_csv(io.BytesIO(data))
    except Exception as exc:  # pandas/pyarrow parser errors have no common base
        kind = "Parquet" if parquet else "CSV"
        raise ConfigError(
            f"hypotheses file {name!r} is not a readable {kind} table: {exc}"
        ) from exc
    frame.columns = [str(c).strip() for c in frame.columns]
    missing = [c for c in POSE_COLUMNS if c not in frame.columns]
    if missing:
        raise ConfigError(
            f"hypotheses file {name!r} has no column {', '.join(missing)}; expected columns "
            f"{' '.join(POSE_COLUMNS)} (optional id); found {' '.join(frame.columns) or 'none'}"
        )
    values = np.empty((len(frame), len(POSE_COLUMNS)))
    for j, column in enumerate(POSE_COLUMNS):
        numbers = pd.to_numeric(frame[column], errors="coerce").to_numpy(dtype=float)
        bad = np.flatnonzero(~np.isfinite(numbers))
        if len(bad):
            i = int(bad[0])
            raise ConfigError(
                f"hypotheses file {name!r} row {i}{_line(parquet, i)}: {column} = "
                f"{_show(frame[column].iloc[i])}; expected a finite number"
            )
        values[:, j] = numbers
    ids = _ids(name, frame, parquet)
    quat = _unit_quaternions(name, values[:, 3:], parquet)
    return ids, values[:, :3], quat


def _show(value: object) -> str:
    """A table value as the user wrote it (a NumPy scalar as the plain number)."""
    item = getattr(value, "item", None)
    return repr(item() if callable(item) else value)


def _line(parquet: bool, row: int) -> str:
    return "" if parquet else f" (line {row + 2})"


def _ids(name: str, frame: object, parquet: bool) -> np.ndarray:
    import pandas as pd

    assert isinstance(frame, pd.DataFrame)
    if "id" not in frame.columns:
        return np.arange(len(frame), dtype=np.int64)
    raw = frame["id"]
    numbers = pd.to_numeric(raw, errors="coerce").to_numpy(dtype=float)
    for i, value in enumerate(numbers):
        if not (np.isfinite(value) and value == int(value) and 0 <= value <= _MAX_ID):
            raise ConfigError(
                f"hypotheses file {name!r} row {i}{_line(parquet, i)}: id = {_show(raw.iloc[i])}; "
                "expected an integer >= 0"
            )
    ids = pd.to_numeric(raw).to_numpy().astype(np.int64)
    _, first, counts = np.unique(ids, return_index=True, return_counts=True)
    if np.any(counts > 1):
        repeated = int(np.unique(ids)[counts > 1][0])
        rows = np.flatnonzero(ids == repeated)
        raise ConfigError(
            f"hypotheses file {name!r} row {int(rows[1])}{_line(parquet, int(rows[1]))}: "
            f"id = {repeated} repeats row {int(rows[0])}'s; expected each id once"
        )
    return ids


def _unit_quaternions(name: str, quat: np.ndarray, parquet: bool) -> np.ndarray:
    norm = np.linalg.norm(quat, axis=1)
    bad = np.flatnonzero(np.abs(norm - 1.0) > TOLERANCE)
    if len(bad):
        i = int(bad[0])
        q = ", ".join(f"{v:g}" for v in quat[i])
        raise ConfigError(
            f"hypotheses file {name!r} row {i}{_line(parquet, i)}: quaternion (qw, qx, qy, qz) "
            f"= ({q}) has norm {norm[i]:.9g}; expected a unit quaternion (norm 1 within "
            f"{TOLERANCE:g})"
        )
    return quat_canonical(quat)


def _read_csv(name: str, data: bytes) -> tuple[np.ndarray, ...]:
    return _read_table(name, data, parquet=False)


def _read_parquet(name: str, data: bytes) -> tuple[np.ndarray, ...]:
    return _read_table(name, data, parquet=True)


def _read_npy(name: str, data: bytes) -> tuple[np.ndarray, ...]:
    try:
        array = np.load(io.BytesIO(data), allow_pickle=False)
    except (ValueError, OSError, EOFError) as exc:
        raise ConfigError(
            f"hypotheses file {name!r} is not a readable NPY array of numbers: {exc}"
        ) from exc
    return _transforms(name, array, "transform")


def _read_hdf5(name: str, data: bytes) -> tuple[np.ndarray, ...]:
    """An ACRONYM grasp file, read (and checked) by :func:`grasplens.database.acronym.read_acronym`;
    the ids of a file grasplens exported are its ``grasplens/hypothesis_id`` when distinct."""
    from grasplens.database.acronym import read_acronym
    from grasplens.errors import DatabaseError

    try:
        grasps = read_acronym(name)
    except DatabaseError as exc:
        raise ConfigError(f"hypotheses file: {exc}") from exc
    ids, pos, quat = _transforms(name, grasps.transforms, "grasps/transforms")
    extra = grasps.grasplens
    if extra is not None and len(np.unique(extra.hypothesis_id)) == len(ids):
        ids = np.asarray(extra.hypothesis_id, dtype=np.int64)
    return ids, pos, quat


def _transforms(name: str, array: np.ndarray, what: str) -> tuple[np.ndarray, ...]:
    """ids, pos, quat of (N, 4, 4) rigid transforms, each checked."""
    if array.ndim != 3 or array.shape[1:] != (4, 4) or not np.issubdtype(array.dtype, np.number):
        raise ConfigError(
            f"hypotheses file {name!r}: {what} has shape {array.shape} ({array.dtype}); "
            "expected (N, 4, 4) numbers (homogeneous transforms)"
        )
    m = array.astype(float)
    for i in range(len(m)):
        _check_rigid(name, what, i, m[i])
    quat = np.array([matrix_to_quat(t[:3, :3]) for t in m]).reshape(-1, 4)
    return np.arange(len(m), dtype=np.int64), m[:, :3, 3].copy(), quat


def _check_rigid(name: str, what: str, i: int, t: np.ndarray) -> None:
    where = f"hypotheses file {name!r} {what} {i}"
    if not np.all(np.isfinite(t)):
        raise ConfigError(f"{where}: holds {_show(t[~np.isfinite(t)][0])}; expected finite numbers")
    if np.max(np.abs(t[3] - [0.0, 0.0, 0.0, 1.0])) > TOLERANCE:
        raise ConfigError(f"{where}: last row is {t[3].tolist()}; expected [0, 0, 0, 1]")
    rot = t[:3, :3]
    error = np.max(np.abs(rot.T @ rot - np.eye(3)))
    if error > TOLERANCE or np.linalg.det(rot) < 0:
        raise ConfigError(
            f"{where}: rotation {rot.round(6).tolist()} is not orthonormal with det +1 "
            f"(R^T R off I by {error:.3g}); expected a rotation within {TOLERANCE:g}"
        )


#: File suffix -> reader (name, bytes) -> (ids (n,), pos (n, 3), quat (n, 4)).
GIVEN_FORMATS = {
    ".csv": _read_csv,
    ".parquet": _read_parquet,
    ".pq": _read_parquet,
    ".npy": _read_npy,
    ".h5": _read_hdf5,
    ".hdf5": _read_hdf5,
}
