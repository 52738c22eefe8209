"""How deep a JSON text nests and how many arrays and objects it holds, known before parsing it.

Every reader of a JSON file a user receives (model files, annotation files) checks these before
``json`` (and later jsonschema) recurse into the text or build it: a file nested 100,000 levels
deep, or one megabyte of ``[]`` that parses into millions of lists, is refused in one line.
Not for validating JSON: a text that passes is parsed as usual and may still be malformed.
"""

from __future__ import annotations

import re
from dataclasses import dataclass

import numpy as np

__all__ = ["JsonShape", "json_shape"]

# A JSON string, escapes included; one left open ends at the line's end (JSON strings hold no
# raw newline, so line numbers are kept) or the text's, so every quote starts a match and the
# scan stays linear (with a closing quote required, each quote of '"\\"\\"\\"...' rescanned the
# rest of the text: 8,000 pairs took 1.3 s, a 200 kB file minutes).
_JSON_STRING = re.compile(rb'"[^"\\\n]*(?:\\[^\n][^"\\\n]*)*(?:"|\\?(?=\n)|\\?\Z)')
#: Bytes scanned at a time (the scan's arrays take about 20 times this; whole, 64 MiB of "[]"
#: took 1.7 GB).
_SCAN_BYTES = 4 * 1024**2
#: +1 for the bytes that open an array/object, -1 for those that close one, else 0.
_BRACKET_STEP = np.zeros(256, dtype=np.int8)
_BRACKET_STEP[[ord("["), ord("{")]] = 1
_BRACKET_STEP[[ord("]"), ord("}")]] = -1


@dataclass(frozen=True)
class JsonShape:
    """depth: the deepest nesting of arrays/objects; containers: how many there are; line: the
    line where the nesting first exceeds the ``max_nesting`` asked for (0 if it does not);
    at_depth: how many arrays/objects open at the ``count_depth`` asked for (the top level is
    depth 1: the entries of ``{"entries": [{...}, ...]}`` are at depth 3)."""

    depth: int
    containers: int
    line: int = 0
    at_depth: int = 0


def json_shape(
    data: bytes | str, max_nesting: int | None = None, count_depth: int | None = None
) -> JsonShape:
    """The :class:`JsonShape` of the JSON text ``data`` (brackets inside strings do not count),
    from a linear scan of its bytes in slices of :data:`_SCAN_BYTES`."""
    raw = data.encode("utf-8") if isinstance(data, str) else data
    code = _JSON_STRING.sub(b'""', raw)
    deepest = depth = containers = line = at_depth = 0
    for start in range(0, len(code), _SCAN_BYTES):
        chunk = np.frombuffer(code, dtype=np.uint8, count=min(_SCAN_BYTES, len(code) - start),
                              offset=start)  # fmt: skip
        step = _BRACKET_STEP[chunk]
        where = np.flatnonzero(step)
        if len(where) == 0:
            continue
        levels = depth + np.cumsum(step[where], dtype=np.int64)
        if max_nesting is not None and not line and levels.max() > max_nesting:
            first = start + int(where[np.argmax(levels > max_nesting)])
            line = code.count(b"\n", 0, first) + 1
        opens = step[where] > 0
        if count_depth is not None:
            at_depth += int(np.count_nonzero(opens & (levels == count_depth)))
        deepest, depth = max(deepest, int(levels.max())), int(levels[-1])
        containers += int(np.count_nonzero(opens))
    return JsonShape(deepest, containers, line, at_depth)
