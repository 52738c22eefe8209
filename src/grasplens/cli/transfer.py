"""``grasplens transfer``: how well outcomes in one context predict those in the others (the
context-transfer paper's Tables 2-4 and TP/(TP+FP)), or the AUC of analytic metrics, as text,
Markdown, CSV or JSON.
The CSV is one long-format table (a row per source, target, gripper, preshape and object) that
``pandas.read_csv`` loads as it is.

The tables are built and rendered by :mod:`grasplens.analysis.tables`; this module picks the
format.
"""

from __future__ import annotations

import json

import click

from grasplens.cli.common import cli, echo_json, shows_database_warnings

__all__ = ["transfer"]


@cli.command()
@click.argument("outs", nargs=-1, required=True, metavar="OUT...")
@click.option(
    "--source",
    default="free_float",
    show_default=True,
    help="The context whose outcomes are taken to predict the others.",
)
@click.option(
    "--target",
    "targets",
    multiple=True,
    help="Target context (repeatable). Default: every other context.",
)
@click.option("--json", "fmt", flag_value="json", help="Print JSON (undefined MCC is null).")
@click.option("--markdown", "fmt", flag_value="markdown", help="Print Markdown tables.")
@click.option(
    "--csv",
    "fmt",
    flag_value="csv",
    help="Print one long-format CSV table: a row per source, target, gripper, preshape and "
    "object (with --metrics: a row per metric and context); undefined values are empty.",
)
@click.option(
    "--metrics",
    is_flag=True,
    help="Instead: AUC of analytic quality metrics computed from the source contacts "
    "against the outcome in each context.",
)
@shows_database_warnings
def transfer(outs: tuple[str, ...], source: str, targets: tuple[str, ...], fmt: str | None,
             metrics: bool) -> None:  # fmt: skip
    """How well outcomes in --source predict outcomes in other contexts (the paper "Context
    transfer of grasp databases").

    Prints Table 2 (success % without / with colliding hypotheses), Table 3 (confusion
    matrices: rows target success / failure, columns source success / failure), Table 4 (the
    Matthews correlation coefficient; n/a where undefined) and TP/(TP+FP), the chance that a
    source success also succeeds in the target. Hypotheses colliding in either context are
    left out. Several OUT folders (e.g. one per object) are analysed together. --csv prints
    the same numbers as one table: source, target, gripper, preshape, object, tp, fn, fp, tn,
    n_dropped, n_sim_failure, n_unpaired, mcc, precision and the success rates (fractions) of
    both contexts; --metrics --csv: one row per object, gripper, preshape, context and metric
    with n, n_success, n_failure, n_nan, auc and reason (why an AUC is undefined, else empty).

    \b
    Examples:
      grasplens transfer mug-db --source free_float
      grasplens transfer demo-out/mug demo-out/can --markdown
      grasplens transfer mug-db --json > transfer.json
      grasplens transfer mug-db --csv > transfer.csv
      grasplens transfer mug-db --metrics
    """
    from grasplens._numbers import UNDEFINED
    from grasplens.analysis import TRANSFER_TABLES, to_json_dict, to_markdown, to_text
    from grasplens.analysis.pipeline import load_trials, source_metric_auc

    if metrics:
        table = source_metric_auc(list(outs), source)
        if fmt == "json":
            echo_json(json.loads(table.to_json(orient="records")))
        elif fmt == "csv":
            click.echo(table.to_csv(index=False, na_rep="", lineterminator="\n"), nl=False)
        else:
            shown = table.copy()
            shown["auc"] = shown["auc"].map(lambda v: UNDEFINED if v != v else f"{v:.3f}")
            if shown["reason"].isna().all():  # every AUC defined: no blank column to read
                shown = shown.drop(columns="reason")
            shown = shown.fillna("")
            if fmt == "markdown":
                click.echo(to_markdown(shown, kind="flat"), nl=False)
            else:
                click.echo(shown.to_string(index=False))
        return
    from grasplens.analysis import transfer_tables

    trials = load_trials(list(outs))
    if fmt == "csv":
        from grasplens.analysis.tables import transfer_long_table

        long = transfer_long_table(trials, source, list(targets) or None)
        click.echo(long.to_csv(index=False, na_rep="", lineterminator="\n"), nl=False)
        return
    tables = transfer_tables(trials, source, list(targets) or None)
    if fmt == "json":
        echo_json({"source": source, **{k: to_json_dict(tables[k]) for k in TRANSFER_TABLES}})
        return
    render = to_markdown if fmt == "markdown" else to_text
    for name in TRANSFER_TABLES:
        click.echo(render(tables[name]))
        click.echo()
