"""``grasplens db``: a grasp database's summary (trials and success rates per group) and its
verification (the committed part files, duplicates, the plan), with one exit code per state."""

from __future__ import annotations

import json
import time
from contextlib import ExitStack

import click

from grasplens.cli.common import Progress, cli, echo_json, progress_option, shows_database_warnings

__all__ = ["db"]

_BAR_AFTER_SECONDS = 0.5  # db verify shows its progress bar once it has run this long


@cli.group()
def db() -> None:
    """Inspect and verify grasp databases written by `grasplens simulate`.

    \b
    Examples:
      grasplens db summary mug-db
      grasplens db summary mug-db --json
      grasplens db verify mug-db
    """


@db.command("summary")
@click.argument("out", type=click.Path())  # a str: an empty name stays empty, not "."
@click.option("--json", "fmt", flag_value="json", help="Print JSON records.")
@click.option(
    "--csv",
    "fmt",
    flag_value="csv",
    help="Print CSV: one row per object, gripper, preshape and context with the counts "
    "(n, n_collision, n_simulated, n_success, n_outcome_<outcome>) and the success rates as "
    "fractions (success_rate of simulated trials, success_rate_all of all).",
)
@shows_database_warnings
def db_summary(out: str, fmt: str | None) -> None:
    """Trials, collisions and success rates per object, gripper, preshape and context.

    Success rates are given without and with colliding hypotheses, as Table 2 of the paper
    "Context transfer of grasp databases". A database that fails `grasplens db verify` is
    refused; an incomplete one is summarised with a warning.

    \b
    Example:
      grasplens db summary mug-db --json
      grasplens db summary mug-db --csv > summary.csv
    """
    from grasplens._numbers import UNDEFINED
    from grasplens.database import summary

    table = summary(out)
    if fmt == "json":
        echo_json(json.loads(table.to_json(orient="records")))
        return
    if fmt == "csv":
        click.echo(table.to_csv(index=False, na_rep="", lineterminator="\n"), nl=False)
        return
    columns = ["object", "gripper", "preshape", "context", "n", "n_collision", "n_simulated",
               "n_success", "success_rate", "success_rate_all"]  # fmt: skip
    shown = table[columns].copy()
    for col in ("success_rate", "success_rate_all"):
        shown[col] = shown[col].map(lambda v: UNDEFINED if v != v else f"{100 * v:.1f}%")
    shown = shown.rename(
        columns={"success_rate": "success (no coll.)", "success_rate_all": "success (all)"}
    )
    click.echo(shown.to_string(index=False))


@db.command("verify")
@click.argument("out", type=click.Path())  # a str: an empty name stays empty, not "."
@click.option("--json", "as_json", is_flag=True, help="Print the report as JSON.")
@progress_option
@click.pass_context
def db_verify(ctx: click.Context, out: str, as_json: bool, progress: bool) -> None:
    """Check a database: every part file against what the run committed (its ledger: each
    file's sha256) and the run it belongs to, every file read whole (Parquet page checksums,
    schema), trials stored twice or outside the run's plan, and how many planned trials are
    stored.

    Lists the part files per partition (files, rows, bytes), names the files that hold each
    problem, and ends with the database's status in one line (also the JSON's "status" and
    "status_line"); any status but complete is repeated on stderr.

    \b
    Exit status:
      0  complete: every planned trial is stored, in the part files the run committed
      3  unfinished: planned trials are missing, or a part file is not yet in the
         ledger (the run was stopped); rerun the same command with the same --out
      4  lost: a committed part file is missing, or its bytes changed (sha256)
      5  foreign: a part file of another run (or of none), or rows outside the plan
      6  damaged: a file that does not read or is not a part file, a trial stored
         twice, or the ledger missing or unreadable
      1  OUT is not a grasp database (no folder, no run.json, unreadable run.json)
    With several problems the status is the first of lost, foreign, damaged, unfinished.

    \b
    Examples:
      grasplens db verify mug-db
      grasplens db verify mug-db --json > verify.json
    """
    from grasplens.database import verify
    from grasplens.runner.config import load_run_config

    with ExitStack() as stack:
        bar: Progress | None = None
        start = time.monotonic()

        def show(done: int, total: int) -> None:
            # A bar only once verifying takes a moment: a small database prints none.
            nonlocal bar
            if bar is None and time.monotonic() - start > _BAR_AFTER_SECONDS:
                bar = stack.enter_context(Progress("verifying", unit="files"))
            if bar is not None:
                bar(done, total)

        report = verify(out, progress=show if progress else None)
    if as_json:
        echo_json(report.to_dict())
    else:
        click.echo(report.to_text())
    load_run_config(out)  # a configuration with a missing key or a wrong type: one line
    if report.status != "complete":
        kind = "warning" if report.status == "unfinished" else "error"
        click.echo(f"{kind}: {str(out)!r} is {report.status_line()}", err=True)
        ctx.exit(report.exit_code)
