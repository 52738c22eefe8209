"""``grasplens metrics``, ``train`` and ``explain``: the visual metrics of the paper
"Soft-gripper visual metrics" of annotated photos, classifiers that predict success from
metrics, and contrastive explanations of their predictions.

The work is done by :mod:`grasplens.quality`, :mod:`grasplens.learn` and
:mod:`grasplens.explain`; this module parses options and prints results.
"""

from __future__ import annotations

import json
from pathlib import Path

import click

from grasplens.cli.common import (
    Progress,
    cli,
    context_filter_option,
    echo_json,
    progress_option,
    shows_database_warnings,
    table_out,
)

__all__ = ["explain", "metrics", "train"]


#: How many ids of skipped rows ``train`` names before "and N more".
_SHOWN_IDS = 10


def _feature_list(features: str) -> list[str]:
    """``"q1, q2,"`` -> ``["q1", "q2"]``."""
    return [f.strip() for f in features.split(",") if f.strip()]


#: grasplens.quality.annotation_schema.MAX_ENTRIES, written out: importing grasplens.quality
#: here would import numpy for every command's help (a test checks the two agree).
MAX_ENTRIES = 100_000
#: The table `metrics --out FOLDER` writes.
METRICS_CSV = "metrics.csv"
_TABLE_SUFFIXES = (".csv", ".parquet")


def _shown(items: list[str]) -> str:
    """The first :data:`_SHOWN_IDS` of ``items``, comma-separated, and how many more."""
    more = len(items) - _SHOWN_IDS
    return ", ".join(items[:_SHOWN_IDS]) + (f" and {more} more" if more > 0 else "")


@cli.command()
@click.argument("annotations", type=click.Path(dir_okay=False, path_type=Path))
@click.option(
    "--out",
    "out",
    type=click.Path(path_type=Path),
    default=None,
    help=f"Write the table here: a .csv or .parquet file, or a folder (created) that gets "
    f"{METRICS_CSV}.",
)
@click.option(
    "--max-entries",
    type=click.IntRange(min=1),
    default=MAX_ENTRIES,
    show_default=True,
    help="Refuse a file of more entries before measuring any (about 15 s per 100,000).",
)
@click.option("--json", "as_json", is_flag=True, help="Print the rows as JSON.")
@progress_option
def metrics(annotations: Path, out: Path | None, max_entries: int, as_json: bool,
            progress: bool) -> None:  # fmt: skip
    """The visual metrics Q1-Q3 (the paper "Soft-gripper visual metrics") of grasps in annotated
    photos.

    ANNOTATIONS is a JSON file of entries, each naming an image and giving the pixel contact
    points and either a contour polygon or a mask image (contour and centroid from OpenCV),
    optionally the centre of mass and the label. A bad entry becomes a row with its error (naming
    the entry and the field; a point more than half the image's size outside its image is one);
    the good entries still get their metrics. When no entry can be measured the command fails
    and writes nothing. Q3 is in px^2.

    \b
    Examples:
      grasplens metrics photos/annotations.json --out photos/metrics.csv
      grasplens metrics photos/annotations.json --json
    """
    import pandas as pd

    from grasplens._numbers import UNDEFINED
    from grasplens.errors import AnnotationError
    from grasplens.quality import annotation_metrics, write_metrics_table

    table_path = table_out(out, _TABLE_SUFFIXES, METRICS_CSV)
    with Progress("measuring", enabled=progress, unit="entries") as bar:
        table = annotation_metrics(annotations, max_entries=max_entries, progress=bar)
        errors = [str(e) for e in table["error"].dropna()]
        if len(table) == 0:  # raised inside the bar's block: an error erases the bar
            raise AnnotationError(
                f"annotation file '{annotations}' has no entries; expected at least one entry "
                "(an image, its contacts, a contour or mask)"
            )
        if len(errors) == len(table):
            raise AnnotationError(
                f"0 of {len(table)} entries of '{annotations}' measured: {errors[0]}"
                + (f" (and {len(errors) - 1} more entries refused)" if len(errors) > 1 else "")
            )
    if table_path is not None:
        write_metrics_table(table, table_path)
    if as_json:
        echo_json(json.loads(table.to_json(orient="records")))
    else:
        shown = table[["id", "label", "q1", "q2", "q3", "n_contacts"]].copy()
        for column in ("label", "n_contacts"):  # nullable columns print <NA> otherwise
            shown[column] = [UNDEFINED if v is pd.NA else v for v in shown[column].astype(object)]
        click.echo(
            shown.to_string(index=False, float_format=lambda v: f"{v:.3f}", na_rep=UNDEFINED)
        )
    for message in errors[:_SHOWN_IDS]:
        click.echo(f"warning: {message}", err=True)
    if len(errors) > _SHOWN_IDS:
        click.echo(
            f"warning: and {len(errors) - _SHOWN_IDS} more entries could not be measured (see "
            "their 'error' column)",
            err=True,
        )
    done = f"{len(table) - len(errors)} of {len(table)} entries measured"
    click.echo(done + (f" -> {table_path}" if table_path else ""), err=True)


