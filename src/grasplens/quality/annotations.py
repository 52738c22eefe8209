"""Visual metrics of real grasp images from a hand-made annotation file (JSON).

The file (schema: :func:`annotation_schema`, shipped as ``schemas/annotations.schema.json``,
JSON Schema draft 2020-12) is an object with ``entries`` and optional ``units`` (``"px"``) and
``version``. Each entry has ``image`` (path), ``contacts`` (``[[x, y], ...]`` px, one per
finger, at least one), exactly one of ``contour`` (≥ 3 ``[x, y]`` px polygon vertices) or
``mask`` (path to a binary or grey image: the object is its non-zero pixels), and optional
``com`` (``[x, y]`` px), ``label`` (``"success"``/``"failure"`` or ``true``/``false``), ``id``
(string or integer; default the entry's 0-based index, so ids are strings in the output) and
``x-...`` fields of your own (ignored). Paths are relative to the annotation file's folder.
Pixel coordinates follow OpenCV: x to the right, y down, pixel centres at integers.

From a mask, the contour is the largest external contour (``cv2.findContours``, by area) and
the default centre of mass is the centroid of all non-zero pixels (``cv2.moments``). Without a
mask or ``com``, the centre of mass is the area centroid of ``contour`` (uniform density, as
for a mask). Q3 is in px².

Input limits (module constants, also in the schema): pixel coordinates (contacts, contour,
com) are finite with magnitude below :data:`MAX_COORDINATE` (1e9 px: far beyond any image,
while squares and polygon areas stay far from float64's overflow); an entry has at most
:data:`MAX_CONTACTS` contacts and :data:`MAX_CONTOUR_VERTICES` contour vertices; the file nests
arrays and objects at most :data:`MAX_NESTING` levels deep (an annotation needs 5).

Each entry is validated on its own: a bad entry (including one beyond a limit above) becomes a
row with NaN metrics and an ``error`` that names the entry (index and id) and the field; the
others still get metrics. A missing image file is only a ``warning`` (the metrics need the
contacts and the contour or mask, not the photo); a missing or unreadable mask is an error of
that entry. Only a file that cannot be read, is not JSON, nests deeper than
:data:`MAX_NESTING`, or whose top level breaks the schema raises :class:`AnnotationError`.
This module computes the metrics table (:func:`annotation_metrics`) and writes it; the schema
and limits are :mod:`grasplens.quality.annotation_schema`, reading the file
:mod:`grasplens.quality.annotation_file`, masks :mod:`grasplens.quality.masks` (all importable
from here as before). Not for simulated grasps (use :mod:`grasplens.quality.visual` directly on
projected contacts) nor for drawing on images.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING, Any, BinaryIO

import numpy as np

from grasplens._files import atomic_writer
from grasplens.errors import AnnotationError
from grasplens.quality.annotation_file import AnnotationEntry, AnnotationProblem, load_annotations
from grasplens.quality.annotation_schema import (
    MAX_CONTACTS,
    MAX_CONTOUR_VERTICES,
    MAX_COORDINATE,
    MAX_ENTRIES,
    MAX_JSON_CONTAINERS,
    MAX_NESTING,
    MAX_OUTSIDE_IMAGE,
    SCHEMA_RESOURCE,
    annotation_schema,
)
from grasplens.quality.masks import mask_geometry, read_mask
from grasplens.quality.visual import visual_quality

if TYPE_CHECKING:
    import pandas as pd

# The limits, schema, file reading and masks live in the modules imported above; they stay
# importable from here.
__all__ = [
    "ANNOTATION_COLUMNS",
    "MAX_CONTACTS",
    "MAX_CONTOUR_VERTICES",
    "MAX_COORDINATE",
    "MAX_ENTRIES",
    "MAX_JSON_CONTAINERS",
    "MAX_NESTING",
    "MAX_OUTSIDE_IMAGE",
    "SCHEMA_RESOURCE",
    "AnnotationEntry",
    "AnnotationProblem",
    "annotation_metrics",
    "annotation_schema",
    "load_annotations",
    "mask_geometry",
    "read_mask",
    "write_metrics_table",
]

#: Columns of :func:`annotation_metrics`, in order.
ANNOTATION_COLUMNS: tuple[str, ...] = (
    "id",
    "image",
    "label",
    "q1",
    "q2",
    "q3",
    "n_contacts",
    "com_x",
    "com_y",
    "com_source",
    "reason",
    "error",
    "warning",
)


def _area_centroid(poly: np.ndarray) -> np.ndarray | None:
    """Area centroid of a polygon (any orientation); None when its area is 0."""
    x, y = poly[:, 0], poly[:, 1]
    xn, yn = np.concatenate((x[1:], x[:1])), np.concatenate((y[1:], y[:1]))  # np.roll, faster
    cross = x * yn - xn * y
    area = cross.sum() / 2.0
    scale = float(np.abs(poly - poly.mean(axis=0)).max()) ** 2
    if not np.isfinite(area) or abs(area) <= 1e-12 * max(scale, np.finfo(float).tiny):
        return None
    return np.array([((x + xn) * cross).sum(), ((y + yn) * cross).sum()]) / (6.0 * area)


# --- metrics ---------------------------------------------------------------------------------


def _image_size(path: Path) -> tuple[tuple[int, int] | None, str | None]:
    """((width, height) px of the image file ``path``, None) from its header only, or
    (None, a warning) when the file is missing or its size cannot be read."""
    if not path.is_file():
        return None, f"image file not found: '{path}'"
    from PIL import Image  # matplotlib's dependency; reads the header only

    try:
        with Image.open(path) as image:
            width, height = image.size
    except Exception as exc:  # PIL raises its own, OSError, ValueError, bomb errors
        reason = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
        return None, f"cannot read the size of image file '{path}' ({reason}); not checked"
    return (int(width), int(height)), None


def _outside_image(entry: AnnotationEntry, size: tuple[int, int]) -> str | None:
    """The problem of the first point of ``entry`` (contacts, contour, com) lying farther than
    :data:`MAX_OUTSIDE_IMAGE` of the image's ``size`` (width, height) px outside it, else None."""
    limit = np.array(size, dtype=float) * MAX_OUTSIDE_IMAGE
    high = np.array(size, dtype=float) - 1.0
    fields = {"contacts": entry.contacts, "contour": entry.contour}
    fields["com"] = None if entry.com is None else entry.com.reshape(1, 2)
    for field, points in fields.items():
        if points is None or not len(points):
            continue
        beyond = np.maximum(-points, points - high).max(axis=1)  # px outside, per point
        margin = (np.maximum(-points, points - high) - limit).max(axis=1)
        bad = np.flatnonzero(margin > 0)
        if len(bad):
            i = int(bad[0])
            where = f"{field}[{i}]" if field != "com" else "com"
            point = "[" + ", ".join(f"{v:g}" for v in points[i]) + "]"
            return (
                f"field '{where}': point {point} lies {beyond[i]:,.0f} px outside the "
                f"{size[0]} x {size[1]} px image '{entry.image}'; expected points at most "
                f"{MAX_OUTSIDE_IMAGE:g} of the image's width/height outside it "
                "(MAX_OUTSIDE_IMAGE): is it another image's annotation?"
            )
    return None


