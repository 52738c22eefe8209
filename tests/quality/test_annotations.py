"""Annotation files: schema, per-entry errors that name entry and field, masks, tables."""

from __future__ import annotations

import errno
import json
import math
import re
import sys

import cv2
import numpy as np
import pandas as pd
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from jsonschema import Draft202012Validator
from numpy.testing import assert_allclose

from grasplens.errors import AnnotationError
from grasplens.quality.annotations import (
    ANNOTATION_COLUMNS,
    MAX_CONTACTS,
    MAX_CONTOUR_VERTICES,
    MAX_COORDINATE,
    MAX_JSON_CONTAINERS,
    MAX_NESTING,
    annotation_metrics,
    annotation_schema,
    load_annotations,
    mask_geometry,
    read_mask,
    write_metrics_table,
)

SQUARE = [[-5, -5], [15, -5], [15, 15], [-5, 15]]
# Filled right triangle: pixels x, y ≥ 20 with x + y ≤ 100; centroid exactly (40, 40).
TRIANGLE = np.array([[20, 20], [80, 20], [20, 80]], dtype=np.int32)


def write_json(path, doc):
    path.write_text(json.dumps(doc), encoding="utf-8")
    return path


@pytest.fixture
def triangle_mask(tmp_path):
    mask = np.zeros((100, 120), dtype=np.uint8)
    cv2.fillPoly(mask, [TRIANGLE], 255)
    assert cv2.imwrite(str(tmp_path / "mask.png"), mask)
    return tmp_path / "mask.png"


@pytest.fixture
def mixed_file(tmp_path):
    assert cv2.imwrite(str(tmp_path / "img_00.png"), np.zeros((40, 60), dtype=np.uint8))
    entries = [
        {
            "id": "img_00",
            "image": "img_00.png",
            "contacts": [[0, 0], [10, 0], [0, 10]],
            "contour": SQUARE,
            "label": "success",
        },
        {"id": "img_01", "image": "img_01.png", "contour": SQUARE},  # no contacts
        {"id": "img_02", "image": "x.png", "contacts": [[1, 1]], "contour": [[0, 0], [1, 1]]},
        {"id": "img_03", "image": "x.png", "contacts": [[1, "a"]], "contour": SQUARE},
        {"image": "x.png", "contacts": [[1, 1]], "contour": SQUARE, "com": [5, 5], "label": False},
        {"id": "img_05", "image": "x.png", "contacts": [[1, 1]], "mask": "missing.png"},
        {"id": "img_06", "image": "x.png", "contacts": [], "contour": SQUARE},
    ]
    return write_json(tmp_path / "ann.json", {"units": "px", "version": 1, "entries": entries})


def test_schema_is_valid_draft_2020_12_and_accepts_a_good_file(mixed_file):
    schema = annotation_schema()
    Draft202012Validator.check_schema(schema)
    assert schema["$schema"] == "https://json-schema.org/draft/2020-12/schema"
    doc = json.loads(mixed_file.read_text())
    doc["entries"] = [doc["entries"][0], doc["entries"][4]]
    assert list(Draft202012Validator(schema).iter_errors(doc)) == []