# ----------------------------------------------------------------------------------------- train
@cli.command()
@click.argument("sources", nargs=-1, required=True, metavar="OUT_OR_TABLE...")
@click.option(
    "--features",
    default="q1,q2",
    show_default=True,
    help="Comma-separated metric columns (q1, q2, q3, or analytic ones).",
)
@click.option(
    "--model",
    "model_names",
    default="all",
    show_default=True,
    help="threshold, svc, rf, dt (comma-separated) or all.",
)
@context_filter_option
@click.option(
    "--test-size",
    type=click.FloatRange(0, 1, min_open=True, max_open=True),
    default=0.3,
    show_default=True,
    help="Fraction of grasps held out for testing.",
)
@click.option("--seed", type=click.IntRange(min=0, max=2**32 - 1), default=0, show_default=True,
              help="Seed of the split and the models (scikit-learn's range).")  # fmt: skip
@click.option(
    "--out",
    "models_out",
    type=click.Path(file_okay=False, path_type=Path),
    required=True,
    help="Folder for the models (.skops, threshold.json) and plots.",
)
@click.option("--json", "as_json", is_flag=True, help="Print the evaluation as JSON.")
@progress_option
@shows_database_warnings
def train(sources: tuple[str, ...], features: str, model_names: str, context: str | None,
          test_size: float, seed: int, models_out: Path, as_json: bool,
          progress: bool) -> None:  # fmt: skip
    """Train classifiers that predict success from quality metrics (the paper "Soft-gripper
    visual metrics") and test them on
    held-out grasps: ROC curves and AUC, the confusion matrix, accuracy.

    Sources are grasp databases (their simulated trials; success = the outcome) or CSV/Parquet
    tables with the metric columns and a label (e.g. from `grasplens metrics`); table rows
    without a label (an entry `metrics` could not measure) are skipped with one warning line
    naming them. Models are saved with skops (and the threshold model as JSON), never pickled.

    \b
    Examples:
      grasplens train demo-out/soft --features q1,q2 --model all --out models
      grasplens train photos/metrics.csv --features q1,q2,q3 --model threshold,svc --out m2
    """
    from grasplens.learn.pipeline import drop_unlabelled, train_to_folder, training_table

    if not 0 < test_size < 1:  # NaN passes click's FloatRange
        raise click.BadParameter(
            f"{test_size!r} is not a fraction in (0, 1)", param_hint="--test-size"
        )
    names = _model_names(model_names)
    feature_list = _features_given(features)
    with Progress("training", enabled=progress, unit="steps") as bar:
        table, skipped = drop_unlabelled(training_table(list(sources), feature_list, context))
        result = train_to_folder(table, feature_list, names, models_out, test_size=test_size,
                                 random_state=seed, progress=bar)  # fmt: skip
    if skipped:  # said once it worked: a failure is its one error line
        click.echo(
            f"warning: skipped {len(skipped)} row(s) without a label ({_shown(skipped)}), "
            "e.g. annotation entries `grasplens metrics` could not measure; trained on the "
            f"other {len(table)}",
            err=True,
        )
    if as_json:
        click.echo(result.to_json())
        return
    click.echo(f"{len(result.test_index)} held-out grasps, features {', '.join(feature_list)}")
    for name, ev in result.evaluations.items():
        click.echo(f"  {name:<10} AUC {ev.auc:.3f}   accuracy {ev.accuracy:.3f}")
    click.echo(f"models and plots -> {models_out}", err=True)


def _model_names(text: str) -> list[str]:
    """``--model``'s names (``all``: every model), each checked before any data is read."""
    from grasplens.learn import MODELS

    names = list(MODELS) if text.strip() == "all" else _feature_list(text)
    unknown = [n for n in names if n not in MODELS]
    if unknown or not names:
        raise click.BadParameter(
            f"{text!r}: {'unknown model ' + repr(unknown[0]) if unknown else 'no model named'}; "
            f"expected {', '.join(MODELS)} (comma-separated) or all",
            param_hint="--model",
        )
    return names


