"""``grasplens plan-session``: the learning protocol of the paper "Power grasp on incomplete
point clouds" in simulation, with its report.

The protocol is :func:`grasplens.planning.session.run_session`; the pictures and the report
section :mod:`grasplens.report.power_grasp`. This module parses the options, shows progress,
prints the rates beside the paper's and writes session.json, the learned model (lssvm.json,
which ``grasplens plan --lssvm`` reads), report.html and the PNGs.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import TYPE_CHECKING

import click

from grasplens.cli.common import Progress, cli, echo_json, progress_option

if TYPE_CHECKING:
    from grasplens.planning.session import SessionResult

__all__ = ["LSSVM_JSON", "plan_session"]

#: The learned curvature model, LSSVMRegressor.to_dict() as JSON.
LSSVM_JSON = "lssvm.json"


@cli.command("plan-session")
@click.option(
    "--object",
    "objects",
    multiple=True,
    help="Built-in object of the exploration and overall phases (repeatable; default: a "
    "bottle, a can, a cube, a ball and the mug).",
)
@click.option(
    "--test-object",
    default=None,
    help="Built-in object of the low- and peak-curvature sessions (default cylinder:0.04x0.18).",
)
@click.option(
    "--trials",
    type=click.IntRange(min=1, max=10_000),
    default=20,
    show_default=True,
    help="Grasps per session and per object overall; 5 x trials exploratory grasps (20: the "
    "paper's 100 / 20 / 20 / 20 per object).",
)
@click.option(
    "--seed",
    type=click.IntRange(min=0, max=2**63 - 1),
    default=0,
    show_default=True,
    help="Seed of every draw (views, noise, candidates, IK); the same seed gives the same session.",
)
@click.option(
    "--out",
    type=click.Path(file_okay=False, path_type=Path),
    default=None,
    help="Folder for session.json, report.html and the PNGs (created).",
)
@click.option("--json", "as_json", is_flag=True, help="Print the summary as JSON.")
@progress_option
def plan_session(
    objects: tuple[str, ...],
    test_object: str | None,
    trials: int,
    seed: int,
    out: Path | None,
    as_json: bool,
    progress: bool,
) -> None:
    """Learn v(curvature) from simulated grasps, then test it (the experiments of the paper
    "Power grasp on incomplete point clouds").

    Each object stands on the table and is seen by a simulated depth camera from a few seeded
    views; partial clouds give the candidate points. 5 x TRIALS exploratory power grasps at
    random curvatures train the LS-SVM online; then TRIALS grasps at its lows and TRIALS at its
    peaks on the test object, and TRIALS on each object at its peaks. Success is the lift test.

    \b
    Examples:
      grasplens plan-session --out session-out
      grasplens plan-session --trials 2 --json
      grasplens plan-session --object mug --object sphere:0.05 --trials 5 --seed 3 --out s3
    """
    from grasplens._numbers import UNDEFINED
    from grasplens.planning.session import SessionConfig, run_session

    overrides: dict = {"seed": seed}
    if objects:
        overrides["objects"] = tuple(objects)
    if test_object is not None:
        overrides["test_object"] = test_object
    config = SessionConfig.scaled(trials, **overrides)
    with Progress("plan-session", enabled=progress, unit="grasps") as bar:
        session = run_session(config, progress=bar)
    summary = session.summary()
    if out is not None:
        _write(session, out)
    if as_json:
        echo_json({**summary, "seconds": session.seconds, "out": str(out) if out else None})
        return
    paper = summary["paper"]

    def pct(value: float) -> str:
        return f"{UNDEFINED:>5}" if value != value else f"{100 * value:3.0f} %"

    def number(value: float, spec: str) -> str:
        return UNDEFINED if value != value else f"{value:{spec}}"

    click.echo(f"{len(session.grasps)} grasps in {session.seconds:.1f} s (random seed {seed})")
    click.echo(
        f"5-fold MSE of v (lift 0/1)   {number(summary['kfold_mse'], '.4f')}   paper "
        f"{paper['kfold_mse']} (its target: finger deviation; ours of that measure: "
        f"{number(summary['kfold_mse_measure'], '.2g')})"
    )
    for label, key in (
        ("low-v session", "low_success"),
        ("peak-v session", "peak_success"),
        ("overall", "overall_success"),
    ):
        click.echo(f"{label:<28} {pct(summary[key])}   paper {pct(paper[key])}")
    for obj, rate in summary["overall_per_object"].items():
        click.echo(f"  {obj:<26} {pct(rate)}")
    if not summary["peaks_beat_lows"]:
        click.echo("note: the peak session did not succeed more often than the low session")
    if out is not None:
        click.echo(
            f"wrote session.json, {LSSVM_JSON} (for plan --lssvm) and report.html -> {out}",
            err=True,
        )


def _write(session: SessionResult, out: Path) -> None:
    from grasplens._files import write_atomic
    from grasplens.errors import ReportError
    from grasplens.figures import figure_to_png
    from grasplens.report.html import write_report
    from grasplens.report.power_grasp import curve_figure, grasp_picture, power_grasp_sections

    try:
        out.mkdir(parents=True, exist_ok=True)
        write_atomic(out / "session.json", json.dumps(session.to_dict(), indent=1))
        # the learned v(p) alone, for `grasplens plan --lssvm OUT/lssvm.json`
        write_atomic(out / LSSVM_JSON, json.dumps(session.model.to_dict(), indent=1))
        write_atomic(out / "curve.png", figure_to_png(curve_figure(session)))
        png = grasp_picture(session)
        if png is not None:
            write_atomic(out / "grasp.png", png)
    except OSError as exc:
        raise ReportError(f"cannot write to {str(out)!r}: {exc}") from exc
    write_report(
        out / "report.html",
        "grasplens plan-session",
        power_grasp_sections(session),
        {"seed": session.config.seed, "grasps": len(session.grasps)},
    )