def test_bad_entries_name_entry_and_field_and_good_ones_get_metrics(mixed_file):
    df = annotation_metrics(mixed_file)
    assert list(df.columns) == list(ANNOTATION_COLUMNS)
    assert list(df["id"]) == ["img_00", "img_01", "img_02", "img_03", "4", "img_05", "img_06"]
    err = dict(zip(df["id"], df["error"], strict=True))
    assert err["img_01"] == "entry 1 ('img_01'): field 'contacts': is required"
    assert err["img_02"].startswith("entry 2 ('img_02'): field 'contour': ")
    assert "has 2 item(s); expected at least 3" in err["img_02"]
    assert err["img_03"].startswith("entry 3 ('img_03'): field 'contacts[0][1]': ")
    assert "not of type 'number'" in err["img_03"]
    assert err["img_06"] == "entry 6 ('img_06'): field 'contacts': [] should be non-empty"
    assert "entry 5 ('img_05'): field 'mask': mask file not found" in err["img_05"]
    assert "missing.png" in err["img_05"]
    bad = df["error"].notna()
    assert list(bad) == [False, True, True, True, False, True, True]
    assert df.loc[bad, ["q1", "q2", "q3"]].isna().all().all()

    good = df.iloc[0]
    assert good["q1"] == pytest.approx(0.75)  # right isosceles, 10 px legs
    assert good["q3"] == pytest.approx(50.0)  # px²
    # com from the square contour's area centroid (5, 5); contacts' mean (10/3, 10/3).
    assert (good["com_x"], good["com_y"], good["com_source"]) == (5.0, 5.0, "contour")
    d_max = math.hypot(10, 10)
    assert good["q2"] == pytest.approx(1 - math.hypot(5 / 3, 5 / 3) / d_max)
    assert bool(good["label"]) is True and good["warning"] is None
    single = df.iloc[4]
    assert single["error"] is None and single["com_source"] == "given"
    assert single["q1"] != single["q1"] and "distinct contact" in single["reason"]
    assert bool(single["label"]) is False
    assert "image file not found" in single["warning"] and "x.png" in single["warning"]
    assert df["label"].isna().tolist() == [False, True, True, True, False, True, True]


def test_load_annotations_reports_problems_without_stopping(mixed_file):
    entries, problems = load_annotations(mixed_file)
    assert [e.index for e in entries] == [0, 4, 5]
    assert [p.index for p in problems] == [1, 2, 3, 6]
    assert entries[0].contacts.shape == (3, 2) and entries[0].label is True
    assert entries[2].mask_path == mixed_file.parent / "missing.png"


def test_entry_level_messages_for_types_unknown_fields_and_contour_or_mask(tmp_path):
    entries = [
        "not an entry",
        {"image": "a.png", "contacts": [[1, 1]]},
        {"image": "a.png", "contacts": [[1, 1]], "contour": SQUARE, "mask": "m.png"},
        {"image": "a.png", "contacts": [[1, 1]], "contour": SQUARE, "colour": "red", "x-n": 1},
        {"image": "a.png", "contacts": [[1, 1]], "contour": SQUARE, "label": "maybe"},
        {"id": "dup", "image": "a.png", "contacts": [[1, 1]], "contour": SQUARE},
        {"id": "dup", "image": "a.png", "contacts": [[1, 1]], "contour": SQUARE},
    ]
    _, problems = load_annotations(write_json(tmp_path / "a.json", {"entries": entries}))
    msg = {p.index: p.message for p in problems}
    assert msg[0] == "entry 0: \"not an entry\" is not of type 'object'"
    assert msg[1] == (
        "entry 1: field 'contour/mask': give exactly one of 'contour' (polygon) or 'mask' "
        "(image path); got neither"
    )
    assert msg[2].endswith("got both")
    assert msg[3].startswith("entry 3: field 'colour': unknown field") and "x-n" not in msg[3]
    assert msg[4].startswith("entry 4: field 'label': \"maybe\" is not one of")
    assert msg[6] == "entry 6 ('dup'): field 'id': duplicate of entry 5; ids must be unique"
    assert sorted(msg) == [0, 1, 2, 3, 4, 6]


def test_mask_geometry_of_a_filled_triangle(triangle_mask):
    contour, com = mask_geometry(read_mask(triangle_mask))
    assert_allclose(com, [40.0, 40.0], atol=1e-9)
    x, y = contour[:, 0], contour[:, 1]
    area = 0.5 * abs(np.dot(x, np.roll(y, -1)) - np.dot(y, np.roll(x, -1)))
    assert area == pytest.approx(1800.0, abs=1e-9)  # boundary pixel centres: legs of 60 px
    assert_allclose(np.linalg.norm(contour - com, axis=1).max(), math.sqrt(2000), atol=1e-9)


