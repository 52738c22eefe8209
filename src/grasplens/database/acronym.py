"""ACRONYM grasp files (HDF5): read them, write them, and export a grasp database as them.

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
datasets listed there) that ACRONYM's tools ignore. :func:`export_acronym` turns one context of
a grasp database into one such file per object. A transform maps the grasp frame to the object
frame (metres). In ACRONYM's files the grasp frame is the Franka hand's: +z the approach, the
fingers on ±x, origin at the hand's base, the fingertips about 0.112 m along +z (its
``create_gripper_marker``). In a grasplens export it is grasplens' TCP frame (+z approach,
fingers closing along ±x): the axes agree, the origins do not.
"""

from __future__ import annotations

import os
import re
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any, Literal
from urllib.parse import quote

import numpy as np

from grasplens._files import write_atomic
from grasplens.errors import DatabaseError
from grasplens.geometry.se3 import quat_to_matrix
from grasplens.outcomes import COLLISION_OUTCOMES

if TYPE_CHECKING:
    import pandas as pd

__all__ = [
    "EXTRA_GROUP",
    "OBJECT_IN_GRIPPER",
    "TRANSFORMS",
    "AcronymGrasps",
    "GrasplensExtra",
    "export_acronym",
    "export_file_name",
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

_MAX_FILE_NAME_BYTES = 255  # the longest file name ext4, APFS and NTFS take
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


# ------------------------------------------------------------------------------------ exporting
#: What an export does with grasps that started in collision (never simulated).
Collisions = Literal["mark", "exclude"]
COLLISION_CHOICES: tuple[str, ...] = ("mark", "exclude")


def pose_matrices(frame: pd.DataFrame) -> np.ndarray:
    """(N, 4, 4) float64 TCP-to-object transforms of trial rows (``pos_*``, ``quat_*``, metres)."""
    quat = frame[["quat_w", "quat_x", "quat_y", "quat_z"]].to_numpy(dtype=np.float64)
    quat = quat / np.linalg.norm(quat, axis=1, keepdims=True)
    t = np.tile(np.eye(4), (len(frame), 1, 1))
    t[:, :3, :3] = quat_to_matrix(quat)
    t[:, :3, 3] = frame[["pos_x", "pos_y", "pos_z"]].to_numpy(dtype=np.float64)
    return t


def _object_entry(plan: Mapping[str, Any] | None, name: str) -> tuple[str, float | None]:
    """The file an object was read from (its spec for a built-in) and its mass, from the plan."""
    entries = [i for i in (plan or {}).get("inputs") or [] if i.get("name") == name]
    entries = [i for i in entries if i.get("role") in ("object file", "object mesh")]
    mass = next((float(i["mass_kg"]) for i in entries if i.get("mass_kg") is not None), None)
    for entry in entries:  # the object file first: it is listed before the mesh it names
        if entry.get("path"):
            return str(entry["path"]), mass
    spec = next((str(i["spec"]) for i in entries if i.get("spec")), name)
    return spec, mass


def export_file_name(obj: str, context: str) -> str:
    """The file an export writes the grasps of object ``obj`` in ``context`` to:
    ``<object>_<context>.h5``.

    The object's name is kept where it is made of letters, digits and ``._-~``; every other
    character is percent-encoded as in a URL (``a b`` -> ``a%20b``, ``a:b`` -> ``a%3Ab``,
    ``%`` -> ``%25``), so distinct objects never share a file and
    ``urllib.parse.unquote`` gives the name back. In the context, characters other than
    letters, digits and ``._-`` become ``-`` (``table:0`` -> ``table-0``).
    """
    return f"{quote(obj, safe='._-')}_{re.sub(r'[^A-Za-z0-9._-]', '-', context)}.h5"


def _check_file_names(names: Sequence[str], context: str) -> None:
    """Refuse objects whose files would be one on a file system that ignores case (macOS,
    Windows): one object's grasps would replace the other's."""
    seen: dict[str, str] = {}
    for obj in names:
        name = export_file_name(obj, context)
        if len(name.encode()) > _MAX_FILE_NAME_BYTES:
            raise DatabaseError(
                f"object {obj!r} would be exported to a file name of {len(name.encode())} "
                f"bytes ({name[:40]!r}...), more than the {_MAX_FILE_NAME_BYTES} a file system "
                "allows; export it with grasplens' Python API under a name of your own"
            )
        key = name.casefold()
        if key in seen:
            raise DatabaseError(
                f"objects {seen[key]!r} and {obj!r} would be exported to one file "
                f"{export_file_name(obj, context)!r} on a file system that ignores case; "
                "export them to separate --out folders (pass one object at a time)"
            )
        seen[key] = obj


def export_acronym(
    out_db: str | os.PathLike[str],
    context: str,
    directory: str | os.PathLike[str],
    *,
    collisions: Collisions = "mark",
    objects: Sequence[str] | None = None,
    progress: Callable[[int, int], None] | None = None,
) -> list[Path]:
    """Write the trials of one context of a grasp database as ACRONYM files, one per object.

    Each file is ``<directory>/<object>_<context>.h5`` (:func:`export_file_name`: an object
    name's other characters than letters, digits and ``._-~`` are percent-encoded, so every
    object has its own file; in the context they become ``-``, so ``table:0`` is
    ``table-0``). Row i: ``grasps/transforms[i]`` is the
    TCP pose of trial i (``pos_*``, ``quat_*``) as a TCP-to-object transform, object frame,
    metres; ``object_in_gripper`` is 1 exactly where ``outcome == "success"``. Grasps that
    started in collision (never simulated) are kept with label 0 and their outcome in
    ``grasplens/outcome`` (``collisions="mark"``) or left out (``"exclude"``). Rows are in the
    database's order (preshape, hypothesis id). ``object/file`` is the object's file or mesh
    path from ``run.json``'s plan (a built-in shape's name, e.g. ``box``, where it has none);
    ``object/scale`` is 1.0 (grasplens objects are in metres); ``object/mass`` the plan's mass;
    ``object/friction`` and ``object/density`` the run's configuration; ``gripper/type`` the
    grasplens gripper name. ``objects`` limits the export (default: all of the plan's).
    ``progress`` is called as progress(files written, files to write).

    Raises
    ------
    DatabaseError
        ``out_db`` is not a readable database (as :func:`grasplens.database.read`), it holds no
        trial of ``context`` (the message lists its contexts) or of a named object, two
        objects' files differ only in case, ``collisions`` is unknown, or a file cannot be
        written; everything but the last is found before any file is written.
    """
    from grasplens.database.reader import read, read_run_config, read_run_plan

    if collisions not in COLLISION_CHOICES:
        raise DatabaseError(
            f"collisions={collisions!r}; expected one of {', '.join(COLLISION_CHOICES)}"
        )
    config = read_run_config(out_db)
    plan = read_run_plan(out_db)
    frame = read(out_db, filters=[("context", "=", context)])
    if frame.empty:
        known = (plan or {}).get("contexts") or config.get("contexts") or []
        raise DatabaseError(
            f"{str(out_db)!r} holds no trials of context {context!r}; its contexts: "
            f"{', '.join(map(str, known)) or 'none'} (pass one of them to --context)"
        )
    names = sorted(set(frame["object"])) if objects is None else list(objects)
    missing = [o for o in names if o not in set(frame["object"])]
    if missing:
        raise DatabaseError(
            f"{str(out_db)!r} holds no trials of object(s) {missing} in context {context!r}; "
            f"its objects: {', '.join(sorted(set(frame['object'])))}"
        )
    _check_file_names(names, context)
    directory = Path(directory)
    if directory.exists() and not directory.is_dir():
        raise DatabaseError(f"export folder {str(directory)!r} is a file; expected a folder")
    try:
        directory.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise DatabaseError(f"cannot create export folder {str(directory)!r}: {exc}") from exc
    written: list[Path] = []
    if progress:
        progress(0, len(names))
    for obj in names:
        rows = frame[frame["object"] == obj]
        if collisions == "exclude":
            rows = rows[~rows["outcome"].isin(COLLISION_OUTCOMES)]
        object_file, mass = _object_entry(plan, obj)
        n_contacts = rows["n_contacts"].astype("Int64").fillna(-1).to_numpy(dtype=np.int32)
        extra = GrasplensExtra(
            context=context,
            gripper=str(rows["gripper"].iloc[0]) if len(rows) else str(config.get("gripper")),
            hypothesis_id=rows["hypothesis_id"].to_numpy(dtype=np.int64),
            preshape=rows["preshape"].to_numpy(dtype=object),
            outcome=rows["outcome"].to_numpy(dtype=object),
            reason=rows["reason"].fillna("").to_numpy(dtype=object),
            n_contacts=n_contacts,
        )
        path = write_acronym(
            directory / export_file_name(obj, context),
            pose_matrices(rows),
            (rows["outcome"] == "success").to_numpy(),
            object_file=object_file,
            scale=1.0,
            mass=mass,
            friction=config.get("friction"),  # numbers: RunConfig checked them
            density=config.get("density"),
            gripper=extra.gripper,
            extra=extra,
        )
        written.append(path)
        if progress:
            progress(len(written), len(names))
    return written
