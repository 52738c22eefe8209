"""Bad inputs of ``metrics``, ``train`` and ``explain``: each is one ``error:`` line naming the
bad value, and no output is written (see tests/bad_inputs/conftest.py)."""

from __future__ import annotations

import io
import json
import zipfile

import cv2
import numpy as np
import pytest

from tests.bad_inputs.catalogue import GARBAGE, OUT, UNTOUCHED, Case, Files, assert_refused


# ----------------------------------------------------------------------------------- metrics
def _png(width: int, height: int) -> bytes:
    ok, data = cv2.imencode(".png", np.zeros((height, width), dtype=np.uint8))
    assert ok
    return data.tobytes()


_IMAGE = _png(320, 240)
_GOOD_ENTRY = {"id": "g", "image": "img.png", "contacts": [[100, 100], [200, 100], [150, 180]],
               "contour": [[90, 90], [210, 90], [150, 190]], "label": "success"}  # fmt: skip


def _entry(**changes: object) -> dict:
    entry = {**_GOOD_ENTRY, **changes}
    return {k: v for k, v in entry.items() if v is not None}


def _annotations(*entries: object, **top: object) -> str:
    return json.dumps({"entries": list(entries), **top})


def _metrics(
    id: str, text: str | bytes | None, *argv: str, names: tuple[str, ...] = (),
    files: Files | None = None,
) -> Case:  # fmt: skip
    """``metrics {tmp}/a.json --out {tmp}/o ...`` with ``a.json`` holding ``text`` (None: no
    file) beside a 320 x 240 px ``img.png``."""
    given: Files = {"img.png": _IMAGE, **(files or {})}
    if text is not None:
        given["a.json"] = text
    return Case(f"metrics-{id}", ("metrics", "{tmp}/a.json", *OUT, "--no-progress", *argv),
                names=names, untouched=UNTOUCHED, files=given)  # fmt: skip


_NAN = '{"entries": [{"image": "img.png", "contacts": [[NaN, 1]], "contour": [[0,0],[9,0],[0,9]]}]}'