def test_mask_entry_metrics(tmp_path, triangle_mask):
    on_com = [[30, 30], [50, 30], [40, 60]]  # mean (40, 40), the mask centroid
    shifted = [[40, 30], [60, 30], [50, 60]]  # mean (50, 40)
    doc = {
        "entries": [
            {"id": "a", "image": "grasp.png", "contacts": on_com, "mask": "mask.png"},
            {"id": "b", "image": "grasp.png", "contacts": shifted, "mask": "mask.png"},
            {
                "id": "c",
                "image": "grasp.png",
                "contacts": on_com,
                "mask": "mask.png",
                "com": [0, 0],
            },
        ]
    }
    df = annotation_metrics(write_json(tmp_path / "ann.json", doc))
    assert df["error"].isna().all()
    assert_allclose(df[["com_x", "com_y"]].iloc[0], [40, 40], atol=1e-9)
    assert df["com_source"].tolist() == ["mask", "mask", "given"]
    assert df["q2"].iloc[0] == pytest.approx(1.0, abs=1e-9)
    assert df["q2"].iloc[1] == pytest.approx(1 - 10 / math.sqrt(2000), abs=1e-9)
    # With the given com (0, 0) d_max is the far corner (80, 20) or (20, 80): √6800.
    assert df["q2"].iloc[2] == pytest.approx(1 - math.hypot(40, 40) / math.sqrt(6800))
    assert df["q3"].iloc[0] == pytest.approx(0.5 * 20 * 30)


def test_unreadable_mask_and_empty_mask_are_entry_errors(tmp_path):
    (tmp_path / "junk.png").write_bytes(b"not an image")
    cv2.imwrite(str(tmp_path / "blank.png"), np.zeros((10, 10), np.uint8))
    doc = {
        "entries": [
            {"image": "i.png", "contacts": [[1, 1]], "mask": "junk.png"},
            {"image": "i.png", "contacts": [[1, 1]], "mask": "blank.png"},
        ]
    }
    df = annotation_metrics(write_json(tmp_path / "a.json", doc))
    assert df["error"].iloc[0].startswith("entry 0: field 'mask': cannot decode mask image")
    assert "no non-zero pixel" in df["error"].iloc[1]


def test_whole_file_errors_name_the_file(tmp_path):
    with pytest.raises(AnnotationError, match="cannot read annotation file .*nope.json"):
        load_annotations(tmp_path / "nope.json")
    broken = tmp_path / "broken.json"
    broken.write_text('{"entries": [\n  {"image": "a.png",,}\n]}')
    with pytest.raises(AnnotationError, match=r"broken.json' is not valid JSON: .* line 2"):
        load_annotations(broken)
    with pytest.raises(AnnotationError, match=r"top.json' is invalid: .*not of type 'object'"):
        load_annotations(write_json(tmp_path / "top.json", [1, 2]))
    with pytest.raises(AnnotationError, match=r"field 'entries': is required"):
        load_annotations(write_json(tmp_path / "empty.json", {}))
    with pytest.raises(AnnotationError, match=r"field 'units': \"mm\" should be \"px\""):
        load_annotations(write_json(tmp_path / "mm.json", {"units": "mm", "entries": []}))


def test_write_metrics_table_round_trips(tmp_path, mixed_file):
    df = annotation_metrics(mixed_file)
    back = pd.read_parquet(write_metrics_table(df, tmp_path / "out" / "m.parquet"))
    assert back["id"].tolist() == df["id"].tolist()
    assert_allclose(back["q1"], df["q1"])
    csv = pd.read_csv(write_metrics_table(df, tmp_path / "m.CSV"))
    assert_allclose(csv["q3"], df["q3"])
    with pytest.raises(AnnotationError, match=r"suffix '.xlsx' is not one of"):
        write_metrics_table(df, tmp_path / "m.xlsx")


def test_a_missing_validator_package_says_what_to_install(monkeypatch, mixed_file):
    monkeypatch.setitem(sys.modules, "jsonschema", None)  # makes `import jsonschema` fail
    with pytest.raises(
        AnnotationError,
        match=re.escape(
            "image annotations need 'jsonschema', which is not installed; `pip install jsonschema`"
        ),
    ):
        load_annotations(mixed_file)


