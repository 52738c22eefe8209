"""``grasplens train-fnn``, ``predict`` and ``best``: the success predictor of the paper
"Neural-network success prediction" from how the gripper is used (position, force, angle,
object type).

The work is done by :mod:`grasplens.learn.fnn_study`, :mod:`grasplens.learn.fnn` and
:mod:`grasplens.learn.fnn_data`; this module parses options and prints results. torch is
imported only when one of these commands runs.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import click

from grasplens._files import write_atomic
from grasplens.cli.common import (
    Progress,
    cli,
    echo_json,
    progress_option,
    renamed,
    shows_database_warnings,
    table_out,
)

__all__ = ["best", "predict", "train_fnn"]

#: What train-fnn writes beside the network's model.pt and model.json.
SCORES_JSON = "scores.json"
SCORES_CSV = "scores.csv"
REPORT_HTML = "report.html"
FIGURES_DIR = "figures"  # the report's pictures as PNG files
#: Most epochs ``train-fnn`` runs (100 times the paper's; its loss history stays a few MiB).
MAX_EPOCHS = 100_000
#: What ``predict --csv --out FOLDER`` writes.
PREDICTIONS_CSV = "predictions.csv"

_seed_option = click.option(
    "--seed", type=click.IntRange(min=0, max=2**32 - 1), default=0, show_default=True,
    help="Seed of the split, the network and gradient boosting.",
)  # fmt: skip


def _format_table(frame: Any) -> str:
    return str(frame.to_string(float_format=lambda v: f"{v:.4f}"))


# ------------------------------------------------------------------------------------- train-fnn
@cli.command("train-fnn")
@click.argument("data", type=click.Path(path_type=Path))
@click.option(
    "--out",
    "model_dir",
    type=click.Path(file_okay=False, path_type=Path),
    required=True,
    help="Folder for the network (model.pt, model.json) and the scores.",
)
@click.option("--epochs", type=click.IntRange(min=1, max=MAX_EPOCHS), default=1000,
              show_default=True,
              help="Passes over the training rows (the paper: 1000).")  # fmt: skip
@click.option("--batch-size", type=click.IntRange(min=1), default=64, show_default=True,
              help="Rows per Adam step.")  # fmt: skip
@_seed_option
@progress_option
@click.option("--json", "as_json", is_flag=True, help="Print the scores as JSON.")
@shows_database_warnings
def train_fnn(data: Path, model_dir: Path, epochs: int, batch_size: int, seed: int,
              progress: bool, as_json: bool) -> None:  # fmt: skip
    """Train the feed-forward network of the paper "Neural-network success prediction" (x, y,
    force, angle, object type -> success) on a
    7:3 split, beside logistic regression and gradient boosting, and save it.

    DATA is a sweep folder (`grasplens sweep --out`) or a CSV/Parquet table with the columns
    x, y, force, angle, object_type (0-3 or a name) and success. Rows whose outcome is
    sim_failure are dropped. The folder gets model.pt (a PyTorch state_dict), model.json
    (scaling, settings, loss per epoch), the three models' scores (scores.json, scores.csv) and
    report.html with the paper's pictures (also as PNG files in figures/).
    Needs PyTorch: pip install 'grasplens[nn]'.

    \b
    Examples:
      grasplens train-fnn sweep-out --out fnn-model
      grasplens train-fnn my_trials.csv --out fnn-model --epochs 200 --seed 1
    """
    from grasplens.learn.fnn import import_torch
    from grasplens.learn.fnn_data import load_fnn_table
    from grasplens.learn.fnn_files import save_fnn
    from grasplens.learn.fnn_study import run_study

    import_torch()  # say how to install it before reading anything
    table = load_fnn_table(data)
    with Progress("training", enabled=progress, unit="epochs") as bar:
        study = run_study(table, seed=seed, epochs=epochs, batch_size=batch_size, progress=bar)
    save_fnn(study.fnn, model_dir)
    document = study.to_dict()
    try:
        write_atomic(model_dir / SCORES_JSON, json.dumps(document, indent=2) + "\n")
        write_atomic(model_dir / SCORES_CSV, study.scores.to_csv(index_label="model"))
    except OSError as exc:
        from grasplens.errors import LearnError

        raise LearnError(f"cannot write the scores to '{model_dir}': {exc}") from exc
    from grasplens.report import fnn_sections, write_report

    sections = fnn_sections(study, model_dir / FIGURES_DIR)
    meta = {"data": str(data), "epochs": epochs, "batch size": batch_size, "seed": seed}
    title = "grasplens: success from operating parameters"
    write_report(model_dir / REPORT_HTML, title, sections, meta)
    if as_json:
        echo_json(document)
    else:
        click.echo(f"{len(study.train_index)} training rows, {len(study.test_index)} test rows")
        click.echo(_format_table(study.scores))
        click.echo(f"(the paper: accuracy {study.paper['accuracy']}, mse {study.paper['mse']})")
    click.echo(f"model, scores and report.html -> {model_dir}", err=True)


# --------------------------------------------------------------------------------------- predict
#: grasplens.learn.fnn_data.OBJECT_TYPES, written out: importing grasplens.learn here would
#: import scikit-learn (and through it torch) for every command (a test checks the two agree).
TYPE_HELP = "0 handle_smooth, 1 handle_rough, 2 no_handle_smooth, 3 no_handle_rough"


#: Most settings ``best --n-settings`` lists (its grid holds 15 x 21 x 10 x 31 x 4 = 390,600).
MAX_SETTINGS = 10_000


def _type_option(help_text: str) -> Any:
    return click.option("--type", "object_type", default=None, help=f"{help_text} ({TYPE_HELP}).")


class _FiniteFloat(click.ParamType):
    """A float that is finite: ``nan``, ``inf`` and ``1e400`` are refused where they are typed."""

    name = "number"

    def convert(self, value: Any, param: click.Parameter | None, ctx: click.Context | None) -> Any:
        if isinstance(value, float):
            return value
        try:
            number = float(value)
        except (TypeError, ValueError):
            self.fail(f"{value!r} is not a number", param, ctx)
        if number != number or number in (float("inf"), float("-inf")):
            self.fail(f"{value!r} is not a finite number", param, ctx)
        return number


FINITE = _FiniteFloat()


@cli.command()
@click.argument("model_dir", type=click.Path(file_okay=False, path_type=Path))
@click.option("--x", type=FINITE, default=None, help="Grasp position X, paper units.")
@click.option("--y", type=FINITE, default=None, help="Grasp position Y, paper units.")
@click.option("--force", type=FINITE, default=None, help="Gripping-force level 1-10.")
@click.option("--angle", type=FINITE, default=None, help="Grasp angle, rad from horizontal.")
@_type_option("Object type, code or name")
@click.option("--csv", "csv_path", type=click.Path(dir_okay=False, path_type=Path), default=None,
              help="Predict every row of this CSV/Parquet (columns x, y, force, angle, "
              "object_type).")  # fmt: skip
@click.option("--out", "out_path", type=click.Path(path_type=Path), default=None,
              help="With --csv: write the rows with a probability column here, a .csv file or "
              f"a folder (created) that gets {PREDICTIONS_CSV}, instead of printing "
              "them.")  # fmt: skip
@click.option("--json", "as_json", is_flag=True,
              help="Print the probability (with the setting and any warnings), or the rows, as "
              "JSON.")  # fmt: skip
def predict(model_dir: Path, x: float | None, y: float | None, force: float | None,
            angle: float | None, object_type: str | None, csv_path: Path | None,
            out_path: Path | None, as_json: bool) -> None:  # fmt: skip
    """Probability of success of one setting, or of every row of a table, from a network
    written by `grasplens train-fnn`.

    Both forms warn (one line each) when a value lies outside the data the network was trained
    on (the prediction extrapolates) or outside the paper's ranges.

    \b
    Examples:
      grasplens predict fnn-model --x -1.0 --y -0.9 --force 8 --angle 0.5 --type handle_smooth
      grasplens predict fnn-model --x -1.0 --y -0.9 --force 8 --angle 0.5 --type 0 --json
      grasplens predict fnn-model --csv settings.csv --out predicted.csv
    """
    import pandas as pd

    from grasplens.learn.fnn_data import (
        FNN_FEATURES,
        OBJECT_TYPES,
        check_fnn_features,
        load_fnn_table,
        object_type_code,
    )
    from grasplens.learn.fnn_files import load_fnn

    one = {"x": x, "y": y, "force": force, "angle": angle, "type": object_type}
    given = [k for k, v in one.items() if v is not None]
    if csv_path is not None:
        if given:
            raise click.UsageError(f"give --csv or the single setting, not both (got --{given[0]})")
        target = table_out(out_path, (".csv",), PREDICTIONS_CSV)
        model = load_fnn(model_dir)
        table = load_fnn_table(csv_path, label=False, warn_ranges=False)
        if table.empty:
            from grasplens.errors import LearnError

            raise LearnError(f"'{csv_path}' has no rows; expected one setting per row")
        probabilities = model.predict_proba(table[list(FNN_FEATURES)], origin=f"'{csv_path}'")
        table["probability"] = probabilities[:, 1]
        _warn(model.range_warnings(table[list(FNN_FEATURES)]))
        if target is not None:
            _write_predictions(table, target)
        if as_json:
            echo_json(json.loads(table.to_json(orient="records")))
        elif target is None:
            click.echo(table.to_csv(index=False), nl=False)
        if target is not None:
            click.echo(f"{len(table)} predictions -> {target}", err=True)
        return
    if out_path is not None:
        raise click.UsageError("--out goes with --csv FILE")
    missing = [k for k, v in one.items() if v is None]
    if missing:
        raise click.UsageError(
            "give --x, --y, --force, --angle and --type (or --csv FILE); missing "
            + ", ".join(f"--{k}" for k in missing)
        )
    row = pd.DataFrame([{"x": x, "y": y, "force": force, "angle": angle, "object_type": code}
                        for code in [object_type_code(object_type)]])  # fmt: skip
    row = check_fnn_features(row, origin="the setting", ranges=False)
    model = load_fnn(model_dir)
    probability = float(model.predict_proba(row, origin="the setting")[0, 1])
    warnings = model.range_warnings(row)
    _warn(warnings)
    if as_json:
        setting = {k: float(row[k].iloc[0]) for k in ("x", "y", "force", "angle")}
        code = int(row["object_type"].iloc[0])
        echo_json({"probability": probability,
                   "setting": {**setting, "object_type": code, "type_name": OBJECT_TYPES[code]},
                   "warnings": warnings})  # fmt: skip
    else:
        click.echo(f"{probability:.4f}")


def _warn(lines: list[str]) -> None:
    for line in lines:
        click.echo(f"warning: {line}", err=True)


def _write_predictions(table: Any, path: Path) -> None:
    from grasplens._files import atomic_writer
    from grasplens.errors import LearnError

    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        with atomic_writer(path) as handle:
            table.to_csv(handle, index=False)
    except OSError as exc:
        raise LearnError(f"cannot write '{path}': {exc.strerror or exc}") from exc


# ------------------------------------------------------------------------------------------ best
@cli.command()
@click.argument("model_dir", type=click.Path(file_okay=False, path_type=Path))
@_type_option("Only this object type, code or name; all four when left out")
@click.option("--n-settings", "n_settings", type=click.IntRange(min=1, max=MAX_SETTINGS),
              default=10, show_default=True, help="How many settings.")  # fmt: skip
@click.option("--n", "old_n", type=click.IntRange(min=1, max=MAX_SETTINGS), default=None,
              hidden=True)  # the old spelling of --n-settings  # fmt: skip
@click.option("--json", "as_json", is_flag=True, help="Print the rows as JSON.")
@progress_option
def best(model_dir: Path, object_type: str | None, n_settings: int, old_n: int | None,
         as_json: bool, progress: bool) -> None:  # fmt: skip
    """The settings with the highest predicted success (the paper's Table 2), one per object type
    and force level, ranked over a grid of the range the model was trained on: 15 x values, 21
    y values, every whole force level (else 10 forces) and 31 angles (for a sweep: x in [-1.5,
    -0.8], y in [-1.5, -0.5], force 1-10, angle in [0, 3] rad).

    \b
    Examples:
      grasplens best fnn-model
      grasplens best fnn-model --type no_handle_rough --n-settings 5
    """
    from grasplens.learn.fnn_data import object_type_code
    from grasplens.learn.fnn_files import load_fnn
    from grasplens.learn.fnn_study import best_settings

    n = renamed("--n", "--n-settings", old_n, n_settings, default=10)
    code = None if object_type is None else object_type_code(object_type)
    model = load_fnn(model_dir)
    with Progress("ranking", enabled=progress, unit="settings") as bar:
        table = best_settings(model, code, n=n, progress=bar)
    if as_json:
        echo_json(table.to_dict(orient="records"))
    else:
        click.echo(table.to_string(index=False, float_format=lambda v: f"{v:.4f}"))