METRICS = [
    _metrics("missing-file", None, names=("a.json",)),
    Case(
        "metrics-folder",
        ("metrics", "{tmp}", *OUT),
        names=("is a directory",),
        untouched=UNTOUCHED,
    ),  # fmt: skip
    _metrics("empty-file", "", names=("a.json", "not valid JSON")),
    _metrics("garbage", GARBAGE, names=("a.json",)),
    _metrics("truncated-json", '{"entries": [', names=("a.json", "line 1")),
    _metrics("top-level-array", "[1, 2]", names=("a.json", "not of type 'object'")),
    _metrics("no-entries-key", '{"units": "px"}', names=("entries", "required")),
    _metrics("entries-not-an-array", '{"entries": {}}', names=("entries",)),
    _metrics("no-entries", '{"entries": []}', names=("has no entries",)),
    _metrics("units-mm", _annotations(_entry(), units="mm"), names=("units", "mm")),
    _metrics("unknown-top-level-key", _annotations(_entry(), extra=1), names=("extra",)),
    _metrics(
        "nested-too-deep",
        '{"entries": ' + "[" * 100 + "]" * 100 + "}",
        names=("101 levels deep", "64"),
    ),  # fmt: skip
    _metrics("entry-not-an-object", _annotations("img.png"), names=("0 of 1", "entry 0")),
    _metrics("no-contacts", _annotations(_entry(contacts=None)), names=("contacts", "required")),
    _metrics("empty-contacts", _annotations(_entry(contacts=[])), names=("contacts", "non-empty")),
    _metrics(
        "contact-not-a-point", _annotations(_entry(contacts=[[1, 2, 3]])), names=("contacts[0]",)
    ),  # fmt: skip
    _metrics(
        "contact-a-string",
        _annotations(_entry(contacts=[["1", 2]])),
        names=("contacts[0][0]", "number"),
    ),  # fmt: skip
    _metrics("nan-contact", _NAN, names=("contacts[0][0]", "NaN")),
    _metrics("infinite-contact", _NAN.replace("NaN", "Infinity"), names=("Infinity",)),
    _metrics("huge-contact", _NAN.replace("NaN", "1e400"), names=("contacts[0][0]",)),
    _metrics(
        "too-many-contacts",
        _annotations(_entry(contacts=[[100, 100]] * 1001)),
        names=("1001 contact points", "1000"),
    ),  # fmt: skip
    _metrics(
        "contour-of-two-points",
        _annotations(_entry(contour=[[0, 0], [1, 1]])),
        names=("contour", "at least 3"),
    ),  # fmt: skip
    _metrics("contour-and-mask", _annotations(_entry(mask="m.png")), names=("contour/mask",)),
    _metrics(
        "neither-contour-nor-mask",
        _annotations(_entry(contour=None)),
        names=("contour/mask", "neither"),
    ),  # fmt: skip
    _metrics(
        "missing-mask",
        _annotations(_entry(contour=None, mask="nosuch.png")),
        names=("mask file not found", "nosuch.png"),
    ),  # fmt: skip
    _metrics(
        "garbage-mask",
        _annotations(_entry(contour=None, mask="m.png")),
        names=("cannot decode mask", "m.png"),
        files={"m.png": GARBAGE},
    ),  # fmt: skip
    _metrics(
        "empty-mask",
        _annotations(_entry(contour=None, mask="m.png")),
        names=("no non-zero pixel",),
        files={"m.png": _png(32, 24)},
    ),  # fmt: skip
    _metrics(
        "contour-far-outside-the-image",
        _annotations(_entry(contour=[[90, 90], [5320, 90], [150, 190]])),
        names=("contour[1]", "[5320, 90]", "5,001 px outside", "320 x 240 px"),
    ),  # fmt: skip
    _metrics(
        "contact-far-outside-the-image",
        _annotations(_entry(contacts=[[100, 100], [100, -900]])),
        names=("contacts[1]", "[100, -900]", "320 x 240 px"),
    ),  # fmt: skip
    _metrics(
        "com-far-outside-the-image",
        _annotations(_entry(com=[-400, 50])),
        names=("com", "[-400, 50]", "320 x 240 px"),
    ),  # fmt: skip
    _metrics("label-maybe", _annotations(_entry(label="maybe")), names=("label", "maybe")),
    _metrics("image-not-a-string", _annotations(_entry(image=3)), names=("image",)),
    _metrics("unknown-entry-field", _annotations(_entry(colour="red")), names=("colour",)),
    _metrics("id-a-list", _annotations(_entry(id=[1])), names=("'id'",)),
    _metrics(
        "all-entries-bad",
        _annotations(_entry(contacts=[]), _entry(contacts=None, id="h")),
        names=("0 of 2 entries", "and 1 more"),
    ),  # fmt: skip
    _metrics(
        "more-entries-than-the-limit",
        _annotations(_entry(id="a"), _entry(id="b")),
        "--max-entries",
        "1",
        names=("2 entries", "at most 1", "--max-entries"),
    ),  # fmt: skip
    _metrics(
        "max-entries-zero",
        _annotations(_entry()),
        "--max-entries",
        "0",
        names=("--max-entries", "0"),
    ),  # fmt: skip
    _metrics(
        "max-entries-negative",
        _annotations(_entry()),
        "--max-entries",
        "-5",
        names=("--max-entries", "-5"),
    ),  # fmt: skip
    _metrics(
        "max-entries-not-a-number",
        _annotations(_entry()),
        "--max-entries",
        "many",
        names=("--max-entries", "many"),
    ),  # fmt: skip
    Case(
        "metrics-out-a-text-file",
        ("metrics", "{tmp}/a.json", "--out", "{tmp}/t.txt"),
        names=("t.txt", ".csv or .parquet"),
        files={"a.json": _annotations(_entry()), "img.png": _IMAGE, "t.txt": "x"},
    ),  # fmt: skip
    _metrics("unknown-option", _annotations(_entry()), "--format", "csv", names=("--format",)),
]


# ------------------------------------------------------------------------------------- train
def _table(rows: int = 40, **columns: object) -> str:
    rng = np.random.default_rng(0)
    q1, q2 = rng.random(rows), rng.random(rows)
    data = {"q1": q1, "q2": q2, "label": (q1 + q2 > 1).astype(int), **columns}
    names = list(data)
    lines = [",".join(names)]
    for i in range(rows):
        values = [data[n][i] if isinstance(data[n], list | np.ndarray) else data[n] for n in names]
        lines.append(",".join(str(v) for v in values))
    return "\n".join(lines) + "\n"


_TABLE = _table()


def _train(id: str, *argv: str, names: tuple[str, ...] = (), files: Files | None = None,
           table: str | None = _TABLE) -> Case:  # fmt: skip
    """``train {tmp}/t.csv --out {tmp}/o ...`` with ``t.csv`` holding ``table``."""
    given: Files = {**({"t.csv": table} if table is not None else {}), **(files or {})}
    return Case(f"train-{id}", ("train", "{tmp}/t.csv", *OUT, "--no-progress", *argv),
                names=names, untouched=UNTOUCHED, files=given)  # fmt: skip


