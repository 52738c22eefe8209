"""``grasplens db``: a grasp database's summary (trials and success rates per group) and its
verification (part files, duplicates, the plan)."""

from __future__ import annotations

import json
from pathlib import Path

import click

from grasplens.cli.common import cli, echo_json, shows_database_warnings

__all__ = ["db"]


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
@click.argument("out", type=click.Path(path_type=Path))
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
def db_summary(out: Path, fmt: str | None) -> None:
    """Trials, collisions and success rates per object, gripper, preshape and context.

    Success rates are given without and with colliding hypotheses, as Table 2 of the paper
    "Context transfer of grasp databases". A database that fails `grasplens db verify` is
    refused; an incomplete one is summarised with a warning.

    \b
    Example:
      grasplens db summary mug-db --json
      grasplens db summary mug-db --csv > summary.csv
    """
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
        shown[col] = shown[col].map(lambda v: "-" if v != v else f"{100 * v:.1f}%")
    shown = shown.rename(
        columns={"success_rate": "success (no coll.)", "success_rate_all": "success (all)"}
    )
    click.echo(shown.to_string(index=False))


@db.command("verify")
@click.argument("out", type=click.Path(path_type=Path))
@click.option("--json", "as_json", is_flag=True, help="Print the report as JSON.")
def db_verify(out: Path, as_json: bool) -> None:
    """Check a database: every part file (opens, Parquet page checksums, schema), trials stored
    twice, trials outside the run's plan, and how many planned trials are stored.

    Lists the part files per partition (files, rows, bytes) and names the files that hold each
    problem, and files in the trials folder that are not part files. Exit status 0 when clean (an
    incomplete database is reported but is not an error), 1 when trials are duplicated or
    outside the plan, or a file is corrupt or stray.

    \b
    Examples:
      grasplens db verify mug-db
      grasplens db verify mug-db --json > verify.json
    """
    from grasplens.database import verify
    from grasplens.errors import DatabaseError
    from grasplens.runner.config import load_run_config

    report = verify(out)
    if as_json:
        echo_json(report.to_dict())
    else:
        click.echo(report.to_text())
    load_run_config(out)  # a configuration with a missing key or a wrong type: one line
    if not report.ok:
        raise DatabaseError(
            f"{str(out)!r} fails verification: {len(report.errors())} problem(s), listed above"
        )
