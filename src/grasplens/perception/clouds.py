"""Point-cloud files (PLY, XYZ text, NPY) read into one (n, 3) float array in metres.

Every reader returns the points in the file's own frame and units (metres are assumed, nothing is
rescaled), drops rows with a NaN or infinite coordinate with one :class:`DroppedPointsWarning`
that gives the count, and raises :class:`PerceptionError` naming the file, the offending value
and what was expected. :func:`as_points` is the same check for arrays a caller passes in. Not for
depth images or stereo pairs, nor for meshes (a PLY's faces are ignored; only its vertices count).
"""

from __future__ import annotations

import os
import warnings
import zipfile
from pathlib import Path

import numpy as np

from grasplens.errors import GraspLensWarning, PerceptionError

__all__ = [
    "CLOUD_READERS",
    "DroppedPointsWarning",
    "PerceptionError",
    "as_points",
    "read_cloud",
    "read_npy",
    "read_ply",
    "read_xyz",
]


class DroppedPointsWarning(GraspLensWarning):
    """Points with a NaN or infinite coordinate were dropped from a cloud (the count is given)."""


def as_points(points: object, name: str = "points", *, min_points: int = 1) -> np.ndarray:
    """Check a caller's cloud and return it as a float64 array.

    points : (n, 3) float, metres. Raises :class:`PerceptionError` when the shape is not (n, 3),
    a value is NaN or infinite (drop those rows first; :func:`read_cloud` drops them itself), or
    there are fewer than ``min_points`` rows.
    """
    try:
        arr = np.asarray(points, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise PerceptionError(
            f"{name} cannot be read as numbers ({exc}); expected (n, 3) floats"
        ) from exc
    if arr.ndim != 2 or arr.shape[1] != 3:
        raise PerceptionError(
            f"{name} has shape {arr.shape}; expected (n, 3) coordinates in metres"
        )
    if arr.shape[0] < min_points:
        raise PerceptionError(f"{name} has {arr.shape[0]} points; expected at least {min_points}")
    bad = ~np.isfinite(arr).all(axis=1)
    if bad.any():
        row = int(np.flatnonzero(bad)[0])
        raise PerceptionError(
            f"{name} has {int(bad.sum())} rows with NaN or inf (first: row {row}, "
            f"{arr[row].tolist()}); expected finite coordinates: drop those rows first"
        )
    return arr


def _drop_non_finite(points: np.ndarray, path: Path) -> np.ndarray:
    keep = np.isfinite(points).all(axis=1)
    n_bad = int(points.shape[0] - keep.sum())
    if n_bad and not keep.any():  # one error line, not a warning about dropping them all too
        raise PerceptionError(
            f"cloud '{path}' has no points with finite coordinates (all {n_bad} are NaN or "
            "inf); expected at least one"
        )
    if n_bad:
        warnings.warn(
            f"cloud '{path}': dropped {n_bad} of {points.shape[0]} points with NaN or inf "
            "coordinates",
            DroppedPointsWarning,
            stacklevel=3,
        )
        points = points[keep]
    if points.shape[0] == 0:
        raise PerceptionError(
            f"cloud '{path}' has no points with finite coordinates; expected at least one"
        )
    return np.ascontiguousarray(points, dtype=np.float64)


# PLY scalar type names (both spellings of the format) -> little-endian numpy dtypes.
_PLY_TYPES = {
    "char": "i1",
    "int8": "i1",
    "uchar": "u1",
    "uint8": "u1",
    "short": "<i2",
    "int16": "<i2",
    "ushort": "<u2",
    "uint16": "<u2",
    "int": "<i4",
    "int32": "<i4",
    "uint": "<u4",
    "uint32": "<u4",
    "float": "<f4",
    "float32": "<f4",
    "double": "<f8",
    "float64": "<f8",
}

_PLY_FORMATS = ("ascii", "binary_little_endian")


def _ply_header(data: bytes, path: Path) -> tuple[str, list[tuple[str, int, list[tuple]]], int]:
    """Parse a PLY header: (format, [(element, count, properties)], byte offset of the body)."""
    if not data.startswith(b"ply"):
        raise PerceptionError(
            f"cloud '{path}' starts with {data[:8]!r}; expected a PLY file starting with 'ply'"
        )
    end = data.find(b"end_header")
    if end < 0:
        raise PerceptionError(f"cloud '{path}' has no 'end_header' line; expected a PLY header")
    newline = data.find(b"\n", end)
    body = len(data) if newline < 0 else newline + 1
    fmt = ""
    elements: list[tuple[str, int, list[tuple]]] = []
    lines = data[:end].decode("ascii", errors="replace").splitlines()
    for number, line in enumerate(lines[1:], start=2):
        words = line.split()
        if not words or words[0] in ("comment", "obj_info"):
            continue
        if words[0] == "format":
            fmt = words[1] if len(words) > 1 else ""
            if fmt not in _PLY_FORMATS:
                raise PerceptionError(
                    f"cloud '{path}' has PLY format {fmt!r}; expected one of {_PLY_FORMATS} "
                    "(convert it, e.g. with trimesh or meshlab)"
                )
        elif words[0] == "element" and len(words) == 3:
            try:
                count = int(words[2])
            except ValueError:
                count = -1
            if count < 0:
                raise PerceptionError(
                    f"cloud '{path}' line {number}: element count {words[2]!r}; expected an "
                    "integer >= 0"
                )
            elements.append((words[1], count, []))
        elif words[0] == "property" and elements:
            if len(words) >= 2 and words[1] == "list" and len(words) == 5:
                prop: tuple = ("list", words[4], words[2], words[3])
                types = words[2:4]
            elif len(words) == 3:
                prop = ("scalar", words[2], words[1])
                types = [words[1]]
            else:
                raise PerceptionError(
                    f"cloud '{path}' line {number}: {line!r} is not a PLY property line"
                )
            for t in types:
                if t not in _PLY_TYPES:
                    raise PerceptionError(
                        f"cloud '{path}' line {number}: property type {t!r}; expected one of "
                        f"{sorted(_PLY_TYPES)}"
                    )
            elements[-1][2].append(prop)
        else:
            raise PerceptionError(
                f"cloud '{path}' line {number}: {line!r} is not a PLY header line"
            )
    if not fmt:
        raise PerceptionError(
            f"cloud '{path}' has no 'format' line; expected e.g. 'format ascii 1.0'"
        )
    return fmt, elements, body


def read_ply(path: str | os.PathLike[str]) -> np.ndarray:
    """Read the vertices of a PLY file (ascii or binary little-endian) as points.

    Returns (n, 3) float64, metres, the file's frame: the ``x``, ``y``, ``z`` properties of the
    ``vertex`` element (other properties such as colours or normals, and other elements such as
    faces, are skipped). Rows with NaN or inf are dropped with a :class:`DroppedPointsWarning`.
    """
    path = Path(path)
    try:
        data = path.read_bytes()
    except OSError as exc:
        raise PerceptionError(f"cloud '{path}' cannot be read: {exc.strerror or exc}") from exc
    fmt, elements, offset = _ply_header(data, path)
    names = [e[0] for e in elements]
    if "vertex" not in names:
        raise PerceptionError(
            f"cloud '{path}' has elements {names}; expected a 'vertex' element with x, y, z"
        )
    position = names.index("vertex")
    _, count, props = elements[position]
    prop_names = [p[1] for p in props]
    missing = [axis for axis in "xyz" if axis not in prop_names]
    if missing:
        raise PerceptionError(
            f"cloud '{path}' vertex properties are {prop_names}; expected x, y and z"
        )
    if any(p[0] == "list" for p in props):
        raise PerceptionError(
            f"cloud '{path}' has a list property in its vertex element; expected scalars only"
        )
    columns = [prop_names.index(axis) for axis in "xyz"]
    if fmt == "ascii":
        text = data[offset:].decode("ascii", errors="replace").splitlines()
        # In ascii PLY every element instance is one line, so earlier elements are skipped by
        # counting lines.
        start = sum(e[1] for e in elements[:position])
        rows = text[start : start + count]
        if len(rows) < count:
            raise PerceptionError(
                f"cloud '{path}' ends after {len(rows)} of {count} vertex lines; expected "
                f"{count} (the file is truncated)"
            )
        points = np.empty((count, 3), dtype=np.float64)
        for i, line in enumerate(rows):
            words = line.split()
            if len(words) < len(props):
                raise PerceptionError(
                    f"cloud '{path}' vertex {i} is {line!r}; expected {len(props)} values "
                    f"({' '.join(prop_names)})"
                )
            try:
                points[i] = [float(words[c]) for c in columns]
            except ValueError as exc:
                raise PerceptionError(
                    f"cloud '{path}' vertex {i} is {line!r}; expected numbers ({exc})"
                ) from exc
        return _drop_non_finite(points, path)
    for name, n, earlier in elements[:position]:
        if any(p[0] == "list" for p in earlier):
            raise PerceptionError(
                f"cloud '{path}' has element {name!r} with a list property before its vertices; "
                "expected the vertex element first (re-export the file)"
            )
        offset += n * sum(np.dtype(_PLY_TYPES[p[2]]).itemsize for p in earlier)
    dtype = np.dtype([(f"p{i}", _PLY_TYPES[p[2]]) for i, p in enumerate(props)])
    available = max(len(data) - offset, 0) // dtype.itemsize
    if available < count:
        raise PerceptionError(
            f"cloud '{path}' holds {available} of {count} vertices; expected {count} "
            f"({dtype.itemsize} bytes each; the file is truncated)"
        )
    table = np.frombuffer(data, dtype=dtype, count=count, offset=offset)
    points = np.column_stack([table[f"p{c}"].astype(np.float64) for c in columns])
    return _drop_non_finite(points.reshape(count, 3), path)


def read_xyz(path: str | os.PathLike[str]) -> np.ndarray:
    """Read an XYZ text cloud: one point per line, ``x y z`` (spaces or commas).

    Further columns (colour, normals) are ignored; blank lines and lines starting with ``#``
    are skipped. Returns (n, 3) float64, metres. Rows with NaN or inf are dropped with a
    :class:`DroppedPointsWarning`.
    """
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8", errors="replace")
    except OSError as exc:
        raise PerceptionError(f"cloud '{path}' cannot be read: {exc.strerror or exc}") from exc
    rows: list[list[float]] = []
    for number, line in enumerate(text.splitlines(), start=1):
        stripped = line.strip()
        if not stripped or stripped.startswith("#"):
            continue
        words = stripped.replace(",", " ").split()
        if len(words) < 3:
            raise PerceptionError(
                f"cloud '{path}' line {number} is {stripped!r}; expected 'x y z' (3 numbers)"
            )
        try:
            rows.append([float(w) for w in words[:3]])
        except ValueError as exc:
            raise PerceptionError(
                f"cloud '{path}' line {number} is {stripped!r}; expected 'x y z' numbers ({exc})"
            ) from exc
    if not rows:
        raise PerceptionError(f"cloud '{path}' has no points; expected lines 'x y z'")
    return _drop_non_finite(np.array(rows, dtype=np.float64), path)


def read_npy(path: str | os.PathLike[str]) -> np.ndarray:
    """Read a NumPy ``.npy`` cloud: a numeric (n, 3) array (no pickled objects are loaded).

    Returns (n, 3) float64, metres. Rows with NaN or inf are dropped with a
    :class:`DroppedPointsWarning`.
    """
    path = Path(path)
    try:
        arr = np.load(path, allow_pickle=False)
    except OSError as exc:
        raise PerceptionError(f"cloud '{path}' cannot be read: {exc.strerror or exc}") from exc
    # ValueError: not a .npy header or pickled objects; EOFError: an empty file; BadZipFile:
    # a file starting "PK", which numpy takes for an .npz archive.
    except (ValueError, EOFError, zipfile.BadZipFile) as exc:
        raise PerceptionError(
            f"cloud '{path}' is not a plain numeric .npy array ({exc}); expected an (n, 3) "
            "float array saved with numpy.save"
        ) from exc
    if isinstance(arr, np.lib.npyio.NpzFile):
        arr.close()
        raise PerceptionError(
            f"cloud '{path}' is an .npz archive; expected one (n, 3) array saved with "
            "numpy.save (not numpy.savez)"
        )
    if arr.ndim != 2 or arr.shape[1] != 3:
        raise PerceptionError(f"cloud '{path}' holds shape {arr.shape}; expected (n, 3) points")
    if not (np.issubdtype(arr.dtype, np.floating) or np.issubdtype(arr.dtype, np.integer)):
        raise PerceptionError(
            f"cloud '{path}' holds dtype {arr.dtype}; expected float or integer coordinates"
        )
    if arr.shape[0] == 0:
        raise PerceptionError(f"cloud '{path}' has no points; expected at least one")
    return _drop_non_finite(arr.astype(np.float64), path)


#: File suffix (lower case) -> reader.
CLOUD_READERS = {".ply": read_ply, ".xyz": read_xyz, ".txt": read_xyz, ".npy": read_npy}


def read_cloud(path: str | os.PathLike[str]) -> np.ndarray:
    """Read a point cloud file by its suffix (``.ply``, ``.xyz``/``.txt``, ``.npy``).

    Returns (n, 3) float64, metres, the file's frame; rows with NaN or inf are dropped with a
    :class:`DroppedPointsWarning` giving the count.
    """
    path = Path(path)
    reader = CLOUD_READERS.get(path.suffix.lower())
    if reader is None:
        raise PerceptionError(
            f"cloud '{path}' has suffix {path.suffix!r}; expected one of {sorted(CLOUD_READERS)}"
        )
    if not path.is_file():
        raise PerceptionError(f"cloud '{path}' does not exist; expected a point-cloud file")
    return reader(path)
