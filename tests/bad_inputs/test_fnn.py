"""Bad inputs of ``train-fnn``, ``predict`` and ``best``: each is one ``error:`` line naming the
bad value, and no output is written (see tests/bad_inputs/conftest.py).

The ``predict`` and ``best`` cases read a small trained network, copied to ``{tmp}/model``
before each case (the ``model`` fixture); a case's files then replace the model's own (a
damaged ``model.json``, a pickle in ``model.pt``).
"""

from __future__ import annotations

import os
import pickle
import shutil

import pytest

from tests.bad_inputs.catalogue import GARBAGE, OUT, UNTOUCHED, Case, Files, assert_refused

pytest.importorskip("torch")

_HEADER = "x,y,force,angle,object_type,success"


def _rows(*rows: str, header: str = _HEADER) -> str:
    return "\n".join([header, *rows]) + "\n"


def _table(n: int = 40, **changes: str) -> str:
    """``n`` valid rows (both classes), then the row of ``changes`` (column -> text)."""
    rows = [f"{-1.5 + 0.01 * i},{-1.0},{1 + i % 10},{0.1 * (i % 30)},{i % 4},{i % 2}"
            for i in range(n)]  # fmt: skip
    if changes:
        values = dict(zip(_HEADER.split(","), rows[0].split(","), strict=True))
        rows.append(",".join({**values, **changes}[k] for k in _HEADER.split(",")))
    return _rows(*rows)


# --------------------------------------------------------------------------------- train-fnn
def _train(id: str, *argv: str, names: tuple[str, ...] = (), table: str | bytes | None = None,
           data: str = "{tmp}/t.csv", files: Files | None = None) -> Case:  # fmt: skip
    given: Files = {**({"t.csv": table} if table is not None else {}), **(files or {})}
    return Case(f"train-fnn-{id}", ("train-fnn", data, *OUT, "--no-progress", *argv),
                names=names, untouched=UNTOUCHED, files=given)  # fmt: skip


_GOOD = _table()

TRAIN = [
    _train("missing-table", names=("t.csv",)),
    _train(
        "folder-not-a-sweep",
        data="{tmp}/empty",
        names=("empty",),
        files={"empty/readme": "no sweep"},
    ),  # fmt: skip
    _train("empty-table", table="", names=("t.csv",)),
    _train("garbage-table", table=GARBAGE, names=("t.csv",)),
    _train(
        "garbage-parquet",
        data="{tmp}/t.parquet",
        names=("t.parquet",),
        files={"t.parquet": GARBAGE},
    ),  # fmt: skip
    _train("text-suffix", data="{tmp}/t.txt", names=("t.txt", ".csv"), files={"t.txt": _GOOD}),
    _train(
        "misnamed-column", table=_GOOD.replace("angle", "theta", 1), names=("angle", "theta")
    ),  # fmt: skip
    _train(
        "no-success-column",
        table=_rows("-1.0,-1.0,5,0.5,0", header=_HEADER[:-8]),
        names=("success",),
    ),  # fmt: skip
    _train("nan-position", table=_table(x="nan"), names=("x", "nan", "row 40")),
    _train("text-force", table=_table(force="strong"), names=("force", "strong")),
    _train("infinite-angle", table=_table(angle="inf"), names=("angle", "inf")),
    _train("unknown-object-type", table=_table(object_type="7"), names=("object_type", "7")),
    _train(
        "object-type-misspelt", table=_table(object_type="handle_smoth"), names=("handle_smoth",)
    ),  # fmt: skip
    _train("label-maybe", table=_table(success="maybe"), names=("success", "maybe")),
    _train("one-class", table=_rows(*["-1.0,-1.0,5,0.5,0,1"] * 10), names=("2 failures",)),
    _train(
        "three-rows",
        table=_rows("-1.0,-1.0,5,0.5,0,1", "-1.1,-1.0,5,0.5,0,0", "-1.2,-1.0,5,0.5,0,1"),
        names=("at least 2",),
    ),  # fmt: skip
    _train("epochs-zero", "--epochs", "0", table=_GOOD, names=("--epochs", "0")),
    _train("epochs-negative", "--epochs", "-3", table=_GOOD, names=("--epochs", "-3")),
    _train("epochs-text", "--epochs", "many", table=_GOOD, names=("--epochs", "many")),
    _train("epochs-huge", "--epochs", "1000000000", table=_GOOD, names=("--epochs", "1000000000")),
    _train("batch-size-zero", "--batch-size", "0", table=_GOOD, names=("--batch-size", "0")),
    _train("batch-size-float", "--batch-size", "6.5", table=_GOOD, names=("--batch-size", "6.5")),
    _train("seed-negative", "--seed", "-1", table=_GOOD, names=("--seed", "-1")),
    _train("seed-huge", "--seed", str(2**40), table=_GOOD, names=("--seed",)),
    Case(
        "train-fnn-out-is-a-file",
        ("train-fnn", "{tmp}/t.csv", "--out", "{tmp}/afile"),
        names=("afile",),
        files={"t.csv": _GOOD, "afile": "x"},
    ),  # fmt: skip
    Case(
        "train-fnn-no-out", ("train-fnn", "{tmp}/t.csv"), names=("--out",), files={"t.csv": _GOOD}
    ),  # fmt: skip
    _train("unknown-option", "--lr", "0.1", table=_GOOD, names=("--lr",)),
]


