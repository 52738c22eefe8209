"""grasplens._json_shape: the nesting and the number of arrays/objects of a JSON text, scanned
before it is parsed, equal to what parsing builds, in linear time."""

from __future__ import annotations

import json
import time

import pytest

import grasplens._json_shape as json_shape_module
from grasplens._json_shape import JsonShape


def json_shape(text):
    shape = json_shape_module.json_shape(text)
    return shape.depth, shape.containers


@pytest.mark.parametrize(
    "document",
    [
        {"a": [1, [2, {"b": "[[[{"}]], "c": {}},
        ["\\", '"[', '}\\"]', [[[]]]],
        {"deep": [[[[[[["x"]]]]]]], "escaped": 'say "{[" twice \\\\ ['},
    ],
)
def test_the_scan_counts_what_parsing_builds(document, monkeypatch):
    def containers(value):
        if isinstance(value, dict):
            return 1 + sum(containers(v) for v in value.values())
        if isinstance(value, list):
            return 1 + sum(containers(v) for v in value)
        return 0

    def depth(value):
        children = value.values() if isinstance(value, dict) else value
        if isinstance(value, (dict, list)):
            return 1 + max((depth(v) for v in children), default=0)
        return 0

    text = json.dumps(document).encode()
    expected = (depth(document), containers(document))
    assert json_shape(text) == expected
    monkeypatch.setattr(
        json_shape_module, "_SCAN_BYTES", 3
    )  # slices that cut strings' scan results
    assert json_shape(text) == expected


def test_an_unclosed_string_of_escaped_quotes_is_scanned_in_linear_time():
    # Each quote of '"\"\"\"...' used to start a scan of the rest: 8,000 pairs took 1.2 s,
    # a 16 MiB schema.json would have taken days.
    text = b'"' + b'\\"' * 50_000 + b"[[["
    start = time.perf_counter()
    assert json_shape(text) == (0, 0)  # the brackets are inside the unclosed string
    assert time.perf_counter() - start < 2.0
    assert json_shape(b'"abc\n[[]]') == (2, 2)  # a string ends at its line's end at the latest


def test_the_line_where_the_nesting_first_passes_a_limit():
    text = '{"a": [\n[[\n[[]]]]]}'
    assert json_shape_module.json_shape(text, max_nesting=3) == JsonShape(6, 6, 2)
    assert json_shape_module.json_shape(text, max_nesting=5) == JsonShape(6, 6, 3)
    assert json_shape_module.json_shape(text, max_nesting=6).line == 0
    assert json_shape_module.json_shape(text.encode()) == JsonShape(6, 6, 0)  # bytes or str


def test_the_arrays_and_objects_that_open_at_one_depth_are_counted():
    text = '{"entries": [{"a": [1, {}]}, [2], 3, "{[", {}], "units": "px"}'
    assert json_shape_module.json_shape(text, count_depth=3).at_depth == 3  # 3 is no container
    assert json_shape_module.json_shape(text, count_depth=2).at_depth == 1
    assert json_shape_module.json_shape(text).at_depth == 0  # not asked for
