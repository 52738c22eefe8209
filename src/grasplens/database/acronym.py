"""ACRONYM grasp files (HDF5): their layout, reading one and writing one.

ACRONYM (Eppner et al., ICRA 2021, github.com/NVlabs/acronym) stores one object's grasps per
``.h5`` file; its ``acronym_tools.load_grasps`` reads ``grasps/transforms`` (N, 4, 4) float64
and ``grasps/qualities/flex/object_in_gripper`` (N,) int64 (1 held, 0 lost), and ``load_mesh``
reads ``object/file`` (a UTF-8 variable-length string, the mesh path relative to a mesh root)
and ``object/scale`` (float64 scalar). Its files also hold float64 scalars ``object/mass``
(kg), ``object/friction``, ``object/density``, ``object/volume``, ``object/com`` (3,),
``object/inertia`` (3, 3), the other ``grasps/qualities/flex/object_motion_during_*`` (N,)
float64, ``gripper/type`` (string, ``panda``) and ``gripper/configuration`` (1,).

:func:`read_acronym` requires the four datasets ACRONYM's own loaders read and checks shapes,
dtypes and that every transform is rigid; ``object/mass``, ``object/friction`` and
``gripper/type`` are read when present. Reading opens the file with h5py and reads numbers and
strings only: nothing in a file is executed or unpickled. :func:`write_acronym` writes that
layout (atomically) plus, when given, the extra group ``grasplens/`` (:class:`GrasplensExtra`,
datasets listed there) that ACRONYM's tools ignore. Not for turning a grasp database into such
files: :func:`grasplens.database.acronym_export.export_acronym` does that, one file per object.

A transform maps the grasp frame to the object frame (metres). In ACRONYM's files the grasp
frame is the Franka hand's: +z the approach, the fingers on ±x, origin at the hand's base, the
fingertips about 0.112 m along +z (its ``create_gripper_marker``). In a grasplens export it is
grasplens' TCP frame (+z approach, fingers closing along ±x): the axes agree, the origins do not.
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from grasplens._files import write_atomic
from grasplens.errors import DatabaseError

__all__ = [
    "EXTRA_GROUP",
    "OBJECT_IN_GRIPPER",
    "TRANSFORMS",
    "AcronymGrasps",
    "GrasplensExtra",
    "read_acronym",
    "write_acronym",
]

TRANSFORMS = "grasps/transforms"
OBJECT_IN_GRIPPER = "grasps/qualities/flex/object_in_gripper"
OBJECT_FILE = "object/file"
OBJECT_SCALE = "object/scale"
OBJECT_MASS = "object/mass"
OBJECT_FRICTION = "object/friction"
GRIPPER_TYPE = "gripper/type"
#: The group grasplens adds to an ACRONYM file; ACRONYM's tools never read it.
EXTRA_GROUP = "grasplens"
#: Version of the ``grasplens/`` group's layout (``grasplens/format_version``).
EXTRA_VERSION = 1

_RIGID_TOL = 1e-6  # orthonormality of a stored rotation; float32 files still pass


@dataclass(frozen=True, eq=False)
class GrasplensExtra:
    """grasplens' own data of the N grasps of a file, stored as group ``grasplens/``.

    Datasets (all length N, row i belongs to ``grasps/transforms[i]``):
    ``grasplens/hypothesis_id`` (N,) int64, the database's hypothesis id;
    ``grasplens/preshape`` (N,) string; ``grasplens/outcome`` (N,) string, one of
    :data:`grasplens.outcomes.OUTCOMES`; ``grasplens/reason`` (N,) string, '' where none;
    ``grasplens/n_contacts`` (N,) int32, finger-object contacts after closing, -1 where not
    recorded (a grasp that started in collision). Scalars: ``grasplens/context`` (string, e.g.
    ``table:0``), ``grasplens/gripper`` (string), ``grasplens/format_version`` (int64).
    """

    context: str
    gripper: str
    hypothesis_id: np.ndarray
    preshape: np.ndarray
    outcome: np.ndarray
    reason: np.ndarray
    n_contacts: np.ndarray


@dataclass(frozen=True, eq=False)
class AcronymGrasps:
    """The grasps of one ACRONYM file.

    transforms : (N, 4, 4) float64, grasp frame to object frame (metres; the object mesh scaled
        by ``scale``). success : (N,) bool, ``object_in_gripper == 1``.
    object_file : the mesh path the file names (relative to ACRONYM's mesh root in its files).
    scale : mesh scale factor. mass : kg, or None when absent. friction : or None when absent.
    gripper : ``gripper/type`` or None. grasplens : the ``grasplens/`` group or None.
    """

    path: Path
    transforms: np.ndarray
    success: np.ndarray
    object_file: str
    scale: float
    mass: float | None = None
    friction: float | None = None
    gripper: str | None = None
    grasplens: GrasplensExtra | None = None

    def __len__(self) -> int:
        return len(self.transforms)


# ------------------------------------------------------------------------------------- reading
class _Reader:
    """Checked reads of one open h5py file; every error names the file and the key."""

    def __init__(self, path: Path, handle: Any) -> None:
        self.path, self.h = path, handle

    def fail(self, key: str, problem: str) -> DatabaseError:
        return DatabaseError(
            f"ACRONYM file {str(self.path)!r}: {key!r} {problem} (ACRONYM's layout is "
            "listed in grasplens.database.acronym's docstring)"
        )

    def dataset(self, key: str, required: bool = True) -> Any:
        import h5py

        if key not in self.h:
            if required:
                raise self.fail(key, "is missing")
            return None
        node = self.h[key]
        if not isinstance(node, h5py.Dataset):
            raise self.fail(key, "is a group, not a dataset")
        return node

    def number(self, key: str, required: bool = True) -> float | None:
        node = self.dataset(key, required)
        if node is None:
            return None
        if node.shape not in ((), (1,)) or node.dtype.kind not in "fiu":
            raise self.fail(
                key, f"has shape {node.shape} and dtype {node.dtype}; expected a number"
            )
        value = float(np.asarray(node[()]).reshape(-1)[0])
        if not np.isfinite(value):
            raise self.fail(key, f"is {value}; expected a finite number")
        return value

    def string(self, key: str, required: bool = True) -> str | None:
        import h5py

        node = self.dataset(key, required)
        if node is None:
            return None
        if node.shape != () or h5py.check_string_dtype(node.dtype) is None:
            raise self.fail(
                key, f"has shape {node.shape} and dtype {node.dtype}; expected a string"
            )
        return self.decode(key, node[()])

    def strings(self, key: str, n: int) -> np.ndarray:
        import h5py

        node = self.dataset(key)
        if node.shape != (n,) or h5py.check_string_dtype(node.dtype) is None:
            raise self.fail(
                key, f"has shape {node.shape} and dtype {node.dtype}; expected ({n},) strings"
            )
        return np.array([self.decode(key, v) for v in node[()]], dtype=object)

    def integers(self, key: str, n: int, dtype: type) -> np.ndarray:
        node = self.dataset(key)
        if node.shape != (n,) or node.dtype.kind not in "iu":
            raise self.fail(
                key, f"has shape {node.shape} and dtype {node.dtype}; expected ({n},) integers"
            )
        return np.asarray(node[()]).astype(dtype)

    def decode(self, key: str, value: Any) -> str:
        if isinstance(value, str):
            return value
        try:
            return bytes(value).decode("utf-8")
        except UnicodeDecodeError as exc:
            raise self.fail(key, f"is not UTF-8 text ({exc})") from exc


def _read_transforms(r: _Reader) -> np.ndarray:
    node = r.dataset(TRANSFORMS)
    if node.ndim != 3 or node.shape[1:] != (4, 4) or node.dtype.kind != "f":
        raise r.fail(
            TRANSFORMS, f"has shape {node.shape} and dtype {node.dtype}; expected (N, 4, 4) floats"
        )
    transforms = np.asarray(node[()], dtype=np.float64)
    rot = transforms[:, :3, :3]
    bottom = np.abs(transforms[:, 3] - [0.0, 0.0, 0.0, 1.0]).max(axis=1, initial=0.0)
    ortho = np.abs(rot @ np.swapaxes(rot, 1, 2) - np.eye(3)).max(axis=(1, 2), initial=0.0)
    bad = ~(np.isfinite(transforms).all(axis=(1, 2)) & (bottom <= _RIGID_TOL))
    bad |= ~((ortho <= _RIGID_TOL) & (np.linalg.det(rot) > 0))
    if bad.any():
        i = int(np.flatnonzero(bad)[0])
        raise r.fail(
            TRANSFORMS,
            f"row {i} (of {int(bad.sum())} bad) is not a rigid transform "
            f"({transforms[i].tolist()}); expected a rotation (orthonormal, det +1) and "
            "bottom row [0, 0, 0, 1]",
        )
    return transforms


def _read_success(r: _Reader, n: int) -> np.ndarray:
    node = r.dataset(OBJECT_IN_GRIPPER)
    if node.shape != (n,) or node.dtype.kind not in "biuf":
        raise r.fail(
            OBJECT_IN_GRIPPER,
            f"has shape {node.shape} and dtype {node.dtype}; expected ({n},) integers (one per "
            f"row of {TRANSFORMS})",
        )
    values = np.asarray(node[()])
    bad = ~np.isin(values, (0, 1))
    if bad.any():
        i = int(np.flatnonzero(bad)[0])
        raise r.fail(OBJECT_IN_GRIPPER, f"row {i} is {values[i].item()!r}; expected 0 or 1")
    return values.astype(bool)


def _read_extra(r: _Reader, n: int) -> GrasplensExtra | None:
    if EXTRA_GROUP not in r.h:
        return None
    key = f"{EXTRA_GROUP}/"
    return GrasplensExtra(
        context=str(r.string(key + "context")),
        gripper=str(r.string(key + "gripper")),
        hypothesis_id=r.integers(key + "hypothesis_id", n, np.int64),
        preshape=r.strings(key + "preshape", n),
        outcome=r.strings(key + "outcome", n),
        reason=r.strings(key + "reason", n),
        n_contacts=r.integers(key + "n_contacts", n, np.int32),
    )


def _positive(r: _Reader, key: str) -> float:
    value = r.number(key)
    assert value is not None  # required
    if value <= 0:
        raise r.fail(key, f"is {value}; expected a number > 0")
    return value


def read_acronym(path: str | os.PathLike[str]) -> AcronymGrasps:
    """Read one ACRONYM grasp file (and its ``grasplens/`` group when present).

    Raises
    ------
    DatabaseError
        The file is missing or not HDF5, or a dataset is missing or has a wrong shape, dtype or
        value (a transform that is not rigid, a label other than 0/1); the message names the
        file, the key and, for values, the first bad row.
    """
    import h5py

    path = Path(path)
    if not path.is_file():
        raise DatabaseError(f"no ACRONYM file at {str(path)!r}: the file does not exist")
    try:
        handle = h5py.File(path, "r")
    except OSError as exc:
        raise DatabaseError(
            f"cannot open {str(path)!r} as an ACRONYM grasp file: not a readable HDF5 file ({exc})"
        ) from exc
    with handle:
        r = _Reader(path, handle)
        transforms = _read_transforms(r)
        n = len(transforms)
        return AcronymGrasps(
            path=path,
            transforms=transforms,
            success=_read_success(r, n),
            object_file=str(r.string(OBJECT_FILE)),
            scale=_positive(r, OBJECT_SCALE),
            mass=r.number(OBJECT_MASS, required=False),
            friction=r.number(OBJECT_FRICTION, required=False),
            gripper=r.string(GRIPPER_TYPE, required=False),
            grasplens=_read_extra(r, n),
        )


# ------------------------------------------------------------------------------------- writing
def _check_extra(extra: GrasplensExtra, n: int) -> None:
    for name in ("hypothesis_id", "preshape", "outcome", "reason", "n_contacts"):
        shape = np.shape(getattr(extra, name))
        if shape != (n,):
            raise DatabaseError(
                f"grasplens extra {name!r} has shape {shape}; expected ({n},), one per grasp"
            )


def write_acronym(
    path: str | os.PathLike[str],
    transforms: np.ndarray,
    success: np.ndarray,
    *,
    object_file: str,
    scale: float = 1.0,
    mass: float | None = None,
    friction: float | None = None,
    density: float | None = None,
    gripper: str | None = None,
    extra: GrasplensExtra | None = None,
) -> Path:
    """Write one ACRONYM grasp file at ``path`` (atomically: a reader sees the old file or the
    new one) and return ``path``.

    transforms : (N, 4, 4) float, grasp frame to object frame, metres. success : (N,) bool,
    stored as int64 ``object_in_gripper`` (1/0). ``object_file``, ``scale`` and, when given,
    ``mass`` (kg), ``friction``, ``density`` (kg/m^3) and ``gripper`` (``gripper/type``) go to
    the datasets of the same names; ``extra`` to the ``grasplens/`` group.

    Raises
    ------
    DatabaseError
        An array has the wrong shape, or the file cannot be written (named).
    """
    import h5py

    path = Path(path)
    transforms = np.asarray(transforms, dtype=np.float64)
    if transforms.ndim != 3 or transforms.shape[1:] != (4, 4):
        raise DatabaseError(
            f"transforms {str(path)!r} have shape {transforms.shape}; expected (N, 4, 4)"
        )
    n = len(transforms)
    success = np.asarray(success)
    if success.shape != (n,):
        raise DatabaseError(f"success for {str(path)!r} has shape {success.shape}; expected ({n},)")
    if extra is not None:
        _check_extra(extra, n)
    # Built in memory and written in one piece, so the file appears whole (write_atomic).
    with h5py.File(f"{path.name}-{id(transforms)}", "w", driver="core", backing_store=False) as f:
        f[TRANSFORMS] = transforms
        f[OBJECT_IN_GRIPPER] = success.astype(bool).astype(np.int64)
        f[OBJECT_FILE] = str(object_file)
        f[OBJECT_SCALE] = np.float64(scale)
        for key, value in ((OBJECT_MASS, mass), (OBJECT_FRICTION, friction),
                           ("object/density", density)):  # fmt: skip
            if value is not None:
                f[key] = np.float64(value)
        if gripper is not None:
            f[GRIPPER_TYPE] = str(gripper)
        if extra is not None:
            _write_extra(f.create_group(EXTRA_GROUP), extra)
        f.flush()
        image = f.id.get_file_image()
    try:
        return write_atomic(path, image)
    except OSError as exc:
        raise DatabaseError(f"cannot write ACRONYM file {str(path)!r}: {exc}") from exc


def _write_extra(group: Any, extra: GrasplensExtra) -> None:
    import h5py

    text = h5py.string_dtype("utf-8")
    group["format_version"] = np.int64(EXTRA_VERSION)
    group["context"] = str(extra.context)
    group["gripper"] = str(extra.gripper)
    group["hypothesis_id"] = np.asarray(extra.hypothesis_id, dtype=np.int64)
    for name in ("preshape", "outcome", "reason"):
        values = [str(v) for v in getattr(extra, name)]
        group.create_dataset(name, data=np.array(values, dtype=object), dtype=text)
    group["n_contacts"] = np.asarray(extra.n_contacts, dtype=np.int32)