# ----------------------------------------------------------------------------------- predict
_SETTING = ("--x", "-1.0", "--y", "-1.0", "--force", "5", "--angle", "0.5", "--type", "0")


def _setting(**changes: str) -> tuple[str, ...]:
    values = dict(zip(_SETTING[::2], _SETTING[1::2], strict=True))
    values.update({f"--{k}": v for k, v in changes.items()})
    return tuple(a for pair in values.items() for a in pair)


def _predict(id: str, *argv: str, names: tuple[str, ...] = (), files: Files | None = None,
             model: str = "{tmp}/model") -> Case:  # fmt: skip
    return Case(f"predict-{id}", ("predict", model, *argv), names=names, files=files or {},
                untouched=UNTOUCHED)  # fmt: skip


#: Where the pickled call of ``model-pt-a-call`` would leave its mark, had it run.
_MARK = "/tmp/grasplens-bad-input-pickle-ran"


class _Call:
    """Pickles as a call of os.system: a model.pt that would run a command if unpickled."""

    def __reduce__(self) -> tuple:
        return (os.system, (f"touch {_MARK}",))


_PREDICT_ROWS = "x,y,force,angle,object_type\n-1.0,-1.0,5,0.5,0\n"


def _csv(id: str, text: str | bytes, *argv: str, names: tuple[str, ...],
         files: Files | None = None) -> Case:  # fmt: skip
    """A ``predict --csv {tmp}/s.csv`` case whose table is ``text``."""
    return _predict(id, "--csv", "{tmp}/s.csv", *argv, names=names,
                    files={"s.csv": text, **(files or {})})  # fmt: skip