TRAIN = [
    _train("missing-table", table=None, names=("t.csv",)),
    _train("empty-table", table="", names=("t.csv",)),
    _train("garbage-table", table=GARBAGE.decode("latin-1"), names=("t.csv",)),
    _train("no-label-column", table="q1,q2\n0.1,0.2\n0.3,0.4\n", names=("label", "outcome")),
    _train(
        "label-not-an-outcome", table=_TABLE.replace(",1\n", ",yes\n", 1), names=("label 'yes'",)
    ),  # fmt: skip
    _train("one-class-only", table=_table(label=1), names=("at least",)),
    _train("too-few-rows", table=_table(rows=4), names=("at least",)),
    _train("unknown-feature", "--features", "q1,q9", names=("q9",)),
    _train("empty-features", "--features", "", names=("--features",)),
    _train("features-only-commas", "--features", ",,", names=("--features", ",,")),
    _train(
        "non-numeric-feature", "--features", "q1,name", table=_table(name="abc"), names=("name",)
    ),  # fmt: skip
    _train("unknown-model", "--model", "knn", names=("knn", "threshold")),
    _train("one-unknown-model", "--model", "svc,xgb", names=("xgb",)),
    _train("empty-model", "--model", "", names=("--model",)),
    _train("test-size-zero", "--test-size", "0", names=("--test-size", "0")),
    _train("test-size-one", "--test-size", "1", names=("--test-size", "1")),
    _train("test-size-negative", "--test-size", "-0.2", names=("--test-size", "-0.2")),
    _train("test-size-nan", "--test-size", "nan", names=("--test-size", "nan")),
    _train("test-size-text", "--test-size", "half", names=("--test-size", "half")),
    _train("seed-negative", "--seed", "-1", names=("--seed", "-1")),
    _train("seed-huge", "--seed", str(2**32), names=("--seed", str(2**32))),
    _train("seed-text", "--seed", "abc", names=("--seed", "abc")),
    _train("missing-source-folder", "{tmp}/nosuch", names=("nosuch",)),
    _train(
        "folder-not-a-database",
        "{tmp}/empty",
        names=("empty",),
        files={"empty/readme": "no run.json"},
    ),  # fmt: skip
    Case(
        "train-out-is-a-file",
        ("train", "{tmp}/t.csv", "--out", "{tmp}/afile"),
        names=("afile",),
        files={"t.csv": _TABLE, "afile": "x"},
    ),  # fmt: skip
    Case("train-no-out", ("train", "{tmp}/t.csv"), names=("--out",), files={"t.csv": _TABLE}),
    Case(
        "train-no-source",
        ("train", "--out", "{tmp}/o"),
        names=("OUT_OR_TABLE",),
        untouched=UNTOUCHED,
    ),  # fmt: skip
    _train("unknown-option", "--models", "svc", names=("--models",)),
]


# ----------------------------------------------------------------------------------- explain
def _threshold_json() -> str:
    from grasplens.learn.models import make_model
    from grasplens.learn.persistence import threshold_to_dict

    rng = np.random.default_rng(0)
    import pandas as pd

    X = pd.DataFrame(rng.random((40, 2)), columns=["q1", "q2"])
    model = make_model("threshold").fit(X, (X.sum(axis=1) > 1).astype(int))
    return json.dumps(threshold_to_dict(model))


def _zip(members: dict[str, bytes]) -> bytes:
    buffer = io.BytesIO()
    with zipfile.ZipFile(buffer, "w", compression=zipfile.ZIP_DEFLATED) as archive:
        for name, data in members.items():
            archive.writestr(name, data)
    return buffer.getvalue()


