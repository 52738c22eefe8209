"""What an annotation file must look like: its JSON Schema, its input limits, and the messages.

The schema (:func:`annotation_schema`, shipped as ``schemas/annotations.schema.json``, JSON
Schema draft 2020-12) and the limits :data:`MAX_COORDINATE`, :data:`MAX_CONTACTS`,
:data:`MAX_CONTOUR_VERTICES` and :data:`MAX_NESTING` (also written in the schema) are defined
here, with the checks that turn a parsed file into messages naming the field:
:func:`file_problems` for the top level and :func:`entry_problems` for one entry (its sizes
first, so a million-point list is refused before the schema walks it; then the schema; then NaN
coordinates, which the schema cannot see). Not for reading the file (that is
:mod:`grasplens.quality.annotation_file`) nor for metrics (:mod:`grasplens.quality.annotations`).
"""

from __future__ import annotations

import copy
import json
import math
import re
from collections.abc import Callable
from functools import lru_cache
from importlib import resources
from typing import Any

import numpy as np

__all__ = [
    "MAX_ANNOTATION_FILE_BYTES",
    "MAX_CONTACTS",
    "MAX_CONTOUR_VERTICES",
    "MAX_COORDINATE",
    "MAX_ENTRIES",
    "MAX_JSON_CONTAINERS",
    "MAX_NESTING",
    "MAX_OUTSIDE_IMAGE",
    "SCHEMA_RESOURCE",
    "annotation_schema",
    "entry_problems",
    "file_problems",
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
#: Most entries of a file measured by default (about 15 s of work; ``grasplens metrics
#: --max-entries N`` and ``load_annotations(path, max_entries=N)`` raise it): a larger file is
#: refused before any entry is checked. Split a larger collection into several files.
MAX_ENTRIES = 100_000
#: Largest annotation file read: 256 MiB (100,000 entries of 4-vertex contours take 20 MiB).
MAX_ANNOTATION_FILE_BYTES = 256 * 1024**2
#: How far outside its image a point (contact, contour vertex, centre of mass) may lie, as a
#: fraction of the image's width (for x) or height (for y): an outline may leave the frame a
#: little where the object does, but a point half an image away belongs to another image.
MAX_OUTSIDE_IMAGE = 0.5
#: Deepest nesting of JSON arrays/objects in a file (the file's object is level 1; a point
#: ``[x, y]`` of a contact is level 5). Deeper files are refused before parsing.
MAX_NESTING = 64
#: Most JSON arrays and objects in a file (100,000 entries of 4-vertex contours hold about
#: 10^6): a larger file is refused before it is parsed (10^8 empty arrays in 256 MiB would take
#: several GB to build).
MAX_JSON_CONTAINERS = 16_000_000

_EXTENSION = re.compile(r"^x-")


@lru_cache(maxsize=1)
def _schema() -> dict[str, Any]:
    text = resources.files("grasplens.quality").joinpath(SCHEMA_RESOURCE).read_text("utf-8")
    return json.loads(text)


def annotation_schema() -> dict[str, Any]:
    """The JSON Schema (draft 2020-12) of an annotation file, as a fresh dict."""
    return copy.deepcopy(_schema())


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


def file_problems(doc: Any) -> list[str]:
    """The schema's messages for a parsed file's top level, in path order (empty: it conforms).

    ``entries`` is only checked to be an array here; each entry is :func:`entry_problems`.
    Needs jsonschema (imported on first use).
    """
    file_validator, _ = _validators()
    return [
        _describe(err, list(err.absolute_path))
        for err in sorted(
            file_validator.iter_errors(doc), key=lambda e: list(map(str, e.absolute_path))
        )
    ]


_ENTRY_FIELDS = frozenset({"id", "image", "contacts", "contour", "mask", "com", "label"})


def _plainly_valid(raw: Any) -> bool:
    """True when the entry ``raw`` (its sizes already checked) certainly conforms to the schema
    and holds no NaN, checked in plain Python (a fiftieth of jsonschema's time an entry; a test
    checks the two agree). False only means "let the schema look" (and name the fields)."""
    if type(raw) is not dict or not all(k in _ENTRY_FIELDS or _EXTENSION.match(k) for k in raw):
        return False
    image, contacts, label = raw.get("image"), raw.get("contacts"), raw.get("label", True)
    if type(image) is not str or not image or not _plain_points(contacts) or not contacts:
        return False
    if ("contour" in raw) == ("mask" in raw) or type(raw.get("id", "")) not in (str, int):
        return False
    if "contour" in raw and not (_plain_points(raw["contour"]) and len(raw["contour"]) >= 3):
        return False
    if "mask" in raw and (type(raw["mask"]) is not str or not raw["mask"]):
        return False
    if "com" in raw and not _plain_points([raw["com"]]):
        return False
    return type(label) is bool or (type(label) is str and label in ("success", "failure"))


def entry_problems(raw: Any) -> list[str]:
    """Messages for one parsed entry, each naming the field (empty: the entry is valid).

    Its list sizes against :data:`MAX_CONTACTS` and :data:`MAX_CONTOUR_VERTICES` first; if they
    pass, the schema (in path order); if that passes, NaN coordinates. Duplicate ids are the
    file's concern (:func:`grasplens.quality.annotation_file.load_annotations`).
    """
    messages = _size_problems(raw)
    if not messages and _plainly_valid(raw):
        return []
    _, entry_validator = _validators()
    messages = messages or _schema_problems(entry_validator, raw)
    return messages or _non_finite(raw)
