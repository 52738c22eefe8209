"""``grasplens metrics``, ``train`` and ``explain``: seed 000's visual metrics of annotated
photos, classifiers that predict success from metrics, and contrastive explanations of their
predictions.

The work is done by :mod:`grasplens.quality`, :mod:`grasplens.learn` and
:mod:`grasplens.explain`; this module parses options and prints results.
"""

from __future__ import annotations

import json
from pathlib import Path

import click

from grasplens.cli.common import cli, context_filter_option, echo_json, shows_database_warnings

__all__ = ["explain", "metrics", "train"]


#: How many ids of skipped rows ``train`` names before "and N more".
_SHOWN_IDS = 10


def _feature_list(features: str) -> list[str]:
    """``"q1, q2,"`` -> ``["q1", "q2"]``."""
    return [f.strip() for f in features.split(",") if f.strip()]


@cli.command()
@click.argument("annotations", type=click.Path(dir_okay=False, path_type=Path))
@click.option(
    "--out",
    "table_path",
    type=click.Path(dir_okay=False, path_type=Path),
    default=None,
    help="Write the table here (.csv or .parquet).",
)
@click.option("--json", "as_json", is_flag=True, help="Print the rows as JSON.")
def metrics(annotations: Path, table_path: Path | None, as_json: bool) -> None:
    """The visual metrics Q1-Q3 (the paper "Soft-gripper visual metrics") of grasps in annotated
    photos.

    ANNOTATIONS is a JSON file of entries, each naming an image and giving the pixel contact
    points and either a contour polygon or a mask image (contour and centroid from OpenCV),
    optionally the centre of mass and the label. A bad entry becomes a row with its error (naming
    the entry and the field); the good entries still get their metrics. Q3 is in px^2.

    \b
    Examples:
      grasplens metrics photos/annotations.json --out photos/metrics.csv
      grasplens metrics photos/annotations.json --json
    """
    from grasplens.quality import annotation_metrics, write_metrics_table

    table = annotation_metrics(annotations)
    if table_path is not None:
        write_metrics_table(table, table_path)
    if as_json:
        echo_json(json.loads(table.to_json(orient="records")))
    else:
        shown = table[["id", "label", "q1", "q2", "q3", "n_contacts"]]
        click.echo(shown.to_string(index=False, float_format=lambda v: f"{v:.3f}"))
    errors = table["error"].dropna()
    for message in errors:
        click.echo(f"warning: {message}", err=True)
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
@shows_database_warnings
def train(sources: tuple[str, ...], features: str, model_names: str, context: str | None,
          test_size: float, seed: int, models_out: Path, as_json: bool) -> None:  # fmt: skip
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
    from grasplens.learn import MODELS
    from grasplens.learn.pipeline import drop_unlabelled, train_to_folder, training_table

    names = list(MODELS) if model_names == "all" else model_names.split(",")
    feature_list = _feature_list(features)
    table, skipped = drop_unlabelled(training_table(list(sources), feature_list, context))
    if skipped:
        shown = ", ".join(skipped[:_SHOWN_IDS]) + (
            f" and {len(skipped) - _SHOWN_IDS} more" if len(skipped) > _SHOWN_IDS else ""
        )
        click.echo(
            f"warning: skipping {len(skipped)} row(s) without a label ({shown}), e.g. "
            f"annotation entries `grasplens metrics` could not measure; training on the "
            f"other {len(table)}",
            err=True,
        )
    result = train_to_folder(table, feature_list, names, models_out, test_size=test_size,
                             random_state=seed)  # fmt: skip
    if as_json:
        click.echo(result.to_json())
        return
    click.echo(f"{len(result.test_index)} held-out grasps, features {', '.join(feature_list)}")
    for name, ev in result.evaluations.items():
        click.echo(f"  {name:<10} AUC {ev.auc:.3f}   accuracy {ev.accuracy:.3f}")
    click.echo(f"models and plots -> {models_out}", err=True)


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
@shows_database_warnings
def explain(sources: tuple[str, ...], model_path: Path, features: str, grasps: tuple[str, ...],
            all_failures: bool, limit: int | None, context: str | None, explain_out: Path,
            as_json: bool) -> None:  # fmt: skip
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
    feature_list = _feature_list(features)
    table = training_table(list(sources), feature_list, context)
    databases = [s for s in sources if Path(s).suffix.lower() not in TABLE_SUFFIXES]
    explanations = explain_to_folder(
        load_model(model_path), table, feature_list, explain_out, grasps=list(grasps),
        all_failures=all_failures, limit=limit, databases=databases,
    )  # fmt: skip
    if as_json:
        echo_json([json.loads(e.to_json()) for e in explanations])
    else:
        for e in explanations:
            click.echo(f"{e.query_id} vs {e.alternative_id}: {e.sentence}")
    click.echo(f"{len(explanations)} explanation(s) -> {explain_out}", err=True)
