"""Saving and loading models: skops files checked against an exact allowlist before anything in
them is built, JSON for the metric sum."""

from __future__ import annotations

import io
import itertools
import json
import re
import signal
import subprocess
import sys
import zipfile
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import skops.io as sio
from skops import __version__ as sio_version

from grasplens.cli import main
from grasplens.errors import LearnError
from grasplens.learn.evaluation import train_and_evaluate
from grasplens.learn.models import MODELS, make_model
from grasplens.learn.persistence import (
    ALLOWED_NODES,
    ALLOWED_TYPES,
    load_model,
    model_file_nodes,
    save_model,
    save_threshold_json,
)
from grasplens.learn.pipeline import training_table


@pytest.fixture(scope="module")
def data():
    rng = np.random.default_rng(1)
    X = pd.DataFrame(rng.random((50, 2)), columns=["q1", "q2"])
    y = ((X["q1"] + X["q2"] + 0.2 * rng.standard_normal(50)) > 1.0).astype(int).to_numpy()
    return X, y


@pytest.mark.parametrize("name", sorted(MODELS))
def test_skops_round_trip_predicts_the_same(name, data, tmp_path):
    X, y = data
    model = make_model(name).fit(X, y)
    loaded = load_model(save_model(model, tmp_path / f"{name}.skops"))
    np.testing.assert_array_equal(loaded.predict(X), model.predict(X))
    np.testing.assert_array_equal(loaded.predict_proba(X), model.predict_proba(X))


def test_json_round_trip_predicts_the_same(data, tmp_path):
    X, y = data
    model = make_model("threshold").fit(X, y)
    path = save_model(model, tmp_path / "threshold.json")
    doc = json.loads(path.read_text())
    assert doc["threshold"] == model.threshold_ and doc["features_added"] == ["q1", "q2"]
    loaded = load_model(path)
    np.testing.assert_array_equal(loaded.predict(X), model.predict(X))
    np.testing.assert_array_equal(loaded.predict_proba(X), model.predict_proba(X))


def test_json_of_another_model_raises(data, tmp_path):
    X, y = data
    with pytest.raises(LearnError, match="only a fitted MetricSumClassifier"):
        save_threshold_json(make_model("dt").fit(X, y), tmp_path / "dt.json")


def test_json_of_wrong_format_raises(tmp_path):
    path = tmp_path / "other.json"
    path.write_text(json.dumps({"format": "something/1"}))
    with pytest.raises(LearnError, match="format 'something/1'"):
        load_model(path)


class Foreign:
    """A type outside the allowlist (defined in a test module)."""


def _refusal(path, name: str, loader: str) -> str:
    return re.escape(
        f"model file '{path}' contains type '{name}' (skops {loader}), which is not allowed in a "
        "grasplens model; only the classes `grasplens train` writes are (see "
        "grasplens.learn.persistence.ALLOWED_NODES)"
    )


def test_untrusted_types_are_refused(tmp_path):
    path = tmp_path / "foreign.skops"
    sio.dump({"model": Foreign()}, path)
    with pytest.raises(LearnError, match=_refusal(path, f"{__name__}.Foreign", "ObjectNode")):
        load_model(path)


# ---------------------------------------------------------------- what `grasplens train` writes
FEATURES = ("q1", "q2", "q3")


@pytest.fixture(scope="module")
def trained(tmp_path_factory) -> tuple[Path, pd.DataFrame]:
    """The folder `grasplens train --model all` writes for a small synthetic table, and the
    table's feature columns, (80, 3) float."""
    folder = tmp_path_factory.mktemp("train")
    rng = np.random.default_rng(7)
    X = pd.DataFrame(rng.random((80, 3)), columns=list(FEATURES))
    label = (X.sum(axis=1) + 0.3 * rng.standard_normal(80)) > 1.5
    table = folder / "metrics.csv"
    X.assign(label=label.astype(int)).to_csv(table, index_label="id")
    argv = ["train", str(table), "--features", ",".join(FEATURES), "--model", "all"]
    assert main([*argv, "--out", str(folder / "models")]) == 0
    return folder / "models", X


def test_train_writes_a_skops_file_for_every_model(trained):
    models, _ = trained
    assert sorted(p.stem for p in models.glob("*.skops")) == sorted(MODELS)


