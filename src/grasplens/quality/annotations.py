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
Not for simulated grasps (use :mod:`grasplens.quality.visual` directly on projected contacts)
nor for drawing on images.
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
    "MAX_CONTACTS",
    "MAX_CONTOUR_VERTICES",
    "MAX_COORDINATE",
    "MAX_NESTING",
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

#: Most contact points in one entry: a grasp has one per finger, a hand a handful; this leaves
#: room for several contacts per finger and keeps the metrics' work trivial.
MAX_CONTACTS = 1000
#: Most vertices of an entry's ``contour``: a polygon traced at every boundary pixel of a
#: 25,000 × 25,000 px object. Larger outlines: simplify them (``cv2.approxPolyDP``) or give a mask.
MAX_CONTOUR_VERTICES = 100_000
#: Pixel coordinates must satisfy ``abs(v) < MAX_COORDINATE`` and be finite.
MAX_COORDINATE = 1e9
_COORDINATE_TEXT = f"{MAX_COORDINATE:.0e}".replace("e+0", "e").replace("e+", "e")  # "1e9"
#: Deepest nesting of JSON arrays/objects in a file (the file's object is level 1; a point
#: ``[x, y]`` of a contact is level 5). Deeper files are refused before parsing.
MAX_NESTING = 64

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
    text = json.dumps(value)  # NaN, Infinity, -Infinity for the non-finite floats
    return text if len(text) <= limit else text[: limit - 3] + "..."


def _out_of_range(e: Any) -> str:
    # Python's json reads Infinity (and 1e400 as inf); the schema's bounds catch it.
    infinite = isinstance(e.instance, float) and math.isinf(e.instance)
    problem = "is not finite" if infinite else "is too large"
    return (
        f"{_short(e.instance)} {problem}; expected pixel coordinates of magnitude below "
        f"{_COORDINATE_TEXT} (MAX_COORDINATE)"
    )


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
    "exclusiveMaximum": _out_of_range,
    "exclusiveMinimum": _out_of_range,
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


# A JSON string, escapes included (the unrolled form is linear, with no backtracking).
_JSON_STRING = re.compile(r'"[^"\\]*(?:\\.[^"\\]*)*"')


def _nesting(text: str) -> tuple[int, int]:
    """(depth, line): the deepest nesting of arrays/objects in JSON ``text`` (brackets inside
    strings do not count) and the line where it first exceeds :data:`MAX_NESTING` (0 if not).

    A scan of the text, so that a file nested 100,000 levels deep is refused before json (and
    later jsonschema, repr) recurse into it. JSON strings hold no raw newline, so replacing each
    by ``""`` keeps line numbers.
    """
    code = np.frombuffer(_JSON_STRING.sub('""', text).encode("utf-8"), dtype=np.uint8)
    where = np.flatnonzero(
        (code == ord("[")) | (code == ord("{")) | (code == ord("]")) | (code == ord("}"))
    )
    if len(where) == 0:
        return 0, 0
    step = np.where((code[where] == ord("[")) | (code[where] == ord("{")), 1, -1)
    depth = np.cumsum(step)
    deepest = int(depth.max())
    if deepest <= MAX_NESTING:
        return deepest, 0
    first = int(where[np.argmax(depth > MAX_NESTING)])
    return deepest, int(np.count_nonzero(code[:first] == ord("\n"))) + 1


def _read_json(path: Path) -> Any:
    try:
        text = path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise AnnotationError(f"cannot read annotation file '{path}': {exc}") from exc
    # Refused before parsing: json, jsonschema and repr all recurse once per level. Within the
    # limit they stay far from Python's recursion limit (jsonschema's depth is the schema's).
    depth, line = _nesting(text)
    if depth > MAX_NESTING:
        raise AnnotationError(
            f"annotation file '{path}' nests arrays/objects {depth} levels deep (beyond "
            f"{MAX_NESTING} at line {line}); expected at most {MAX_NESTING} (MAX_NESTING): an "
            "annotation file's contact points are at level 5"
        )
    try:
        return json.loads(text)
    except json.JSONDecodeError as exc:
        raise AnnotationError(
            f"annotation file '{path}' is not valid JSON: {exc.msg} at line {exc.lineno}, "
            f"column {exc.colno}"
        ) from exc
    except ValueError as exc:  # an integer of more than sys.get_int_max_str_digits() digits
        raise AnnotationError(f"annotation file '{path}' is not valid JSON: {exc}") from exc