def _entry_row(
    entry: AnnotationEntry, sizes: dict[Path, tuple[tuple[int, int] | None, str | None]]
) -> dict[str, Any]:
    """The metrics row of ``entry``; ``sizes`` caches each image's :func:`_image_size`."""
    name = (
        f"entry {entry.index}"
        if entry.id == str(entry.index)
        else f"entry {entry.index} ({entry.id!r})"
    )
    if entry.image_path not in sizes:
        sizes[entry.image_path] = _image_size(entry.image_path)
    size, warning = sizes[entry.image_path]
    row: dict[str, Any] = {"warning": warning}
    outside = None if size is None else _outside_image(entry, size)
    if outside is not None:
        return {**row, "error": f"{name}: {outside}"}
    mask_com: np.ndarray | None
    source: str | None
    if entry.mask_path is not None:
        try:
            contour, mask_com = mask_geometry(read_mask(entry.mask_path))
        except AnnotationError as exc:
            return {**row, "error": f"{name}: field 'mask': {exc}"}
        source = "mask"
    else:
        assert entry.contour is not None  # the schema requires one of them
        contour, mask_com = entry.contour, _area_centroid(entry.contour)
        source = "contour"
    com = entry.com if entry.com is not None else mask_com
    source = "given" if entry.com is not None else (source if com is not None else None)
    q = visual_quality(entry.contacts, com, contour)
    reason = q.reason
    if com is None and reason is not None:
        reason = reason.replace(
            "no centre of mass", "no centre of mass: the contour has zero area; give 'com'"
        )
    return {
        **row,
        "q1": q.q1,
        "q2": q.q2,
        "q3": q.q3,
        "n_contacts": q.n_contacts,
        "com_x": math.nan if com is None else float(com[0]),
        "com_y": math.nan if com is None else float(com[1]),
        "com_source": source,
        "reason": reason,
    }