@pytest.mark.parametrize("name", sorted(MODELS))
def test_every_model_train_writes_uses_only_allowed_types(name, trained):
    path = trained[0] / f"{name}.skops"
    assert set(sio.get_untrusted_types(file=path)) <= ALLOWED_TYPES
    assert all(type_ in ALLOWED_NODES.get(loader, ()) for loader, type_ in model_file_nodes(path))


def test_the_allowlist_is_exactly_what_train_writes(trained):
    # Nothing in ALLOWED_NODES that no model needs: each entry widens what a file may build.
    used = set().union(*(model_file_nodes(p) for p in trained[0].glob("*.skops")))
    allowed = {(loader, t) for loader, types in ALLOWED_NODES.items() for t in types}
    assert used == allowed


@pytest.fixture(scope="module")
def refit(trained):
    """The models `train` fitted, fitted again in memory the same way (same split and seed)."""
    table = training_table([trained[0].parent / "metrics.csv"], FEATURES)
    return train_and_evaluate(table, FEATURES, label="label", models=sorted(MODELS)).models


@pytest.mark.parametrize("name", sorted(MODELS))
def test_every_model_train_writes_loads_and_predicts_like_the_fitted_one(name, trained, refit):
    models, X = trained
    loaded = load_model(models / f"{name}.skops")
    assert type(loaded) is type(refit[name])
    np.testing.assert_array_equal(loaded.predict(X), refit[name].predict(X))
    np.testing.assert_array_equal(loaded.predict_proba(X), refit[name].predict_proba(X))


# --------------------------------------------------------------------- crafted, malicious files
with zipfile.ZipFile(io.BytesIO(sio.dumps(0))) as _archive:  # what this skops writes
    PROTOCOL = json.loads(_archive.read("schema.json"))["protocol"]
RUNSTRING = "numpy.testing._private.utils.runstring"  # exec(code, namespace)
SUBPROCESS = "sklearn.utils._testing.assert_run_python_script_without_output"  # runs a script
_ids = itertools.count(1)


def _node(loader: str, qualname: str, **fields) -> dict:
    module, _, name = qualname.rpartition(".")
    return {"__class__": name, "__module__": module, "__loader__": loader, **fields,
            "__id__": next(_ids)}  # fmt: skip


def _json(value) -> dict:
    return _node("JsonNode", "builtins.str", content=json.dumps(value), is_json=True)


def _tuple(*items: dict) -> dict:
    return _node("TupleNode", "builtins.tuple", content=list(items))


def _empty_dict() -> dict:
    return _node("DictNode", "builtins.dict", content={},
                 key_types=_node("ListNode", "builtins.list", content=[]))  # fmt: skip


def _reduce(qualname: str, *args: dict) -> dict:
    """A node skops builds by calling ``qualname(*args)``."""
    return _node("ConstructorFromReduceNode", qualname, content=_tuple(*args))


def _write_skops(path: Path, root: dict, others: dict[str, bytes] | None = None) -> Path:
    schema = {**root, "protocol": PROTOCOL, "_skops_version": sio_version}
    with zipfile.ZipFile(path, "w") as archive:
        archive.writestr("schema.json", json.dumps(schema))
        for member, content in (others or {}).items():
            archive.writestr(member, content)
    return path


def _write_marker(marker: Path) -> str:
    return f"open({str(marker)!r}, 'w').write('code ran')"


def _crafted(kind: str, marker: Path) -> dict:
    return {
        "runstring": lambda: _reduce(RUNSTRING, _json(_write_marker(marker)), _empty_dict()),
        "subprocess": lambda: _reduce(SUBPROCESS, _json(_write_marker(marker))),
    }[kind]()


@pytest.mark.parametrize(("kind", "name"), [("runstring", RUNSTRING), ("subprocess", SUBPROCESS)])
def test_a_file_that_calls_a_function_is_refused_and_runs_nothing(kind, name, tmp_path):
    marker = tmp_path / "marker"
    path = _write_skops(tmp_path / f"{kind}.skops", _crafted(kind, marker))
    with pytest.raises(LearnError, match=_refusal(path, name, "ConstructorFromReduceNode")) as err:
        load_model(path)
    assert "\n" not in str(err.value)
    assert not marker.exists()


