"""Export a grasp database as ACRONYM files: one context's trials, one ``.h5`` file per object.

:func:`export_acronym` checks everything it can before it writes (the context and objects are
in the database, every file name is distinct, fits a file system and meets no other context's
export in the folder) and then writes each file with
:func:`grasplens.database.acronym.write_acronym`; :func:`export_file_name` is the file an
object's grasps go to. Not for the file layout or for reading such files
(:mod:`grasplens.database.acronym`).
"""

from __future__ import annotations

import os
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any, Literal
from urllib.parse import quote

import numpy as np

from grasplens.database.acronym import EXTRA_GROUP, GrasplensExtra, write_acronym
from grasplens.errors import DatabaseError
from grasplens.geometry.se3 import quat_to_matrix
from grasplens.outcomes import COLLISION_OUTCOMES

if TYPE_CHECKING:
    import pandas as pd

__all__ = [
    "COLLISION_CHOICES",
    "Collisions",
    "export_acronym",
    "export_file_name",
    "pose_matrices",
]

_MAX_FILE_NAME_BYTES = 255  # the longest file name ext4, APFS and NTFS take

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
    ``urllib.parse.unquote`` gives the name back. The context is percent-encoded the same way
    except for two characters: ``:``, which only a built-in context's name holds, becomes
    ``-``, so built-ins read as they always have (``table:0`` -> ``table-0``), and ``-`` itself
    is encoded (``%2D``: a context file named ``table-0`` -> ``table%2D0``), so two contexts
    never share a file either; ``unquote(part.replace('-', ':'))`` gives the context back.
    """
    return f"{quote(obj, safe='._-')}_{_context_part(context)}.h5"


def _context_part(context: str) -> str:
    # After quote, a '-' can only be the name's own ('%XX' are hex digits), a ':' only the name's.
    return quote(context, safe=":").replace("-", "%2D").replace(":", "-")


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


def _check_folder(directory: Path, names: Sequence[str], context: str) -> None:
    """Refuse to replace a file an export of another context left in ``directory``.

    Names are distinct per object and per context, but ``_`` joins the two parts and may be in
    either (object ``x_free`` in a context file named ``float``, object ``x`` in ``free_float``:
    both ``x_free_float.h5``); an existing file's ``grasplens/context`` tells the two apart.
    A file of the same context is the same object's earlier export, and is replaced.
    """
    for obj in names:
        path = directory / export_file_name(obj, context)
        if path.is_dir():
            raise DatabaseError(
                f"cannot export object {obj!r} to {str(path)!r}: it is a folder; expected a file "
                "name free for the export (export to another --out folder)"
            )
        other = _stored_context(path)
        if other is not None and other != context:
            raise DatabaseError(
                f"cannot export object {obj!r} of context {context!r} to {str(path)!r}: that file "
                f"holds an export of context {other!r}, which it would replace; export to another "
                "--out folder"
            )


def _stored_context(path: Path) -> str | None:
    """The ``grasplens/context`` of an existing export file, None where there is none to read."""
    if not path.is_file():
        return None
    import h5py

    try:
        with h5py.File(path, "r") as f:
            node = f.get(f"{EXTRA_GROUP}/context")
            value = node[()] if isinstance(node, h5py.Dataset) and node.shape == () else None
    except OSError:  # not HDF5 (not an export): replaced like any stale file
        return None
    if isinstance(value, bytes):
        return value.decode("utf-8", errors="replace")
    return value if isinstance(value, str) else None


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
    object has its own file; the context likewise, but ``:`` becomes ``-``, so ``table:0`` is
    ``table-0``, and ``-`` is encoded, so every context has its own files). Row i:
    ``grasps/transforms[i]`` is the TCP pose of trial i (``pos_*``, ``quat_*``) as a
    TCP-to-object transform, object frame, metres; ``object_in_gripper`` is 1 exactly where
    ``outcome == "success"``. Grasps that started in collision (never simulated) are kept with
    label 0 and their outcome in ``grasplens/outcome`` (``collisions="mark"``) or left out
    (``"exclude"``). Rows are in the database's order (preshape, hypothesis id). ``object/file``
    is the object's file or mesh path from ``run.json``'s plan (a built-in shape's name, e.g.
    ``box``, where it has none); ``object/scale`` is 1.0 (grasplens objects are in metres);
    ``object/mass`` the plan's mass; ``object/friction`` and ``object/density`` the run's
    configuration; ``gripper/type`` the grasplens gripper name. ``objects`` limits the export
    (default: all of the plan's).
    ``progress`` is called as progress(files written, files to write).

    Raises
    ------
    DatabaseError
        ``out_db`` is not a readable database (as :func:`grasplens.database.read`), it holds no
        trial of ``context`` (the message lists its contexts) or of a named object, two
        objects' files differ only in case, a file would replace one of another context's
        export in ``directory``, ``collisions`` is unknown, or a file cannot be written;
        everything but the last is found before any file is written.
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
    _check_folder(directory, names, context)  # before mkdir: a refused export leaves no folder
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