def test_a_mask_that_fails_to_read_names_the_file(monkeypatch, triangle_mask):
    # An I/O error after the existence check (a file removed meanwhile, a failing disk) cannot
    # be staged for real, so numpy's read is made to fail as the OS would.
    def failing_read(*args, **kwargs):
        raise OSError(errno.EIO, "Input/output error")

    monkeypatch.setattr(np, "fromfile", failing_read)
    with pytest.raises(
        AnnotationError,
        match=re.escape(f"cannot read mask file '{triangle_mask}': [Errno 5] Input/output error"),
    ):
        read_mask(triangle_mask)


def test_mask_geometry_of_a_one_dimensional_array_names_its_shape():
    with pytest.raises(
        AnnotationError, match=re.escape("mask must be an (h, w) image; got shape (5,)")
    ):
        mask_geometry(np.ones(5, dtype=np.uint8))


def test_write_metrics_table_below_a_file_names_the_table(tmp_path, mixed_file):
    (tmp_path / "taken").write_text("a file, not a folder")
    path = tmp_path / "taken" / "m.csv"
    with pytest.raises(AnnotationError, match=re.escape(f"cannot write metrics table '{path}': ")):
        write_metrics_table(annotation_metrics(mixed_file), path)


# --- input limits ------------------------------------------------------------------------------

GOOD = {"id": "good", "image": "g.png", "contacts": [[0, 0], [10, 0], [0, 10]], "contour": SQUARE}


def _entry(ident, **fields):
    return {"id": ident, "image": f"{ident}.png", "contacts": [[1, 1], [5, 1]], **fields}


def _assert_good_row(row):
    # The right isosceles triangle of 10 px legs in the square: the values by hand, as above.
    assert row["error"] is None
    assert row["q1"] == pytest.approx(0.75, abs=1e-12)
    assert row["q3"] == pytest.approx(50.0, abs=1e-12)
    assert row["q2"] == pytest.approx(1 - math.hypot(5 / 3, 5 / 3) / math.hypot(10, 10))


def test_out_of_range_and_non_finite_coordinates_are_entry_errors(tmp_path):
    limit = "expected pixel coordinates of magnitude below 1e9 (MAX_COORDINATE)"
    entries = [
        GOOD,
        {**_entry("big"), "contacts": [[1, 1], [1e200, 0]], "contour": SQUARE},
        {**_entry("poly"), "contour": [[0, 0], [1, 0], [0, -1e200]]},
        {**_entry("edge"), "contour": SQUARE, "com": [5, 1e9]},  # the bound is exclusive
        {**_entry("inf"), "contour": SQUARE, "com": "@INF@"},
        {**_entry("nan"), "contacts": [[1, 1], [2, "@NAN@"]], "contour": SQUARE},
        {**_entry("int"), "contacts": [[1, "@INT@"]], "contour": SQUARE},
        {**GOOD, "id": "also good", "contour": [[-5, -5], [15, -5], [15, 15], [-5, 999999999.5]]},
    ]
    # NaN, Infinity and a 400-digit integer are what Python's json reads but json.dumps won't write.
    text = json.dumps({"entries": entries})
    text = text.replace('"@INF@"', "[1, -Infinity]").replace('"@NAN@"', "NaN")
    text = text.replace('"@INT@"', "1" + "0" * 400)
    (tmp_path / "a.json").write_text(text)
    df = annotation_metrics(tmp_path / "a.json")
    err = dict(zip(df["id"], df["error"], strict=True))
    assert err["big"] == f"entry 1 ('big'): field 'contacts[1][0]': 1e+200 is too large; {limit}"
    assert err["poly"] == f"entry 2 ('poly'): field 'contour[2][1]': -1e+200 is too large; {limit}"
    assert err["edge"] == f"entry 3 ('edge'): field 'com[1]': 1000000000.0 is too large; {limit}"
    assert err["inf"] == f"entry 4 ('inf'): field 'com[1]': -Infinity is not finite; {limit}"
    assert err["nan"] == (
        "entry 5 ('nan'): field 'contacts[1][1]': NaN is not a number; expected finite pixel "
        "coordinates"
    )
    assert err["int"].startswith("entry 6 ('int'): field 'contacts[0][1]': 1000000000000")
    assert err["int"].endswith(f"... is too large; {limit}")
    assert df.loc[df["error"].notna(), ["q1", "q2", "q3"]].isna().all().all()
    # The rest of the batch still gets its metrics.
    _assert_good_row(df.iloc[0])
    assert df.iloc[7]["error"] is None and df.iloc[7]["q1"] == pytest.approx(0.75)


