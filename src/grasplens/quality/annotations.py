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

Each entry is validated on its own: a bad entry becomes a row with NaN metrics and an
``error`` that names the entry (index and id) and the field; the others still get metrics. A
missing image file is only a ``warning`` (the metrics need the contacts and the contour or
mask, not the photo); a missing or unreadable mask is an error of that entry. Only a file that
cannot be read, is not JSON, or whose top level breaks the schema raises
:class:`AnnotationError`. Not for simulated grasps (use :mod:`grasplens.quality.visual`
directly on projected contacts) nor for drawing on images.
"""

from __future__ import annotations

import copy
import importlib
import json
import math
import re
from collections.abc import Callable
from dataclasses import dataclass
from functools import lru_cache
from importlib import resources
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from grasplens.errors import AnnotationError
from grasplens.quality.visual import visual_quality

if TYPE_CHECKING:
    import pandas as pd

__all__ = [
    "ANNOTATION_COLUMNS",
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

#: Package resource (relative to ``grasplens.quality``) holding the annotation JSON Schema.
SCHEMA_RESOURCE = "schemas/annotations.schema.json"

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

_LABELS = {"success": True, "failure": False, True: True, False: False}
_EXTENSION = re.compile(r"^x-")


def _require(module: str, pip_name: str) -> Any:
    try:
        return importlib.import_module(module)
    except ImportError as exc:
        raise AnnotationError(
            f"image annotations need {module!r}, which is not installed; `pip install {pip_name}`"
        ) from exc


@lru_cache(maxsize=1)
def _schema() -> dict[str, Any]:
    text = resources.files("grasplens.quality").joinpath(SCHEMA_RESOURCE).read_text("utf-8")
    return json.loads(text)


def annotation_schema() -> dict[str, Any]:
    """The JSON Schema (draft 2020-12) of an annotation file, as a fresh dict."""
    return copy.deepcopy(_schema())


@dataclass(frozen=True, eq=False)
class AnnotationEntry:
    """One valid entry of an annotation file (coordinates in pixels).

    index : 0-based position in ``entries``. id : its ``id`` or ``str(index)``.
    image : the image path as written; image_path : resolved against the file's folder.
    contacts : (n, 2) float, px. contour : (k, 2) float px, or None when a mask is given.
    mask_path : resolved mask path or None. com : (2,) float px or None. label : bool or None.
    """

    index: int
    id: str
    image: str
    image_path: Path
    contacts: np.ndarray
    contour: np.ndarray | None
    mask_path: Path | None
    com: np.ndarray | None
    label: bool | None


@dataclass(frozen=True)
class AnnotationProblem:
    """An entry that failed validation: ``message`` names the entry and the field(s)."""

    index: int
    id: str
    image: str | None
    message: str


# --- messages --------------------------------------------------------------------------------


def _short(value: Any, limit: int = 60) -> str:
    text = json.dumps(value) if not isinstance(value, float) or math.isfinite(value) else "NaN"
    return text if len(text) <= limit else text[: limit - 3] + "..."


def _min_items(e: Any) -> str:
    if len(e.instance) == 0:
        return "[] should be non-empty"
    return (
        f"{_short(e.instance)} has {len(e.instance)} item(s); expected at least {e.validator_value}"
    )


def _one_of(e: Any) -> str:
    keys = [k for k in ("contour", "mask") if isinstance(e.instance, dict) and k in e.instance]
    got = "both" if len(keys) == 2 else "neither"
    return f"give exactly one of 'contour' (polygon) or 'mask' (image path); got {got}"


def _extra(e: Any) -> str:
    known = sorted(e.schema.get("properties", {}))
    return f"unknown field; expected one of {known} (prefix your own fields with 'x-')"


_MESSAGES: dict[str, Callable[[Any], str]] = {
    "minItems": _min_items,
    "maxItems": lambda e: (
        f"{_short(e.instance)} has {len(e.instance)} items; expected at most {e.validator_value}"
    ),
    "type": lambda e: f"{_short(e.instance)} is not of type {e.validator_value!r}",
    "enum": lambda e: f"{_short(e.instance)} is not one of {_short(e.validator_value, 200)}",
    "const": lambda e: f"{_short(e.instance)} should be {_short(e.validator_value)}",
    "minLength": lambda e: f"{_short(e.instance)} should be non-empty",
    "required": lambda e: "is required",
    "oneOf": _one_of,
    "additionalProperties": _extra,
}


def _fields(e: Any, path: list[Any]) -> list[str]:
    """The offending field names (``contacts[0][1]``) of one validation error."""
    base = str(path[0]) + "".join(f"[{p}]" for p in path[1:]) if path else ""
    inst = e.instance if isinstance(e.instance, dict) else {}
    if e.validator == "required":
        names = [k for k in e.validator_value if k not in inst]
    elif e.validator == "additionalProperties":
        known = e.schema.get("properties", {})
        names = [k for k in inst if k not in known and not _EXTENSION.match(k)]
    elif e.validator == "oneOf":
        names = ["contour/mask"]
    else:
        return [base] if base else []
    return [f"{base}.{n}" if base else str(n) for n in names]


def _describe(e: Any, path: list[Any]) -> str:
    text = _MESSAGES.get(e.validator, lambda err: err.message)(e)
    fields = _fields(e, path)
    if not fields:
        return text
    return f"field {', '.join(repr(f) for f in fields)}: {text}"


def _entry_name(index: int, raw: Any) -> tuple[str, str]:
    """(id, "entry 3 ('img_04')") of a raw entry; the id defaults to the index."""
    given = raw.get("id") if isinstance(raw, dict) else None
    if isinstance(given, (str, int)) and not isinstance(given, bool):
        return str(given), f"entry {index} ({str(given)!r})"
    return str(index), f"entry {index}"


# --- loading ---------------------------------------------------------------------------------


def _read_json(path: Path) -> Any:
    try:
        text = path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise AnnotationError(f"cannot read annotation file '{path}': {exc}") from exc
    try:
        return json.loads(text)
    except json.JSONDecodeError as exc:
        raise AnnotationError(
            f"annotation file '{path}' is not valid JSON: {exc.msg} at line {exc.lineno}, "
            f"column {exc.colno}"
        ) from exc


def load_annotations(
    path: str | Path,
) -> tuple[list[AnnotationEntry], list[AnnotationProblem]]:
    """Parse and validate an annotation file, entry by entry.

    path : the JSON file; image and mask paths in it are relative to its folder.

    Returns (entries, problems): the valid entries and one problem per invalid entry, each in
    file order. Files (image, mask) are not opened here.

    Raises
    ------
    AnnotationError
        The file cannot be read, is not JSON (message gives line and column), or its top level
        breaks the schema (not an object, no ``entries`` array, bad ``units``/``version``, an
        unknown top-level key).
    """
    jsonschema = _require("jsonschema", "jsonschema")
    path = Path(path)
    doc = _read_json(path)
    validator = jsonschema.Draft202012Validator(_schema())
    per_entry: dict[int, list[str]] = {}
    top: list[str] = []
    for err in sorted(validator.iter_errors(doc), key=lambda e: list(map(str, e.absolute_path))):
        where = list(err.absolute_path)
        if err.validator == "oneOf" and not isinstance(err.instance, dict):
            continue  # "not an object" is reported by the type check already
        if len(where) >= 2 and where[0] == "entries" and isinstance(where[1], int):
            per_entry.setdefault(where[1], []).append(_describe(err, where[2:]))
        else:
            top.append(_describe(err, where))
    if top:
        raise AnnotationError(
            f"annotation file '{path}' is invalid: {'; '.join(top)}; expected an object "
            "{'entries': [...], 'units': 'px', 'version': ...}"
        )
    entries: list[AnnotationEntry] = []
    problems: list[AnnotationProblem] = []
    seen: dict[str, int] = {}
    folder = path.parent
    for i, raw in enumerate(doc["entries"]):
        ident, name = _entry_name(i, raw)
        image = raw.get("image") if isinstance(raw, dict) else None
        image = image if isinstance(image, str) else None
        messages = per_entry.get(i, [])
        if not messages and ident in seen:
            messages = [f"field 'id': duplicate of entry {seen[ident]}; ids must be unique"]
        if messages:
            problems.append(AnnotationProblem(i, ident, image, f"{name}: {'; '.join(messages)}"))
            continue
        seen[ident] = i
        entries.append(
            AnnotationEntry(
                index=i,
                id=ident,
                image=raw["image"],
                image_path=folder / raw["image"],
                contacts=np.asarray(raw["contacts"], dtype=float).reshape(-1, 2),
                contour=(
                    np.asarray(raw["contour"], dtype=float).reshape(-1, 2)
                    if "contour" in raw
                    else None
                ),
                mask_path=folder / raw["mask"] if "mask" in raw else None,
                com=np.asarray(raw["com"], dtype=float) if "com" in raw else None,
                label=_LABELS[raw["label"]] if "label" in raw else None,
            )
        )
    return entries, problems


# --- masks -----------------------------------------------------------------------------------


def read_mask(path: str | Path) -> np.ndarray:
    """Read a mask image as an (h, w) bool array, True on the object's (non-zero) pixels.

    A colour image counts a pixel as object when any channel is non-zero.

    Raises
    ------
    AnnotationError
        The file is missing or OpenCV cannot decode it.
    """
    cv2 = _require("cv2", "opencv-python-headless")
    path = Path(path)
    if not path.is_file():
        raise AnnotationError(f"mask file not found: '{path}'")
    try:
        data = np.fromfile(path, dtype=np.uint8)  # imdecode also copes with non-ASCII paths
    except OSError as exc:
        raise AnnotationError(f"cannot read mask file '{path}': {exc}") from exc
    img = cv2.imdecode(data, cv2.IMREAD_UNCHANGED) if data.size else None
    if img is None:
        raise AnnotationError(f"cannot decode mask image '{path}'; expected a PNG/JPEG/... image")
    return img != 0 if img.ndim == 2 else (img != 0).any(axis=2)


def mask_geometry(mask: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Contour and centroid of a mask.

    mask : (h, w) array, the object is its non-zero pixels ((h, w, c): any channel non-zero).

    Returns (contour, com): contour (k, 2) float px, the largest external contour by area
    (``cv2.findContours``, ``RETR_EXTERNAL``, ``CHAIN_APPROX_SIMPLE``: the boundary pixel
    centres, straight runs compressed to their ends); com (2,) float px, the centroid of all
    non-zero pixels (``cv2.moments``), ``[x, y]``.

    Raises
    ------
    AnnotationError
        The mask is not 2D/3D or has no non-zero pixel.
    """
    cv2 = _require("cv2", "opencv-python-headless")
    arr = np.asarray(mask)
    if arr.ndim == 3:
        arr = (arr != 0).any(axis=2)
    if arr.ndim != 2:
        raise AnnotationError(f"mask must be an (h, w) image; got shape {arr.shape}")
    binary = (arr != 0).astype(np.uint8)
    if not binary.any():
        raise AnnotationError(f"mask {binary.shape} has no non-zero pixel; expected the object")
    contours, _ = cv2.findContours(binary, cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_SIMPLE)
    largest = max(contours, key=lambda c: (cv2.contourArea(c), len(c)))
    m = cv2.moments(binary, binaryImage=True)
    com = np.array([m["m10"] / m["m00"], m["m01"] / m["m00"]])
    return largest.reshape(-1, 2).astype(float), com