def test_a_call_hidden_inside_a_real_model_is_refused_and_runs_nothing(trained, tmp_path):
    marker = tmp_path / "marker"
    good = trained[0] / "dt.skops"
    bad = tmp_path / "dt-with-a-payload.skops"
    with zipfile.ZipFile(good) as src:
        schema = json.loads(src.read("schema.json"))
        arrays = {m: src.read(m) for m in src.namelist() if m != "schema.json"}
    schema["content"]["content"]["max_depth"] = _crafted("runstring", marker)
    _write_skops(bad, schema, arrays)
    with pytest.raises(LearnError, match=_refusal(bad, RUNSTRING, "ConstructorFromReduceNode")):
        load_model(bad)
    assert not marker.exists()


@pytest.mark.parametrize(
    ("node", "name", "loader"),
    [
        # a function, even one that is only imported, never called
        (_node("FunctionNode", RUNSTRING), RUNSTRING, "FunctionNode"),
        # an allowed class, but built by calling it with arguments from the file
        (_reduce("sklearn.pipeline.Pipeline", _json([])), "sklearn.pipeline.Pipeline",
         "ConstructorFromReduceNode"),
        # a bound method of an allowed class
        (_node("MethodNode", "sklearn.pipeline.Pipeline", content={
            "func": "fit", "obj": _node("ObjectNode", "sklearn.pipeline.Pipeline")}),
         "sklearn.pipeline.Pipeline", "MethodNode"),
        (_node("OperatorFuncNode", "operator.attrgetter", attrs=_tuple(_json("x"))),
         "operator.attrgetter", "OperatorFuncNode"),
        # scikit-learn's tree loader calls its class: only Tree may use it
        (_node("TreeNode", RUNSTRING, content=_empty_dict(), __reduce__={"args": _tuple()}),
         RUNSTRING, "TreeNode"),
        # names that are not strings cannot match an allowed one
        ({**_node("ObjectNode", "sklearn.pipeline.Pipeline"), "__module__": ["sklearn"]},
         "['sklearn'].'Pipeline'", "ObjectNode"),
    ],
    ids=["function", "reduce-allowed-class", "method", "operator", "tree-loader", "non-string"],
)  # fmt: skip
def test_every_node_outside_the_allowlist_is_refused(node, name, loader, tmp_path):
    path = _write_skops(tmp_path / "crafted.skops", node)
    with pytest.raises(LearnError, match=_refusal(path, name, loader)):
        load_model(path)


def test_several_refused_types_name_the_first_and_count_the_rest(tmp_path):
    root = _tuple(_node("FunctionNode", "builtins.exec"), _node("FunctionNode", "os.system"))
    path = _write_skops(tmp_path / "two.skops", root)
    with pytest.raises(
        LearnError, match=re.escape("'builtins.exec' (skops FunctionNode) (and 1 more)")
    ):
        load_model(path)


def test_explain_refuses_a_crafted_model_in_one_line(trained, tmp_path, capsys):
    marker = tmp_path / "marker"
    path = _write_skops(tmp_path / "crafted.skops", _crafted("runstring", marker))
    capsys.readouterr()
    table = trained[0].parent / "metrics.csv"
    argv = ["explain", str(table), "--model", str(path), "--features", ",".join(FEATURES)]
    code = main([*argv, "--all-failures", "--out", str(tmp_path / "why")])
    err = capsys.readouterr().err.strip().splitlines()
    assert code != 0
    assert len(err) == 1 and err[0].startswith(f"error: model file '{path}' contains type "), err
    assert f"'{RUNSTRING}'" in err[0]
    assert not marker.exists()


# -------------------------------------------------------------------------- files that are broken
def test_unreadable_file_raises(tmp_path):
    path = tmp_path / "broken.skops"
    path.write_bytes(b"not a zip")
    with pytest.raises(
        LearnError,
        match=re.escape(f"model file '{path}' is not a readable skops model file (not a zip"),
    ):
        load_model(path)


@pytest.mark.parametrize(
    ("schema", "reason"),
    [
        (None, "no schema.json inside"),
        (b'{"__loader__": ', "schema.json is not valid JSON: "),
        (b"\xff\xfe", "schema.json is not valid JSON: "),
        (b"[1, 2]", "schema.json holds no skops object"),
        (b"[" * 100_000 + b"]" * 100_000, "schema.json nests arrays/objects 100,000 levels deep"),
    ],
    ids=["no-schema", "truncated-json", "not-utf8", "not-an-object", "nested-too-deep"],
)
def test_a_zip_without_a_valid_schema_names_the_file(schema, reason, tmp_path):
    path = tmp_path / "odd.skops"
    with zipfile.ZipFile(path, "w") as archive:
        archive.writestr("other.txt", "hello")
        if schema is not None:
            archive.writestr("schema.json", schema)
    with pytest.raises(
        LearnError,
        match=re.escape(f"model file '{path}' is not a readable skops model file ({reason}"),
    ) as err:
        load_model(path)
    assert "\n" not in str(err.value)