def test_entries_beyond_the_contact_and_vertex_limits_are_entry_errors(tmp_path):
    # Regular polygons: radius 400 px with MAX_CONTACTS vertices, 500 px with one vertex more
    # than MAX_CONTOUR_VERTICES.
    turn = np.linspace(0, 2 * np.pi, MAX_CONTACTS, endpoint=False)
    regular = (np.c_[np.cos(turn), np.sin(turn)] * 400).tolist()
    many = [*regular, [0, 0]]
    circle = np.linspace(0, 2 * np.pi, MAX_CONTOUR_VERTICES + 1, endpoint=False)
    ring = (np.c_[np.cos(circle), np.sin(circle)] * 500).tolist()
    entries = [
        {**_entry("many"), "contacts": many, "contour": SQUARE},
        GOOD,
        {**_entry("ring"), "contour": ring},
        {**_entry("at limit"), "contacts": regular, "contour": ring[:-1]},
    ]
    df = annotation_metrics(write_json(tmp_path / "a.json", {"entries": entries}))
    assert df["error"].iloc[0] == (
        f"entry 0 ('many'): field 'contacts': {MAX_CONTACTS + 1} contact points; expected at most "
        f"{MAX_CONTACTS} (MAX_CONTACTS): give one point per finger contact (merge a finger's "
        "contacts into their centroid)"
    )
    assert df["error"].iloc[2] == (
        f"entry 2 ('ring'): field 'contour': {MAX_CONTOUR_VERTICES + 1} vertices; expected at "
        f"most {MAX_CONTOUR_VERTICES} (MAX_CONTOUR_VERTICES): simplify the polygon (e.g. "
        "cv2.approxPolyDP) or give a 'mask'"
    )
    _assert_good_row(df.iloc[1])
    at_limit = df.iloc[3]
    assert at_limit["error"] is None and at_limit["n_contacts"] == MAX_CONTACTS
    assert at_limit["q1"] == pytest.approx(1.0, abs=1e-9)
    n = MAX_CONTACTS
    assert at_limit["q3"] == pytest.approx(n / 2 * 400**2 * math.sin(2 * math.pi / n), rel=1e-12)
    assert at_limit["q2"] == pytest.approx(1.0, abs=1e-9)  # both centred on the origin
    assert MAX_CONTACTS >= 20  # a hand's fingers with several contacts each


def test_the_schema_states_the_input_limits():
    defs = annotation_schema()["$defs"]
    props = defs["entry"]["properties"]
    assert props["contacts"]["maxItems"] == MAX_CONTACTS
    assert props["contour"]["maxItems"] == MAX_CONTOUR_VERTICES
    coord = defs["point"]["items"]
    assert (coord["exclusiveMinimum"], coord["exclusiveMaximum"]) == (
        -MAX_COORDINATE,
        MAX_COORDINATE,
    )
    assert MAX_COORDINATE**2 * MAX_CONTOUR_VERTICES < np.finfo(float).max  # sums never overflow


def _nested(depth):
    return "[" * depth + "]" * depth


def test_a_file_nested_too_deep_is_refused_in_one_line_naming_the_file(tmp_path):
    path = tmp_path / "a.json"
    ok = '{"image": "i.png", "contacts": [[1, 1]], "contour": [[0, 0], [1, 0], [0, 1]]'
    path.write_text('{"entries": [\n' + ok + ', "x-deep": ' + _nested(100_000) + "}\n]}")
    message = (
        f"annotation file '{path}' nests arrays/objects 100003 levels deep (beyond 64 at line 2); "
        "expected at most 64 (MAX_NESTING): an annotation file's contact points are at level 5"
    )
    with pytest.raises(AnnotationError, match=re.escape(message)):
        annotation_metrics(path)
    assert MAX_NESTING == 64
    # One level beyond the limit is refused; brackets inside strings are text, not nesting.
    path.write_text('{"entries": [' + ok + ', "x-deep": ' + _nested(MAX_NESTING - 2) + "}]}")
    with pytest.raises(AnnotationError, match=r"nests arrays/objects 65 levels deep"):
        load_annotations(path)
    path.write_text('{"entries": [' + ok + ', "x-s": "\\"' + "[" * 10_000 + '"}]}')
    assert load_annotations(path)[1] == []


