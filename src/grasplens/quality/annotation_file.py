"""Reading an annotation file into valid entries and per-entry problems.

:func:`load_annotations` reads the JSON file (refusing, before parsing, one nested deeper than
:data:`~grasplens.quality.annotation_schema.MAX_NESTING`), checks its top level and then each
entry on its own against :mod:`grasplens.quality.annotation_schema`, and returns the valid
entries as :class:`AnnotationEntry` values (pixel arrays, paths resolved against the file's
folder) and the others as :class:`AnnotationProblem` messages naming the entry and the field.
Only whole-file problems raise. Not for opening images or masks (:mod:`grasplens.quality.masks`)
nor for computing metrics (:mod:`grasplens.quality.annotations`).
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from grasplens._files import size_beyond
from grasplens._json_shape import json_shape
from grasplens.errors import AnnotationError
from grasplens.quality._optional import require
from grasplens.quality.annotation_schema import (
    MAX_ANNOTATION_FILE_BYTES,
    MAX_ENTRIES,
    MAX_JSON_CONTAINERS,
    MAX_NESTING,
    entry_problems,
    file_problems,
)

__all__ = ["AnnotationEntry", "AnnotationProblem", "load_annotations"]

#: Where an entry of ``{"entries": [{...}, ...]}`` opens: depth 3 (the top-level object is 1).
_ENTRY_DEPTH = 3
_LABELS = {"success": True, "failure": False, True: True, False: False}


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


def _entry_name(index: int, raw: Any) -> tuple[str, str]:
    """(id, "entry 3 ('img_04')") of a raw entry; the id defaults to the index."""
    given = raw.get("id") if isinstance(raw, dict) else None
    if isinstance(given, (str, int)) and not isinstance(given, bool):
        return str(given), f"entry {index} ({str(given)!r})"
    return str(index), f"entry {index}"


def _read_json(path: Path, max_entries: int) -> Any:
    """The parsed file, after its size, nesting, arrays/objects and entries (those that are
    objects, counted in the text) were found within their limits."""
    if path.is_dir():
        raise AnnotationError(f"annotation file '{path}' is a folder; expected a JSON file")
    size = size_beyond(path, MAX_ANNOTATION_FILE_BYTES)
    if size is not None:
        raise AnnotationError(
            f"annotation file '{path}' is {size:,} bytes; expected at most "
            f"{MAX_ANNOTATION_FILE_BYTES:,} (MAX_ANNOTATION_FILE_BYTES): split it into several "
            "files"
        )
    try:
        text = path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise AnnotationError(f"cannot read annotation file '{path}': {exc}") from exc
    # Refused before parsing: json, jsonschema and repr all recurse once per level. Within the
    # limit they stay far from Python's recursion limit (jsonschema's depth is the schema's).
    shape = json_shape(text, MAX_NESTING, count_depth=_ENTRY_DEPTH)
    depth, line, containers = shape.depth, shape.line, shape.containers
    if depth > MAX_NESTING:
        raise AnnotationError(
            f"annotation file '{path}' nests arrays/objects {depth} levels deep (beyond "
            f"{MAX_NESTING} at line {line}); expected at most {MAX_NESTING} (MAX_NESTING): an "
            "annotation file's contact points are at level 5"
        )
    if containers > MAX_JSON_CONTAINERS:
        raise AnnotationError(
            f"annotation file '{path}' holds {containers:,} arrays/objects; expected at most "
            f"{MAX_JSON_CONTAINERS:,} (MAX_JSON_CONTAINERS; an entry with a 4-vertex contour "
            "holds about 10): split it into several files"
        )
    if shape.at_depth > max_entries:  # the entries that are objects, counted unparsed
        _too_many(path, shape.at_depth, max_entries)
    try:
        return json.loads(text)
    except json.JSONDecodeError as exc:
        raise AnnotationError(
            f"annotation file '{path}' is not valid JSON: {exc.msg} at line {exc.lineno}, "
            f"column {exc.colno}"
        ) from exc
    except ValueError as exc:  # an integer of more than sys.get_int_max_str_digits() digits
        raise AnnotationError(f"annotation file '{path}' is not valid JSON: {exc}") from exc


def _too_many(path: Path, n: int, max_entries: int) -> None:
    raise AnnotationError(
        f"annotation file '{path}' has {n:,} entries; expected at most {max_entries:,}: split "
        "the file, or raise the limit (grasplens metrics --max-entries N; about 15 s of work "
        "per 100,000 entries)"
    )


def load_annotations(
    path: str | Path, *, max_entries: int = MAX_ENTRIES
) -> tuple[list[AnnotationEntry], list[AnnotationProblem]]:
    """Parse and validate an annotation file, entry by entry.

    path : the JSON file; image and mask paths in it are relative to its folder.
    max_entries : a file with more entries is refused before any is checked
        (:data:`~grasplens.quality.annotation_schema.MAX_ENTRIES` by default).

    Returns (entries, problems): the valid entries and one problem per invalid entry, each in
    file order. Files (image, mask) are not opened here.

    Raises
    ------
    AnnotationError
        The file cannot be read, is larger than :data:`MAX_ANNOTATION_FILE_BYTES`, is not JSON
        (message gives line and column), nests deeper than :data:`MAX_NESTING`, its top level
        breaks the schema (not an object, no ``entries`` array, bad ``units``/``version``, an
        unknown top-level key), or it has more than ``max_entries`` entries.
    """
    require("jsonschema", "jsonschema")
    path = Path(path)
    doc = _read_json(path, max_entries)
    top = file_problems(doc)
    if top:
        raise AnnotationError(
            f"annotation file '{path}' is invalid: {'; '.join(top)}; expected an object "
            "{'entries': [...], 'units': 'px', 'version': ...}"
        )
    if len(doc["entries"]) > max_entries:  # entries that are not objects were not counted
        _too_many(path, len(doc["entries"]), max_entries)
    entries: list[AnnotationEntry] = []
    problems: list[AnnotationProblem] = []
    seen: dict[str, int] = {}
    folder = path.parent
    for i, raw in enumerate(doc["entries"]):
        ident, name = _entry_name(i, raw)
        image = raw.get("image") if isinstance(raw, dict) else None
        image = image if isinstance(image, str) else None
        messages = entry_problems(raw)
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
