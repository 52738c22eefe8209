"""``grasplens reproduce``: rerun a paper's experiment and print its tables beside the paper's.

The protocol and the comparison are :mod:`grasplens.reproduce`'s; this module parses the options,
shows a progress bar per database and prints the result as text or JSON. A paper is named by its
slug or short name (:data:`grasplens.report.papers.PAPERS`, e.g. ``context-transfer``); the old
internal key (``seed001``) is still accepted, with a note on stderr that says the new name.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import click

from grasplens.cli.common import Progress, cli, echo_json, progress_option, shows_database_warnings
from grasplens.report.papers import PAPERS, find_paper

__all__ = ["EXPERIMENTS", "reproduce"]

#: The papers whose experiment ``reproduce`` reruns (keys of grasplens.report.papers.PAPERS).
EXPERIMENTS = ("seed001",)
_SLUGS = ", ".join(PAPERS[key].slug for key in EXPERIMENTS)


def _paper(ctx: click.Context, param: click.Parameter, value: str) -> str:
    """The key of the paper the argument names; refused (a usage error naming it) when no
    paper has that name or its experiment is not one ``reproduce`` reruns."""
    found = find_paper(value)
    if found is None:
        raise click.BadParameter(
            f"{value!r} is not a paper's name; expected one of {_SLUGS}", ctx, param
        )
    key, old = found
    if key not in EXPERIMENTS:
        raise click.BadParameter(
            f"{value!r} ({PAPERS[key].short}) has no reproduction to rerun (grasplens demo runs "
            f"its experiment on built-in objects); expected one of {_SLUGS}",
            ctx,
            param,
        )
    if old:  # said once the other options are checked, so a refusal is its error line alone
        ctx.meta["reproduce.note"] = f"note: {value!r} is now called {PAPERS[key].slug!r}"
    return key


@cli.command()
@click.argument("paper", metavar="PAPER", callback=_paper)
@click.option("--object", "objects", multiple=True, required=True, metavar="NAME=SPEC",
              help="One of the paper's objects (corny, cup, tomato) = a built-in or mesh path. "
                   "Repeatable.")  # fmt: skip
@click.option("--mass", "masses", multiple=True, metavar="NAME=KG",
              help="Mass of an object in kg (default: density x volume). Repeatable.")  # fmt: skip
@click.option("--out", type=click.Path(file_okay=False, path_type=Path), required=True,
              help="Output folder: one database per object and gripper, context-transfer.json, "
                   "report.html (rerunning resumes).")  # fmt: skip
@click.option("--hypotheses", type=click.IntRange(min=1, max=10**9), default=2000,
              show_default=True, help="Hypotheses per object, context and preshape.")  # fmt: skip
@click.option("--seed", type=click.IntRange(min=0, max=2**63 - 1), default=0, show_default=True,
              help="Random seed of every random draw.")  # fmt: skip
@click.option(
    "--workers",
    type=click.IntRange(min=1),
    default=None,
    help="Worker processes (default: number of cores). Results do not depend on it.",
)
@click.option(
    "--json",
    "as_json",
    is_flag=True,
    help="Print JSON (also written to OUT/context-transfer.json).",
)
@progress_option
@shows_database_warnings
def reproduce(paper: str, objects: tuple[str, ...], masses: tuple[str, ...], out: Path,
              hypotheses: int, seed: int, workers: int | None, as_json: bool,
              progress: bool) -> None:  # fmt: skip
    """Run a paper's experiment and lay its tables beside the paper's own numbers.

    PAPER: context-transfer, the paper "Context transfer of grasp databases" (Context
    transferability of simulated grasp databases): each object with the parallel jaw (PG 70,
    jaw fully open) and the SDH-2-like hand (cpar, cparsmall, cball, ccyl), the same hypotheses
    free-floating and on a table in two stable poses: upright (object +z within 30 deg of up)
    and side (object z within 30 deg of horizontal), the most probable of each; the chosen poses
    are printed. Prints Tables 2, 3 and 4 with the paper's value, ours and the difference in
    every cell, and tests the paper's findings on both. Writes OUT/<object>-<gripper>
    databases, OUT/context-transfer.json and OUT/report.html.

    \b
    Examples:
      grasplens reproduce context-transfer --object cup=mug --object tomato=sphere:0.033 \\
          --object corny=box:0.07x0.19x0.28 --hypotheses 500 --out transfer-out
      grasplens reproduce context-transfer --out ycb-out --hypotheses 2000 --workers 2 \\
          --object corny=ycb/YcbCrackerBox/textured_simple_reoriented.obj --mass corny=0.411 \\
          --object tomato=ycb/YcbTomatoSoupCan/textured_simple_reoriented.obj \\
          --mass tomato=0.349 --object cup=mug
      grasplens reproduce context-transfer --object cup=mug --out cup-out --json > cup.json
    """
    from grasplens.reproduce import parse_mass, parse_object, reproduce_seed001

    specs = [parse_object(text) for text in objects]
    weights = dict(parse_mass(text) for text in masses)
    note = click.get_current_context().meta.pop("reproduce.note", None)

    def on_poses(pose: Any) -> None:
        # The first pose comes once every object, mass and plan is checked: the note then.
        nonlocal note
        if note is not None:
            click.echo(note, err=True)
            note = None
        click.echo(f"pose: {pose.describe()}", err=True)

    result = reproduce_seed001(
        specs, out, hypotheses=hypotheses, seed=seed, workers=workers, masses=weights,
        progress_factory=lambda name: Progress(name, enabled=progress),
        on_poses=on_poses,
    )  # fmt: skip
    click.echo(
        f"{result.simulated} trials simulated, {result.stored} already stored -> {out}", err=True
    )
    if as_json:
        echo_json(result.to_json_dict())
        return
    click.echo(result.text(), nl=False)
    click.echo(f"\njson: {result.json_path}\nreport: {result.report_path}")