def test_a_file_of_unclosed_escaped_quotes_is_refused_in_linear_time(tmp_path):
    # Each quote of '"\\"\\"...' used to start a scan of the rest of the file: this 100 kB file
    # took about a minute before its JSON error; the brackets after the open string still count
    # on their own line.
    import time

    path = tmp_path / "a.json"
    path.write_text('{"entries": ["' + '\\"' * 50_000 + "\n" + _nested(100) + "]}")
    start = time.perf_counter()
    with pytest.raises(
        AnnotationError, match=r"nests arrays/objects 102 levels deep \(beyond 64 at line 2\)"
    ):
        load_annotations(path)
    assert time.perf_counter() - start < 2.0


def test_a_file_of_too_many_arrays_is_refused_before_parsing(tmp_path, monkeypatch):
    import grasplens._json_shape as json_shape_module
    import grasplens.quality.annotation_file as annotation_file

    monkeypatch.setattr(json_shape_module, "_SCAN_BYTES", 7)  # counted across slices
    monkeypatch.setattr(annotation_file, "MAX_JSON_CONTAINERS", 1000)
    path = tmp_path / "a.json"
    path.write_text('{"entries": [' + ",".join(["[]"] * 999) + "]}")
    message = f"annotation file '{path}' holds 1,001 arrays/objects; expected at most 1,000"
    with pytest.raises(AnnotationError, match=re.escape(message)):
        load_annotations(path)
    assert MAX_JSON_CONTAINERS == 16_000_000


def test_nesting_up_to_the_limit_is_validated_entry_by_entry(tmp_path):
    # At the deepest nesting a file may have, in every field the schema checks, jsonschema and
    # the messages (repr, json.dumps) stay far from Python's recursion limit.
    inner = MAX_NESTING - 3  # the file's object, `entries` and the entry hold the field
    deep = json.loads(_nested(inner))
    fields = ["contacts", "contour", "com", "label", "id", "image", "mask"]
    entries = [GOOD] + [
        {"image": "i.png", "contacts": [[1, 1]], "contour": SQUARE, field: deep} for field in fields
    ]
    entries.append({**GOOD, "id": "x", "x-deep": deep})
    path = write_json(tmp_path / "a.json", {"version": deep, "entries": entries})
    with pytest.raises(AnnotationError, match=r"field 'version': \[\[\[.*not of type"):
        load_annotations(path)
    path = write_json(tmp_path / "a.json", {"entries": entries})
    df = annotation_metrics(path)
    for i, field in enumerate(fields, start=1):
        message = df["error"].iloc[i]
        assert message.startswith(f"entry {i}: ") and f"field '{field}" in message, message
    _assert_good_row(df.iloc[0])
    _assert_good_row(df.iloc[-1])  # user extensions may nest as deep as the file may


@pytest.mark.skipif(
    not hasattr(sys, "get_int_max_str_digits"), reason="Python without the int digit limit"
)
def test_an_integer_too_long_to_read_is_a_file_error(tmp_path):
    path = tmp_path / "a.json"
    path.write_text('{"entries": [{"image": "i.png", "contacts": [[1, ' + "9" * 5000 + "]]}]}")
    with pytest.raises(
        AnnotationError,
        match=re.escape(f"annotation file '{path}' is not valid JSON: Exceeds the limit (4300 "),
    ):
        load_annotations(path)