def test_a_missing_model_file_names_the_file(tmp_path):
    path = tmp_path / "absent.skops"
    with pytest.raises(LearnError, match=re.escape(f"cannot read model file '{path}': ")):
        load_model(path)


@pytest.mark.parametrize(
    ("name", "message"),
    [
        ("dt.skops", "cannot save DecisionTreeClassifier to '{path}': "),
        ("threshold.json", "cannot write '{path}': "),
    ],
)
def test_saving_below_a_file_names_the_path(name, message, data, tmp_path):
    X, y = data
    (tmp_path / "taken").write_text("a file, not a folder")
    path = tmp_path / "taken" / name
    model = make_model(name.split(".")[0]).fit(X, y)
    with pytest.raises(
        LearnError, match=re.escape(message.format(path=path)) + ".*Not a directory"
    ):
        save_model(model, path)


def test_a_skops_file_with_a_truncated_array_cannot_be_loaded(data, tmp_path):
    X, y = data
    good = save_model(make_model("dt").fit(X, y), tmp_path / "dt.skops")
    bad = tmp_path / "truncated.skops"
    # The schema still reads (so the type check passes); the arrays it refers to do not.
    with zipfile.ZipFile(good) as src, zipfile.ZipFile(bad, "w") as dst:
        for member in src.namelist():
            content = src.read(member)
            dst.writestr(member, content[:20] if member.endswith(".npy") else content)
    with pytest.raises(LearnError, match=re.escape(f"cannot load model from '{bad}': ")):
        load_model(bad)


def test_json_without_the_fitted_fields_names_the_file_and_the_missing_field(tmp_path):
    path = tmp_path / "half.json"
    path.write_text(json.dumps({"format": "grasplens.metric_sum_classifier/1", "features": None}))
    with pytest.raises(
        LearnError,
        match=re.escape(f"'{path}': metric-sum classifier document is incomplete or malformed: ")
        + re.escape("KeyError('classes'); expected the fields threshold_to_dict writes"),
    ):
        load_model(path)


@pytest.mark.parametrize("broken", ["truncated", "folder"])
def test_unreadable_threshold_json_names_the_file(broken, tmp_path):
    path = tmp_path / "threshold.json"
    if broken == "folder":
        path.mkdir()
    else:
        path.write_text('{"format": ')
    with pytest.raises(LearnError, match=re.escape(f"metric-sum classifier JSON '{path}' ")):
        load_model(path)


_SAVE_UNDER_A_FILE_SIZE_LIMIT = """
import resource, signal, sys
import numpy as np, pandas as pd
from grasplens.errors import LearnError
from grasplens.learn.models import make_model
from grasplens.learn.persistence import save_model

name, path = sys.argv[1], sys.argv[2]
rng = np.random.default_rng(3)
X = pd.DataFrame(rng.random((200, 2)), columns=["q1", "q2"])
model = make_model(name).fit(X, (X.sum(axis=1) > 1.0).astype(int))
# Every write past 200 bytes fails (EFBIG) as on a full disk; the old file is larger than that.
signal.signal(signal.SIGXFSZ, signal.SIG_IGN)
resource.setrlimit(resource.RLIMIT_FSIZE, (200, resource.RLIM_INFINITY))
try:
    save_model(model, path)
except LearnError as exc:
    print(exc)
    sys.exit(3)
"""


@pytest.mark.skipif(not hasattr(signal, "SIGXFSZ"), reason="needs RLIMIT_FSIZE (POSIX)")
@pytest.mark.parametrize("name", ["dt.skops", "threshold.json"])
def test_a_save_that_fails_mid_write_keeps_the_previous_model_whole(name, data, tmp_path):
    X, y = data
    path = save_model(make_model(name.split(".")[0]).fit(X, y), tmp_path / name)
    before = path.read_bytes()
    assert len(before) > 200
    child = subprocess.run(
        [sys.executable, "-c", _SAVE_UNDER_A_FILE_SIZE_LIMIT, name.split(".")[0], str(path)],
        capture_output=True, text=True, timeout=300,
    )  # fmt: skip
    assert child.returncode == 3, child.stderr
    assert f"'{path}'" in child.stdout and "File too large" in child.stdout
    assert path.read_bytes() == before
    assert [p.name for p in tmp_path.iterdir()] == [name]  # the temp file was removed


