"""``grasplens sweep``: seed 003's parameter-sweep dataset, simulated into a folder.

The samples and their mapping onto the simulator are :mod:`grasplens.sim.sweep`; running and
storing them, :mod:`grasplens.runner.sweep` and :mod:`grasplens.database.sweep`. This module
parses the options, shows progress and prints the success rate per object type.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import click

from grasplens._numbers import UNDEFINED
from grasplens.cli.common import Progress, cli, echo_json, progress_option

__all__ = ["sweep"]


@cli.command()
@click.option(
    "--out",
    type=click.Path(file_okay=False, path_type=Path),
    required=True,
    help="Sweep folder (created; rerunning the same command resumes).",
)
@click.option(
    "--samples",
    type=click.IntRange(min=1, max=10**8),
    default=10_000,
    show_default=True,
    help="Samples (ids 0 .. samples-1); the paper used 10,000.",
)
@click.option(
    "--seed",
    type=click.IntRange(min=0, max=2**63 - 1),
    default=0,
    show_default=True,
    help="Seed of every sample's parameters.",
)
@click.option(
    "--workers",
    type=click.IntRange(min=1),
    default=None,
    help="Worker processes (default: number of cores). Results do not depend on it.",
)
@click.option(
    "--gripper", default="parallel_jaw", show_default=True, help="Gripper name or model path."
)
@click.option(
    "--force-param",
    default="grip_force",
    show_default=True,
    help="The gripper parameter that force levels 1..10 set.",
)
@click.option(
    "--force-range",
    type=(float, float),
    default=None,
    metavar="LO HI",
    help="The force parameter at levels 1 and 10, in its units "
    "(default for the parallel jaw's grip_force: 1 15 N per pad).",
)
@click.option(
    "--friction-smooth",
    type=float,
    default=0.3,
    show_default=True,
    help="Object-finger friction of the smooth types (0, 2), 0 to 10.",
)
@click.option(
    "--friction-rough",
    type=float,
    default=0.9,
    show_default=True,
    help="Object-finger friction of the rough types (1, 3), 0 to 10.",
)
@click.option("--json", "as_json", is_flag=True, help="Print the success rates as JSON.")
@progress_option
def sweep(out: Path, samples: int, seed: int, workers: int | None, gripper: str,
          force_param: str, force_range: tuple[float, float] | None, friction_smooth: float,
          friction_rough: float, as_json: bool, progress: bool) -> None:  # fmt: skip
    """Simulate the dataset of the paper "Neural-network success prediction": grasp position,
    force level, angle and object type, each
    sample labelled by a lift-and-shake trial.

    Object types: 0 handle_smooth (a mug), 1 handle_rough, 2 no_handle_smooth (a cylinder of
    its size), 3 no_handle_rough. Position X in [-1.5, -0.8] and Y in [-1.5, -0.5] map to a
    grasp offset of -1.2 .. +1.2 cm from the object's axis; force 1..10 to --force-range;
    angle 0..3 rad to the approach's angle from horizontal (README has the full table).

    \b
    Examples:
      grasplens sweep --out sweep-db --samples 10000
      grasplens sweep --out small --samples 400 --seed 3 --workers 2
      grasplens sweep --out sdh --gripper sdh --force-param proximal_torque --force-range 0.3 3
    """
    from grasplens.database.sweep import read_sweep
    from grasplens.runner.sweep import SweepConfig, run_sweep
    from grasplens.sim.sweep import JAW_FORCE_RANGE, OBJECT_TYPES, SweepSpace

    if force_range is None and (gripper, force_param) != ("parallel_jaw", "grip_force"):
        raise click.UsageError(
            f"--force-range LO HI is needed with --gripper {gripper} --force-param "
            f"{force_param}: the parameter's values at force levels 1 and 10, in its units"
        )
    space = SweepSpace(
        force_range=JAW_FORCE_RANGE if force_range is None else force_range,
        force_param=force_param,
        friction_smooth=friction_smooth,
        friction_rough=friction_rough,
        gripper=gripper,
    )
    config = SweepConfig(samples=samples, seed=seed, space=space)
    with Progress("sweep", enabled=progress) as bar:
        stats = run_sweep(config, out, workers=workers, progress=bar)
    rate = stats.done / stats.wall_time if stats.wall_time > 0 else 0.0
    click.echo(
        f"{stats.done} samples simulated, {stats.skipped} already stored, "
        f"{stats.wall_time:.1f} s ({rate:.0f} trials/s) -> {out}",
        err=True,
    )
    table = read_sweep(out)
    rates: list[dict[str, Any]] = []
    for code, name in enumerate(OBJECT_TYPES):
        rows = table[table["object_type"] == code]
        successes = int(rows["success"].sum())
        rates.append({"object_type": code, "name": name, "samples": len(rows),
                      "successes": successes,
                      "success_rate": successes / len(rows) if len(rows) else None})  # fmt: skip
    if as_json:
        echo_json(rates)
        return
    click.echo("success rate per object type (successes / samples):")
    for r in rates:
        share = r["success_rate"]
        shown = UNDEFINED if share is None else f"{share:.1%}"
        click.echo(
            f"  {r['object_type']} {r['name']:<17} {shown:>6}  ({r['successes']} / {r['samples']})"
        )