def test_a_metrics_table_that_fails_to_write_leaves_the_old_file_whole(tmp_path):
    import pandas as pd

    from grasplens.errors import AnnotationError
    from grasplens.quality import write_metrics_table

    path = tmp_path / "metrics.parquet"
    write_metrics_table(pd.DataFrame({"q1": [0.5]}), path)
    before = path.read_bytes()
    unwritable = pd.DataFrame({"q1": [1, "a"]})  # mixed types: no Parquet column type for it
    with pytest.raises(AnnotationError, match="cannot write metrics table"):
        write_metrics_table(unwritable, path)
    assert path.read_bytes() == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["metrics.parquet"]  # no temp file left


# ------------------------------------------------------------------ limits (issue 22)
def _entries(n, **extra):
    return [{"image": "img.png", "contacts": [[10, 10], [30, 10]], "contour": SQUARE, **extra}
            for _ in range(n)]  # fmt: skip


def test_a_file_of_more_entries_than_the_limit_is_refused_before_any_is_checked(tmp_path):
    from grasplens.quality.annotation_schema import MAX_ENTRIES

    assert MAX_ENTRIES == 100_000
    entries = _entries(11)
    entries[3] = "not even an object"  # never checked: the count is refused first
    path = write_json(tmp_path / "a.json", {"entries": entries})
    with pytest.raises(AnnotationError) as err:
        load_annotations(path, max_entries=10)
    assert f"'{path}' has 11 entries; expected at most 10" in str(err.value)
    assert "--max-entries" in str(err.value)
    assert len(load_annotations(path, max_entries=11)[0]) == 10


def test_a_file_larger_than_the_size_limit_is_refused_unread(tmp_path, monkeypatch):
    import grasplens.quality.annotation_file as annotation_file

    monkeypatch.setattr(annotation_file, "MAX_ANNOTATION_FILE_BYTES", 50)
    path = write_json(tmp_path / "a.json", {"entries": _entries(2)})
    size = path.stat().st_size
    with pytest.raises(AnnotationError, match=rf"is {size:,} bytes; expected at most 50 "):
        load_annotations(path)


def test_a_folder_given_as_the_annotation_file_says_so(tmp_path):
    with pytest.raises(AnnotationError, match="is a folder; expected a JSON file"):
        load_annotations(tmp_path)


@pytest.mark.parametrize(
    ("field", "value", "where", "point", "beyond"),
    [
        ("contour", [[0, 0], [5319, 10], [0, 100]], "contour[1]", "[5319, 10]", "5,000"),
        ("contacts", [[10, 10], [10, -200]], "contacts[1]", "[10, -200]", "200"),
        ("com", [-170, 50], "com", "[-170, 50]", "170"),
    ],
)
def test_a_point_far_outside_its_image_is_an_error_naming_the_entry_point_and_size(
    field, value, where, point, beyond, tmp_path
):
    assert cv2.imwrite(str(tmp_path / "img.png"), np.zeros((240, 320), dtype=np.uint8))
    entries = _entries(2)
    entries[1][field] = value
    df = annotation_metrics(write_json(tmp_path / "a.json", {"entries": entries}))
    assert df["error"].iloc[0] is None and df["q1"].notna().iloc[0]
    message = df["error"].iloc[1]
    assert message.startswith(f"entry 1: field '{where}': point {point} lies {beyond} px ")
    assert "outside the 320 x 240 px image 'img.png'" in message


def test_points_a_little_outside_the_image_are_measured(tmp_path):
    """An outline may leave the frame where the object does (up to half the image's size)."""
    assert cv2.imwrite(str(tmp_path / "img.png"), np.zeros((240, 320), dtype=np.uint8))
    entries = _entries(1, com=[-150, 100])
    entries[0]["contour"] = [[-100, 0], [470, 0], [100, 350]]
    df = annotation_metrics(write_json(tmp_path / "a.json", {"entries": entries}))
    assert df["error"].iloc[0] is None and df["warning"].iloc[0] is None


def test_an_unreadable_image_is_a_warning_and_its_points_are_not_checked(tmp_path):
    (tmp_path / "img.png").write_bytes(b"not an image")
    entries = _entries(1)
    entries[0]["contour"] = [[0, 0], [9000, 0], [0, 9000]]
    df = annotation_metrics(write_json(tmp_path / "a.json", {"entries": entries}))
    assert df["error"].iloc[0] is None
    assert "cannot read the size of image file" in df["warning"].iloc[0]