def _features_given(text: str) -> list[str]:
    features = _feature_list(text)
    if not features:
        raise click.BadParameter(
            f"{text!r} names no column; expected metric columns such as q1,q2",
            param_hint="--features",
        )
    return features


# --------------------------------------------------------------------------------------- explain
@cli.command()
@click.argument("sources", nargs=-1, required=True, metavar="OUT_OR_TABLE...")
@click.option(
    "--model",
    "model_path",
    type=click.Path(dir_okay=False, path_type=Path),
    required=True,
    help="A model written by `grasplens train` (.skops or .json).",
)
@click.option(
    "--features",
    default="q1,q2",
    show_default=True,
    help="The metric columns the model was trained on, in the same order.",
)
@click.option(
    "--grasp",
    "grasps",
    multiple=True,
    help="Grasp id to explain (repeatable): object/gripper/preshape/context/id for "
    "simulated grasps, TABLE/id for a table's rows.",
)
@click.option("--all-failures", is_flag=True, help="Explain every grasp predicted to fail.")
@click.option(
    "--limit", type=click.IntRange(min=1), default=None, help="At most this many explanations."
)
@context_filter_option
@click.option(
    "--out",
    "explain_out",
    type=click.Path(file_okay=False, path_type=Path),
    required=True,
    help="Folder for the explanation PNGs and JSON.",
)
@click.option("--json", "as_json", is_flag=True, help="Print the explanations as JSON.")
@progress_option
@shows_database_warnings
def explain(sources: tuple[str, ...], model_path: Path, features: str, grasps: tuple[str, ...],
            all_failures: bool, limit: int | None, context: str | None, explain_out: Path,
            as_json: bool, progress: bool) -> None:  # fmt: skip
    """Contrastive explanations (the paper "Soft-gripper visual metrics"): the query grasp
    beside the alternative grasp that
    best shows why it is predicted to hold or to fail, with the sentence of the paper's Figs.
    4-5, pictures from below the table, and the numbers.

    \b
    Examples:
      grasplens explain demo-out/soft --model models/threshold.json \\
          --grasp star/soft_hand/open/table:0/17 --out why
      grasplens explain demo-out/soft --model models/svc.skops --all-failures --limit 5 --out why
    """
    from grasplens.explain.pipeline import explain_to_folder
    from grasplens.learn import load_model
    from grasplens.learn.pipeline import TABLE_SUFFIXES, training_table

    if not grasps and not all_failures:
        raise click.UsageError("give --grasp ID (repeatable) or --all-failures")
    feature_list = _features_given(features)
    model = load_model(model_path)  # a bad model file is refused before any data is read
    _check_model_features(model, model_path, feature_list)
    table = training_table(list(sources), feature_list, context)
    databases = [s for s in sources if Path(s).suffix.lower() not in TABLE_SUFFIXES]
    with Progress("explaining", enabled=progress, unit="explanations") as bar:
        explanations = explain_to_folder(
            model, table, feature_list, explain_out, grasps=list(grasps),
            all_failures=all_failures, limit=limit, databases=databases, progress=bar,
        )  # fmt: skip
    if as_json:
        echo_json([json.loads(e.to_json()) for e in explanations])
    else:
        for e in explanations:
            click.echo(f"{e.query_id} vs {e.alternative_id}: {e.sentence}")
    click.echo(f"{len(explanations)} explanation(s) -> {explain_out}", err=True)


def _check_model_features(model: object, path: Path, features: list[str]) -> None:
    """Refuse ``--features`` other than the columns ``model`` was trained on, when it says."""
    trained = getattr(model, "feature_names_in_", None)
    if trained is None:
        count = getattr(model, "n_features_in_", None)
        if count is not None and int(count) != len(features):
            raise click.BadParameter(
                f"{','.join(features)!r} names {len(features)} column(s) but model '{path}' was "
                f"trained on {int(count)}; expected the --features of `grasplens train`",
                param_hint="--features",
            )
        return
    names = [str(n) for n in trained]
    if names != features:
        raise click.BadParameter(
            f"{','.join(features)!r} differs from the columns model '{path}' was trained on "
            f"({','.join(names)}); expected --features {','.join(names)}",
            param_hint="--features",
        )