# ----------------------------------------------------------------- untrusted sizes (issue 22)
def _zip_with(path, members):
    with zipfile.ZipFile(path, "w", compression=zipfile.ZIP_DEFLATED) as archive:
        for name, data in members.items():
            archive.writestr(name, data)
    return path


def test_a_schema_that_inflates_beyond_the_limit_is_refused_unparsed(tmp_path):
    from grasplens.learn.limits import MAX_SCHEMA_BYTES

    bomb = b"[" + b"{}," * (MAX_SCHEMA_BYTES // 3 + 1) + b"{}]"  # 16 MiB of {} in 16 KiB
    path = _zip_with(tmp_path / "bomb.skops", {"schema.json": bomb})
    assert path.stat().st_size < 100_000
    with pytest.raises(LearnError) as err:
        load_model(path)
    message = str(err.value)
    assert f"model file '{path}'" in message and "member 'schema.json'" in message
    assert f"{len(bomb):,} bytes" in message and "MAX_SCHEMA_BYTES" in message
    assert f"{MAX_SCHEMA_BYTES:,} bytes" in message


def test_a_schema_of_millions_of_objects_within_the_size_limit_is_refused_unparsed(tmp_path):
    from grasplens.learn.limits import MAX_JSON_CONTAINERS

    schema = b'{"__loader__": "ObjectNode", "x": [' + b"{}," * MAX_JSON_CONTAINERS + b"{}]}"
    path = _zip_with(tmp_path / "many.skops", {"schema.json": schema})
    with pytest.raises(LearnError, match=r"holds 4,000,003 arrays/objects; expected at most"):
        load_model(path)


def test_an_archive_of_too_many_members_is_refused(tmp_path, monkeypatch):
    import grasplens.learn.limits as limits

    monkeypatch.setattr(limits, "MAX_ZIP_MEMBERS", 20)
    path = _zip_with(tmp_path / "many.skops", {f"{i}.npy": b"" for i in range(21)})
    with pytest.raises(LearnError, match=r"zip archive of 21 members; expected at most 20"):
        load_model(path)


@pytest.mark.parametrize("which", ["member", "total"])
def test_an_array_member_beyond_the_limits_is_refused(which, tmp_path, monkeypatch):
    import grasplens.learn.limits as limits

    if which == "member":
        monkeypatch.setattr(limits, "MAX_MEMBER_BYTES", 1000)
        expected = r"member 'a\.npy' is 1,001 bytes uncompressed, .*MAX_MEMBER_BYTES"
    else:
        monkeypatch.setattr(limits, "MAX_UNCOMPRESSED_BYTES", 1500)
        expected = r"its 3 members are 1,603 bytes \(1.57 KiB\) uncompressed.*UNCOMPRESSED_BYTES\)"
    members = {"a.npy": b"0" * 1001, "b.npy": b"0" * 600, "schema.json": b"{}"}
    with pytest.raises(LearnError, match=expected):
        load_model(_zip_with(tmp_path / "big.skops", members))


def test_a_model_file_larger_than_the_limit_is_refused_unread(tmp_path, monkeypatch):
    import grasplens.learn.limits as limits
    import grasplens.learn.persistence as persistence

    monkeypatch.setattr(persistence, "MAX_MODEL_FILE_BYTES", 10)
    path = tmp_path / "m.skops"
    path.write_bytes(b"x" * 11)
    with pytest.raises(LearnError, match=r"'.*m\.skops' is 11 bytes; expected at most 10 bytes"):
        load_model(path)
    assert limits.human_size(3 * 1024**2) == "3,145,728 bytes (3 MiB)"


def test_a_threshold_json_larger_than_its_limit_is_refused_unread(tmp_path):
    from grasplens.learn.persistence import MAX_THRESHOLD_JSON_BYTES

    path = tmp_path / "threshold.json"
    path.write_text("[" + " " * MAX_THRESHOLD_JSON_BYTES + "]")
    with pytest.raises(LearnError, match=r"threshold\.json' is 1,048,578 bytes .*at most"):
        load_model(path)


def test_a_model_path_that_is_a_folder_says_so(tmp_path):
    with pytest.raises(LearnError, match=r"is a folder; expected a \.skops or \.json file"):
        load_model(tmp_path)