PREDICT = [
    _predict("x-nan", *_setting(x="nan"), names=("--x", "nan")),
    _predict("x-inf", *_setting(x="inf"), names=("--x", "inf")),
    _predict("x-beyond-float", *_setting(x="1e400"), names=("--x", "1e400")),
    _predict("x-text", *_setting(x="left"), names=("--x", "left")),
    _predict("x-too-large-for-the-network", *_setting(x="1e308"), names=("x = 1e+308",)),
    _predict("force-nan", *_setting(force="nan"), names=("--force", "nan")),
    _predict("angle-minus-inf", *_setting(angle="-inf"), names=("--angle", "-inf")),
    _predict("y-huge", *_setting(y="-1e305"), names=("y = -1e+305",)),
    _predict("type-unknown", *_setting(type="mug"), names=("mug",)),
    _predict("type-code-9", *_setting(type="9"), names=("'9'",)),
    _predict("type-negative", *_setting(type="-1"), names=("'-1'",)),
    _predict("type-fraction", *_setting(type="1.5"), names=("'1.5'",)),
    _predict("missing-type", *_SETTING[:-2], names=("--type",)),
    _predict("nothing-given", names=("--x", "--csv")),
    _csv("csv-and-setting", _PREDICT_ROWS, "--x", "-1.0", names=("--csv", "--x")),
    _predict("out-without-csv", *_SETTING, "--out", "{tmp}/o", names=("--out", "--csv")),
    _predict("csv-missing", "--csv", "{tmp}/nosuch.csv", names=("nosuch.csv",)),
    _predict("csv-is-a-folder", "--csv", "{tmp}", names=("--csv", "directory")),
    _csv("csv-empty", "", names=("s.csv",)),
    _csv("csv-garbage", GARBAGE, names=("s.csv",)),
    _csv("csv-header-only", "x,y,force,angle,object_type\n", names=("s.csv", "no rows")),
    _csv("csv-missing-column", "x,y,force,angle\n-1,-1,5,0.5\n", names=("object_type",)),
    _csv("csv-nan-value", _PREDICT_ROWS + "-1,-1,5,nan,0\n", names=("angle", "nan")),
    _csv(
        "csv-value-too-large",
        _PREDICT_ROWS + "-1,-1,1e300,0.5,0\n",
        *OUT,
        names=("s.csv", "row 1", "force = 1e+300"),
    ),  # fmt: skip
    _csv("csv-bad-type", _PREDICT_ROWS + "-1,-1,5,0.5,cup\n", names=("object_type", "cup")),
    _csv(
        "csv-out-a-text-file",
        _PREDICT_ROWS,
        "--out",
        "{tmp}/p.txt",
        names=("p.txt", ".csv"),
        files={"p.txt": "x"},
    ),  # fmt: skip
    _predict("model-missing", *_SETTING, model="{tmp}/nosuch", names=("nosuch", "model.json")),
    _predict(
        "model-is-a-file", *_SETTING, model="{tmp}/afile", names=("afile",), files={"afile": "x"}
    ),  # fmt: skip
    _predict(
        "model-json-empty",
        *_SETTING,
        names=("model.json", "not valid JSON"),
        files={"model/model.json": ""},
    ),  # fmt: skip
    _predict(
        "model-json-garbage", *_SETTING, names=("model.json",), files={"model/model.json": GARBAGE}
    ),  # fmt: skip
    _predict(
        "model-json-other-format",
        *_SETTING,
        names=("model.json", "sklearn/1"),
        files={"model/model.json": '{"format": "sklearn/1"}'},
    ),  # fmt: skip
    _predict(
        "model-json-nested-too-deep",
        *_SETTING,
        names=("model.json", "levels deep"),
        files={"model/model.json": "[" * 500 + "]" * 500},
    ),  # fmt: skip
    _predict("model-pt-garbage", *_SETTING, names=("model.pt",), files={"model/model.pt": GARBAGE}),
    _predict("model-pt-empty", *_SETTING, names=("model.pt",), files={"model/model.pt": b""}),
    _predict(
        "model-pt-a-call",
        *_SETTING,
        names=("model.pt", "refused unread"),
        files={"model/model.pt": pickle.dumps(_Call())},
    ),  # fmt: skip
    _predict(
        "model-pt-a-list",
        *_SETTING,
        names=("model.pt", "not a state_dict"),
        files={"model/model.pt": pickle.dumps([1, 2])},
    ),  # fmt: skip
    _predict("unknown-option", *_SETTING, "--proba", names=("--proba",)),
]


# -------------------------------------------------------------------------------------- best
def _best(id: str, *argv: str, names: tuple[str, ...] = (), model: str = "{tmp}/model") -> Case:
    return Case(f"best-{id}", ("best", model, "--no-progress", *argv), names=names)


BEST = [
    _best("n-settings-zero", "--n-settings", "0", names=("--n-settings", "0")),
    _best("n-settings-huge", "--n-settings", "10001", names=("--n-settings", "10001")),
    _best("n-settings-text", "--n-settings", "ten", names=("--n-settings", "ten")),
    _best("old-n-zero", "--n", "0", names=("--n", "0")),
    _best("old-and-new-n", "--n", "3", "--n-settings", "4", names=("--n", "--n-settings")),
    _best("type-unknown", "--type", "cup", names=("cup",)),
    _best("type-code-4", "--type", "4", names=("'4'",)),
    _best("model-missing", model="{tmp}/nosuch", names=("nosuch",)),
    _best("unknown-option", "--top", "3", names=("--top",)),
]

#: Cases that read no model.
CASES = [*TRAIN]
#: Cases that read the network in ``{tmp}/model``.
MODEL_CASES = [*PREDICT, *BEST]


@pytest.fixture(scope="module")
def model(tmp_path_factory):
    """A network trained on 200 synthetic rows for 2 epochs (about a second)."""
    from grasplens.learn.fnn import FNNClassifier
    from grasplens.learn.fnn_data import FNN_FEATURES, synthetic_fnn_table
    from grasplens.learn.fnn_files import save_fnn

    table = synthetic_fnn_table(200, seed=3)
    fitted = FNNClassifier(epochs=2, random_state=0).fit(table[list(FNN_FEATURES)],
                                                         table["success"])  # fmt: skip
    return save_fnn(fitted, tmp_path_factory.mktemp("fnn") / "model")


@pytest.mark.parametrize("case", CASES, ids=[c.id for c in CASES])
def test_refused(case, tmp_path):
    assert_refused(case, tmp_path)


@pytest.mark.parametrize("case", MODEL_CASES, ids=[c.id for c in MODEL_CASES])
def test_refused_with_a_model(case, tmp_path, model):
    shutil.copytree(model, tmp_path / "model")
    assert_refused(case, tmp_path)
    assert not os.path.exists(_MARK)  # the pickled call never ran