def _area_centroid(poly: np.ndarray) -> np.ndarray | None:
    """Area centroid of a polygon (any orientation); None when its area is 0."""
    x, y = poly[:, 0], poly[:, 1]
    xn, yn = np.roll(x, -1), np.roll(y, -1)
    cross = x * yn - xn * y
    area = cross.sum() / 2.0
    scale = float(np.abs(poly - poly.mean(axis=0)).max()) ** 2
    if not np.isfinite(area) or abs(area) <= 1e-12 * max(scale, np.finfo(float).tiny):
        return None
    return np.array([((x + xn) * cross).sum(), ((y + yn) * cross).sum()]) / (6.0 * area)


# --- metrics ---------------------------------------------------------------------------------


def _entry_row(entry: AnnotationEntry) -> dict[str, Any]:
    name = (
        f"entry {entry.index}"
        if entry.id == str(entry.index)
        else f"entry {entry.index} ({entry.id!r})"
    )
    warning = None if entry.image_path.is_file() else f"image file not found: '{entry.image_path}'"
    row: dict[str, Any] = {"warning": warning}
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


def annotation_metrics(path: str | Path) -> pd.DataFrame:
    """Q1, Q2, Q3 (px²) of every entry of an annotation file, one row per entry in file order.

    Columns :data:`ANNOTATION_COLUMNS`: id (str), image (as written), label (nullable bool,
    True = success), q1, q2, q3 (px²), n_contacts, com_x, com_y (px, the centre of mass used),
    com_source ("given", "mask", "contour"), reason (why a metric is NaN or degenerate),
    error (None, or why the entry has no metrics: it names the entry and field), warning
    (e.g. "image file not found: ...").

    Raises
    ------
    AnnotationError
        As :func:`load_annotations` (whole-file errors only).
    """
    import pandas as pd

    entries, problems = load_annotations(path)
    rows: list[tuple[int, dict[str, Any]]] = []
    for p in problems:
        rows.append((p.index, {"id": p.id, "image": p.image, "error": p.message}))
    for e in entries:
        rows.append((e.index, {"id": e.id, "image": e.image, "label": e.label, **_entry_row(e)}))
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


_WRITERS: dict[str, Callable[[pd.DataFrame, Path], None]] = {
    ".csv": lambda df, p: df.to_csv(p, index=False),
    ".parquet": lambda df, p: df.to_parquet(p, index=False),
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
        writer(df, path)
    except (OSError, ValueError, ImportError) as exc:
        raise AnnotationError(f"cannot write metrics table '{path}': {exc}") from exc
    return path