def annotation_metrics(
    path: str | Path,
    *,
    max_entries: int = MAX_ENTRIES,
    progress: Callable[[int, int], None] | None = None,
) -> pd.DataFrame:
    """Q1, Q2, Q3 (px²) of every entry of an annotation file, one row per entry in file order.

    max_entries : a file with more entries is refused before any is checked (see
    :func:`load_annotations`). progress : called as ``progress(done, total)`` while the entries
    are measured (a few hundred times in all).

    Columns :data:`ANNOTATION_COLUMNS`: id (str), image (as written), label (nullable bool,
    True = success), q1, q2, q3 (px²), n_contacts, com_x, com_y (px, the centre of mass used),
    com_source ("given", "mask", "contour"), reason (why a metric is NaN or degenerate),
    error (None, or why the entry has no metrics: it names the entry and field; a point farther
    than :data:`MAX_OUTSIDE_IMAGE` outside its image is one), warning (e.g. "image file not
    found: ...": the points of such an entry are not checked against the image).

    Raises
    ------
    AnnotationError
        As :func:`load_annotations` (whole-file errors only).
    """
    import pandas as pd

    entries, problems = load_annotations(path, max_entries=max_entries)
    rows: list[tuple[int, dict[str, Any]]] = []
    for p in problems:
        rows.append((p.index, {"id": p.id, "image": p.image, "error": p.message}))
    total = len(entries) + len(problems)
    every = max(1, total // 200)  # a bar redrawn per entry would cost more than the entry
    sizes: dict[Path, tuple[tuple[int, int] | None, str | None]] = {}
    if progress is not None:
        progress(len(problems), total)
    for n, e in enumerate(entries, start=1):
        row = _entry_row(e, sizes)
        rows.append((e.index, {"id": e.id, "image": e.image, "label": e.label, **row}))
        if progress is not None and (n % every == 0 or n == len(entries)):
            progress(len(problems) + n, total)
    rows.sort(key=lambda r: r[0])
    records = [r for _, r in rows]

    def col(name: str, dtype: Any, default: Any) -> pd.Series:
        return pd.Series([r.get(name, default) for r in records], dtype=dtype)

    nan = math.nan
    return pd.DataFrame(
        {
            "id": col("id", object, None),
            "image": col("image", object, None),
            "label": col("label", "boolean", None),
            "q1": col("q1", float, nan),
            "q2": col("q2", float, nan),
            "q3": col("q3", float, nan),
            "n_contacts": col("n_contacts", "Int64", None),
            "com_x": col("com_x", float, nan),
            "com_y": col("com_y", float, nan),
            "com_source": col("com_source", object, None),
            "reason": col("reason", object, None),
            "error": col("error", object, None),
            "warning": col("warning", object, None),
        },
        columns=list(ANNOTATION_COLUMNS),
    )


_WRITERS: dict[str, Callable[[pd.DataFrame, BinaryIO], None]] = {
    ".csv": lambda df, handle: df.to_csv(handle, index=False),
    ".parquet": lambda df, handle: df.to_parquet(handle, index=False),
}


def write_metrics_table(df: pd.DataFrame, path: str | Path) -> Path:
    """Write a metrics table as CSV or Parquet, chosen by the suffix (``.csv``, ``.parquet``).

    Creates missing parent folders; returns the path written.

    Raises
    ------
    AnnotationError
        Another suffix, or the file cannot be written.
    """
    path = Path(path)
    writer = _WRITERS.get(path.suffix.lower())
    if writer is None:
        raise AnnotationError(
            f"cannot write metrics table '{path}': suffix {path.suffix!r} is not one of "
            f"{sorted(_WRITERS)}"
        )
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        with atomic_writer(path) as handle:  # a failed write leaves the old file whole
            writer(df, handle)
    except (OSError, ValueError, ImportError) as exc:
        raise AnnotationError(f"cannot write metrics table '{path}': {exc}") from exc
    return path