@lru_cache(maxsize=1)
def _validators() -> tuple[Any, Any]:
    """(file, entry) validators: the file's top level with ``entries`` only checked to be an
    array, and one entry (``#/$defs/entry``), so each entry's size is checked before the schema
    walks its points."""
    import jsonschema

    schema = _schema()
    top = copy.deepcopy(schema)
    top["properties"]["entries"] = {"type": "array"}
    entry = {"$schema": schema["$schema"], "$defs": schema["$defs"], "$ref": "#/$defs/entry"}
    return jsonschema.Draft202012Validator(top), jsonschema.Draft202012Validator(entry)


# field: (limit, its constant's name, what is counted, the fix), checked before the schema.
_SIZE_LIMITS = {
    "contacts": (
        MAX_CONTACTS,
        "MAX_CONTACTS",
        "contact points",
        "give one point per finger contact (merge a finger's contacts into their centroid)",
    ),
    "contour": (
        MAX_CONTOUR_VERTICES,
        "MAX_CONTOUR_VERTICES",
        "vertices",
        "simplify the polygon (e.g. cv2.approxPolyDP) or give a 'mask'",
    ),
}


def _size_problems(raw: Any) -> list[str]:
    """Messages for an entry's lists beyond :data:`MAX_CONTACTS` or :data:`MAX_CONTOUR_VERTICES`
    (checked first: the schema would walk every point of a million-point list)."""
    if not isinstance(raw, dict):
        return []
    out = []
    for field, (limit, name, what, fix) in _SIZE_LIMITS.items():
        value = raw.get(field)
        if isinstance(value, list) and len(value) > limit:
            out.append(
                f"field {field!r}: {len(value)} {what}; expected at most {limit} ({name}): {fix}"
            )
    return out


def _plain_points(value: Any) -> bool:
    """True when ``value`` is a list of points the schema's ``point`` accepts, checked in plain
    Python (a thirtieth of jsonschema's time a point). False only means "let the schema look"."""
    lim = MAX_COORDINATE
    return isinstance(value, list) and all(
        type(p) is list
        and len(p) == 2
        and type(p[0]) in (int, float)
        and type(p[1]) in (int, float)
        and -lim < p[0] < lim
        and -lim < p[1] < lim
        for p in value
    )


def _schema_view(raw: Any) -> Any:
    """The entry as the schema needs to see it: a ``contacts``/``contour`` list of valid points
    is cut to its first three, since the schema's verdict on it then depends on its length alone
    (at least 1 or 3, checked on the shortened list; at most the limit, checked before)."""
    if not isinstance(raw, dict):
        return raw
    short = {k: raw[k][:3] for k in ("contacts", "contour") if _plain_points(raw.get(k))}
    return {**raw, **short} if short else raw


def _schema_problems(validator: Any, raw: Any) -> list[str]:
    """The schema's messages for one entry, in path order."""
    out = []
    errors = validator.iter_errors(_schema_view(raw))
    for err in sorted(errors, key=lambda e: list(map(str, e.absolute_path))):
        if err.validator == "oneOf" and not isinstance(err.instance, dict):
            continue  # "not an object" is reported by the type check already
        out.append(_describe(err, list(err.absolute_path)))
    return out


def _non_finite(raw: dict[str, Any]) -> list[str]:
    """Messages for NaN coordinates (Python's json reads ``NaN``; the schema cannot refuse it:
    NaN compares false with its bounds, while ±Infinity is out of them)."""
    out = []
    for field in ("contacts", "contour", "com"):
        if field not in raw:
            continue
        values = np.asarray(raw[field], dtype=float)  # numbers below MAX_COORDINATE by now
        bad = np.argwhere(np.isnan(values))
        if len(bad):
            index = "".join(f"[{i}]" for i in bad[0].tolist())
            out.append(
                f"field '{field}{index}': NaN is not a number; expected finite pixel coordinates"
            )
    return out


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
        The file cannot be read, is not JSON (message gives line and column), nests deeper than
        :data:`MAX_NESTING`, or its top level breaks the schema (not an object, no ``entries``
        array, bad ``units``/``version``, an unknown top-level key).
    """
    _require("jsonschema", "jsonschema")
    path = Path(path)
    doc = _read_json(path)
    file_validator, entry_validator = _validators()
    top = [
        _describe(err, list(err.absolute_path))
        for err in sorted(
            file_validator.iter_errors(doc), key=lambda e: list(map(str, e.absolute_path))
        )
    ]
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
        messages = _size_problems(raw) or _schema_problems(entry_validator, raw)
        messages = messages or _non_finite(raw)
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