_MODEL = _threshold_json()
#: A skops file whose schema.json inflates to 17 MiB of {} (a 17 kB file).
_BOMB = _zip({"schema.json": b"[" + b"{}," * (17 * 1024**2 // 3) + b"{}]"})
#: A skops file whose schema asks to call a function (refused before anything is built).
_CALL = _zip({"schema.json": json.dumps({
    "__class__": "system", "__module__": "os", "__loader__": "FunctionNode", "content": {},
    "protocol": 1, "_skops_version": "0.10"}).encode()})  # fmt: skip


def _explain(id: str, *argv: str, names: tuple[str, ...] = (), files: Files | None = None,
             model: str | bytes | None = _MODEL, model_name: str = "m.json") -> Case:  # fmt: skip
    """``explain {tmp}/t.csv --model {tmp}/<model_name> --all-failures --out {tmp}/o ...``."""
    given: Files = {"t.csv": _TABLE, **({model_name: model} if model is not None else {}),
                    **(files or {})}  # fmt: skip
    argv = argv if any(a in argv for a in ("--grasp", "--no-grasp")) else (*argv, "--all-failures")
    argv = tuple(a for a in argv if a != "--no-grasp")
    return Case(f"explain-{id}", ("explain", "{tmp}/t.csv", "--model", f"{{tmp}}/{model_name}",
                                  *OUT, "--no-progress", *argv),
                names=names, untouched=UNTOUCHED, files=given)  # fmt: skip


EXPLAIN = [
    _explain("no-grasp-nor-all-failures", "--no-grasp", names=("--grasp", "--all-failures")),
    _explain("missing-model", model=None, names=("m.json",)),
    _explain(
        "model-is-a-folder",
        model_name="mf",
        files={"mf/x": "y"},
        model=None,
        names=("mf", "directory"),
    ),  # fmt: skip
    _explain("empty-json-model", model="", names=("m.json", "not valid JSON")),
    _explain("garbage-json-model", model=GARBAGE, names=("m.json",)),
    _explain(
        "json-model-of-another-format", model='{"format": "sklearn/1"}', names=("sklearn/1",)
    ),  # fmt: skip
    _explain(
        "json-model-missing-fields",
        model='{"format": "grasplens.metric_sum_classifier/1"}',
        names=("m.json", "incomplete"),
    ),  # fmt: skip
    _explain(
        "json-model-too-large",
        model="[" + " " * (1024**2) + "]",
        names=("m.json", "1,048,578 bytes"),
    ),  # fmt: skip
    _explain(
        "json-model-nested-too-deep",
        model="[" * 200 + "]" * 200,
        names=("m.json", "200 levels deep"),
    ),  # fmt: skip
    _explain(
        "garbage-skops", model=GARBAGE, model_name="m.skops", names=("m.skops", "not a zip")
    ),  # fmt: skip
    _explain("empty-skops", model=b"", model_name="m.skops", names=("m.skops",)),
    _explain(
        "skops-without-schema",
        model=_zip({"a.npy": b""}),
        model_name="m.skops",
        names=("m.skops", "no schema.json"),
    ),  # fmt: skip
    _explain(
        "skops-zip-bomb",
        model=_BOMB,
        model_name="m.skops",
        names=("m.skops", "schema.json", "17,825,794 bytes", "MAX_SCHEMA_BYTES"),
    ),
    _explain(
        "skops-that-calls-a-function",
        model=_CALL,
        model_name="m.skops",
        names=("m.skops", "os.system", "not allowed"),
    ),  # fmt: skip
    _explain(
        "features-other-than-trained", "--features", "q2,q1", names=("q2,q1", "q1,q2")
    ),  # fmt: skip
    _explain("more-features-than-trained", "--features", "q1,q2,q3", names=("q1,q2,q3",)),
    _explain("unknown-grasp", "--grasp", "t.csv/999", names=("t.csv/999",)),
    _explain("limit-zero", "--limit", "0", names=("--limit", "0")),
    _explain("limit-text", "--limit", "few", names=("--limit", "few")),
    _explain("missing-table", "{tmp}/nosuch.csv", names=("nosuch.csv",)),
    Case(
        "explain-no-model",
        ("explain", "{tmp}/t.csv", "--all-failures", *OUT),
        names=("--model",),
        untouched=UNTOUCHED,
        files={"t.csv": _TABLE},
    ),  # fmt: skip
    _explain("unknown-option", "--models", "x", names=("--models",)),
]

CASES = [*METRICS, *TRAIN, *EXPLAIN]

#: Cases on the catalogue's small finished database ``{db}`` (contexts free_float, table:0).
DATABASE_CASES = [
    Case(
        "train-db-unknown-context",
        ("train", "{db}", "--context", "table:9", *OUT),
        names=("table:9", "free_float"),
        untouched=UNTOUCHED,
    ),  # fmt: skip
    Case(
        "train-db-unknown-feature",
        ("train", "{db}", "--features", "q9", *OUT),
        names=("q9",),
        untouched=UNTOUCHED,
    ),  # fmt: skip
    Case(
        "explain-db-unknown-context",
        (
            "explain",
            "{db}",
            "--model",
            "{tmp}/m.json",
            "--context",
            "shelf:0",
            "--all-failures",
            *OUT,
        ),
        names=("shelf:0",),
        untouched=UNTOUCHED,
        files={"m.json": _MODEL},
    ),  # fmt: skip
]


@pytest.mark.parametrize("case", CASES, ids=[c.id for c in CASES])
def test_refused(case, tmp_path):
    assert_refused(case, tmp_path)


@pytest.mark.parametrize("case", DATABASE_CASES, ids=[c.id for c in DATABASE_CASES])
def test_refused_on_a_database(case, tmp_path, database):
    assert_refused(case, tmp_path, database)