def test_measuring_reports_progress_up_to_every_entry(tmp_path):
    entries = _entries(450)
    entries[7] = {"image": "img.png"}  # a bad entry counts as done at once
    calls = []
    annotation_metrics(write_json(tmp_path / "a.json", {"entries": entries}),
                       progress=lambda done, total: calls.append((done, total)))  # fmt: skip
    assert calls[0] == (1, 450) and calls[-1] == (450, 450)
    assert [d for d, _ in calls] == sorted(d for d, _ in calls) and 3 <= len(calls) <= 250


_GOOD = st.lists(st.one_of(st.integers(-100, 100), st.floats(-1e3, 1e3)), min_size=2, max_size=2)
_ODD = st.sampled_from([
    None, 1, "p", [], {}, [1], [1, 2, 3], [float("nan"), 1], [1e9, 0], [0, -1e9], [True, 1],
    ["1", 2], [float("inf"), 0], "", 0, True, [[1, 2]], "success", -1,
])  # fmt: skip
_FIELDS = ("image", "contacts", "contour", "mask", "com", "label", "id", "x-mine", "other")


@st.composite
def _entries_near_valid(draw):
    """A valid entry (contour or mask, optional com, label, id) with 0 to 2 fields changed to
    odd values, added or removed: about half are valid."""
    raw = {"image": "a.png", "contacts": draw(st.lists(_GOOD, min_size=1, max_size=3))}
    if draw(st.booleans()):
        raw["contour"] = draw(st.lists(_GOOD, min_size=3, max_size=5))
    else:
        raw["mask"] = "m.png"
    optional = {
        "com": _GOOD,
        "label": st.sampled_from(["success", "failure", True, False]),
        "id": st.one_of(st.integers(), st.text(max_size=2)),
    }
    for key, value in optional.items():
        if draw(st.booleans()):
            raw[key] = draw(value)
    for _ in range(draw(st.integers(0, 2))):
        key = draw(st.sampled_from(_FIELDS))
        if draw(st.booleans()) and key in raw:
            del raw[key]
        elif key in ("contacts", "contour") and key in raw and draw(st.booleans()):
            points = list(raw[key])
            points[draw(st.integers(0, len(points) - 1))] = draw(_ODD)
            raw[key] = points
        else:
            raw[key] = draw(_ODD)
    return raw


@given(raw=_entries_near_valid())
@settings(max_examples=500, deadline=None)
def test_the_fast_check_of_an_entry_agrees_with_the_schema(raw):
    """An entry the plain-Python check accepts is one the schema accepts, with no NaN (the
    others go to the schema, which names their fields)."""
    from grasplens.quality.annotation_schema import _plainly_valid, _schema, _validators

    if _plainly_valid(raw):
        entry_schema = {"$defs": _schema()["$defs"], "$ref": "#/$defs/entry"}
        assert list(Draft202012Validator(entry_schema).iter_errors(raw)) == []
        _, validator = _validators()
        assert list(validator.iter_errors(raw)) == []
        assert not np.isnan(np.asarray(raw["contacts"], dtype=float)).any()


def test_too_many_entries_are_counted_in_the_text_and_refused_before_it_is_parsed(
    tmp_path, monkeypatch
):
    import json as json_module
    import types

    import grasplens.quality.annotation_file as annotation_file

    path = write_json(tmp_path / "a.json", {"entries": _entries(12), "units": "px"})

    def never(*args, **kwargs):
        raise AssertionError("the file was parsed")

    parser = types.SimpleNamespace(loads=never, JSONDecodeError=json_module.JSONDecodeError)
    monkeypatch.setattr(annotation_file, "json", parser)
    with pytest.raises(AnnotationError, match=rf"'{re.escape(str(path))}' has 12 entries; "
                       "expected at most 10"):  # fmt: skip
        load_annotations(path, max_entries=10)
    monkeypatch.setattr(annotation_file, "json", json_module)
    assert len(load_annotations(path, max_entries=12)[0]) == 12
