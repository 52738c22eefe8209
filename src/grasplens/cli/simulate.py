"""``grasplens simulate`` and ``grasplens robustness``: the commands that run trials into a
database, with the options of a run and the line of statistics they print when done.

The neighbourhood numbers ``robustness`` prints are computed by
:mod:`grasplens.analysis.robustness`; this module only picks the parents and prints.
"""

from __future__ import annotations

import json
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

import click

from grasplens.cli.common import (
    Progress,
    cli,
    contexts_option,
    echo_json,
    progress_option,
    renamed,
    shows_database_warnings,
)

if TYPE_CHECKING:
    from grasplens.runner import RunConfig

__all__ = ["robustness", "simulate"]

# Bounds of robustness's options, spelled here (not imported from grasplens.runner.config) so
# that --help loads no simulator; RunConfig's Neighbourhood checks the same values.
MAX_NEIGHBOURS = 10_000
MAX_TRANSLATION = 0.1  # m
MAX_ROTATION = 3.141592653589793  # rad


def simulation_options(func: Callable[..., Any]) -> Callable[..., Any]:
    """The options of a run (gripper, contexts, hypotheses, seed, physics, backend), in the
    order ``--help`` lists them."""
    options = [
        click.option(
            "--gripper",
            default="parallel_jaw",
            show_default=True,
            # Spelled out, not read from grasplens.grippers.GRIPPERS: that import loads MuJoCo,
            # which --help must not wait for (tests/test_cli_messages.py checks they agree).
            help="Built-in gripper: parallel_jaw (two-finger jaw like the Schunk PG 70), sdh "
            "(three-finger hand like the Schunk SDH-2) or soft_hand (soft three-finger hand), "
            "or a path to an MJCF/URDF model with a TOML adapter.",
        ),
        click.option(
            "--preshape",
            "preshapes",
            multiple=True,
            help="Gripper preshape (repeatable; 'all' = every one). Default: the gripper's first.",
        ),
        contexts_option,
        click.option("--hypotheses", type=click.IntRange(min=1, max=10**9), default=1000,
                     show_default=True, help="Hypotheses per object, context and preshape."),
        click.option("--seed", type=click.IntRange(min=0, max=2**63 - 1), default=0,
                     show_default=True, help="Seed of every random draw (0 .. 2**63-1)."),
        click.option(
            "--workers",
            type=click.IntRange(min=1),
            default=None,
            help="Worker processes (default: number of cores). Results do not depend on it.",
        ),
        # Numbers, not click ranges: the run's configuration checks them and says the bounds.
        click.option(
            "--friction",
            type=float,
            default=None,
            help="Object-finger sliding friction, 0 to 10 (default 0.8).",
        ),
        click.option(
            "--table-friction",
            type=float,
            default=None,
            help="Friction of the table, bin and shelf surfaces with the object, 0 to 10 "
                 "(default 0.3).",
        ),
        click.option("--mass", type=float, default=None,
                     help="Object mass in kg, 1e-6 to 1e4 (default: the object file's, else "
                          "density x volume)."),
        click.option("--density", type=float, default=500.0, show_default=True,
                     help="Object density, kg/m^3, 1 (aerogel) to 22,600 (osmium)."),
        click.option("--grip-force", type=click.FloatRange(min=0, min_open=True), default=None,
                     help="Per-finger grip force in N (parallel jaw default 80)."),
        click.option("--max-faces", type=click.IntRange(min=1), default=200_000,
                     show_default=True,
                     help="Refuse mesh files with more faces (simplify big scans first)."),
        click.option("--decomposition", type=click.Choice(["coacd", "vhacd", "hull"]),
                     default="coacd", show_default=True,
                     help="Convex decomposition of mesh files for collisions."),
        click.option("--sampler", type=click.Choice(["surface", "top_down"]), default="surface",
                     show_default=True,
                     help="surface: around the object, as eq. 2 of 'Context transfer of grasp "
                          "databases'; top_down: straight down onto a flat object on the table "
                          "(the soft-hand experiment)."),
        click.option("--backend", type=click.Choice(["local", "ray", "warp"]), default="local",
                     show_default=True,
                     help="local: processes here; ray: Ray tasks (pip install grasplens[ray]); "
                          "warp: thousands of trials at once with MuJoCo Warp on a GPU, or on "
                          "the CPU without one (pip install grasplens[gpu])."),
        click.option("--address", default=None,
                     help="Ray cluster address (e.g. auto); default: a local Ray instance."),
        click.option("--nworld", type=click.IntRange(min=1), default=None,
                     help="warp: parallel worlds (default: 256 on the CPU; on a GPU enough to "
                          "fill half its free memory, at most 32768)."),
        click.option("--device", default=None,
                     help="warp: Warp device, e.g. cuda:0 or cpu (default: the first GPU, "
                          "else the CPU)."),
        progress_option,
    ]  # fmt: skip
    for option in reversed(options):
        func = option(func)
    return func


def run_config(objects: Sequence[str], gripper: str, preshapes: Sequence[str],
               contexts: Sequence[str], hypotheses: int, seed: int, friction: float | None,
               table_friction: float | None, mass: float | None, density: float,
               grip_force: float | None, decomposition: str, sampler: str,
               max_faces: int = 200_000, hypotheses_from: Path | None = None,
               tcp_offset: tuple[float, ...] | None = None) -> RunConfig:  # fmt: skip
    """The run the options describe; mesh paths made absolute so that a resume finds them.

    hypotheses_from : a file of given poses (then ``hypotheses`` is its number of poses).
    """
    from grasplens.runner import RunConfig
    from grasplens.sim.contexts import DEFAULT_TABLE_FRICTION
    from grasplens.sim.scene import DEFAULT_FRICTION

    resolved = []
    for spec in objects:
        path = Path(spec)
        resolved.append(str(path.resolve()) if path.suffix and path.exists() else spec)
    return RunConfig(
        objects=tuple(resolved),
        contexts=tuple(contexts) or ("free_float",),
        hypotheses=hypotheses,
        seed=seed,
        gripper=gripper,
        preshapes=tuple(preshapes),
        gripper_params={} if grip_force is None else {"grip_force": grip_force},
        friction=DEFAULT_FRICTION if friction is None else friction,
        table_friction=DEFAULT_TABLE_FRICTION if table_friction is None else table_friction,
        mass=mass,
        density=density,
        decomposition=decomposition,
        sampler=sampler,
        max_faces=max_faces,
        hypotheses_from=None if hypotheses_from is None else str(hypotheses_from),
        tcp_offset=tcp_offset,
    )


def parse_tcp_offset(
    ctx: click.Context, param: click.Parameter, value: str | None
) -> tuple[float, ...] | None:
    """``--tcp-offset X,Y,Z[,QW,QX,QY,QZ]`` as 3 or 7 numbers (checked by the run config)."""
    if value is None:
        return None
    try:
        numbers = tuple(float(v) for v in value.split(","))
    except ValueError:
        numbers = ()
    if len(numbers) not in (3, 7):
        raise click.BadParameter(
            f"{value!r}; expected X,Y,Z or X,Y,Z,QW,QX,QY,QZ (metres, unit quaternion wxyz), "
            "e.g. 0,0,0.1034"
        )
    return numbers


def print_stats(stats: Any, out: Path) -> None:
    """One line on stderr: trials simulated and skipped, wall time, rate and the database."""
    rate = stats.done / stats.wall_time if stats.wall_time > 0 else 0.0
    click.echo(
        f"{stats.done} trials simulated, {stats.skipped} already stored, "
        f"{stats.wall_time:.1f} s ({rate:.0f} trials/s) -> {out}",
        err=True,
    )


@cli.command()
@click.argument("objects", nargs=-1, required=True, metavar="OBJECT...")
@simulation_options
@click.option(
    "--hypotheses-from",
    type=click.Path(exists=True, dir_okay=False, path_type=Path),
    default=None,
    metavar="FILE",
    help="Simulate the grasp poses in FILE instead of sampling: CSV/Parquet with "
    "columns x y z qw qx qy qz [id] (gripper frame in the object frame, metres, "
    "unit quaternion wxyz), NPY of (N, 4, 4) transforms, or an ACRONYM .h5 file. "
    "Ids: the id column, else 0..N-1.",
)
@click.option(
    "--tcp-offset",
    callback=parse_tcp_offset,
    default=None,
    metavar="X,Y,Z[,QW,QX,QY,QZ]",
    help="The TCP (the point between the fingertips, +z approach, fingers closing "
    "along x) in the file's gripper frame; each pose becomes pose @ offset. "
    "Default: the file's poses are TCP poses.",
)
@click.option("--out", type=click.Path(file_okay=False, path_type=Path), required=True,
              help="Database folder (created; rerunning the same command resumes).")  # fmt: skip
@click.option("--json", "as_json", is_flag=True,
              help="Print what the run did as JSON on stdout (trials planned, simulated, "
              "already stored, outcome counts, seconds, database).")  # fmt: skip
@click.pass_context
def simulate(ctx: click.Context, objects: tuple[str, ...], gripper: str,
             preshapes: tuple[str, ...], contexts: tuple[str, ...], hypotheses: int, seed: int,
             workers: int | None, friction: float | None, table_friction: float | None,
             mass: float | None, density: float, grip_force: float | None, max_faces: int,
             decomposition: str, sampler: str, backend: str, address: str | None,
             nworld: int | None, device: str | None, progress: bool,
             hypotheses_from: Path | None, tcp_offset: tuple[float, ...] | None,
             out: Path, as_json: bool) -> None:  # fmt: skip
    """Simulate grasp hypotheses around OBJECT(s) in one or more contexts into a database.

    Hypothesis i is the same pose in every context (drawn from seed and i, or the pose with id
    i in --hypotheses-from FILE), so contexts can be compared grasp by grasp. Rerunning the same
    command on the same --out resumes: stored hypotheses are skipped. A different configuration
    on an existing --out is refused.

    \b
    Examples:
      grasplens simulate mug --context free_float --context table:0 --hypotheses 500 --out mug-db
      grasplens simulate box:0.05x0.15x0.2 --context table:0 --friction 0.5 --out box-db
      grasplens simulate mug --context free_float --context bin:0 --context shelf:0 \\
          --context my_context.toml --out mug-places
      grasplens simulate my_part.obj --mass 0.25 --context table:1 --workers 2 --out part-db
      grasplens simulate triangle star blob zigzag --gripper soft_hand --sampler top_down \\
          --context table:0 --hypotheses 200 --out soft-db
      grasplens simulate mug --context free_float --hypotheses 1000000 --backend ray \\
          --address auto --out mug-big
      grasplens simulate mug --context table:0 --hypotheses 1000000 --backend warp \\
          --device cuda:0 --out mug-gpu
      grasplens simulate mug.obj --hypotheses-from grasps.h5 --tcp-offset 0,0,0.1034 \\
          --context free_float --context table:0 --out mug-given
      grasplens simulate box --context table:0 --hypotheses 100 --out box-db --json
    """
    from click.core import ParameterSource

    from grasplens.runner import simulate as run_simulation

    if hypotheses_from is not None:
        for name, flag in (("hypotheses", "--hypotheses"), ("sampler", "--sampler")):
            if ctx.get_parameter_source(name) is not ParameterSource.DEFAULT:
                raise click.UsageError(
                    f"{flag} and --hypotheses-from both choose the hypotheses; give one of them "
                    "(the file's rows are the hypotheses)"
                )
    elif tcp_offset is not None:
        raise click.UsageError("--tcp-offset applies to --hypotheses-from FILE; give the file")
    config = run_config(objects, gripper, preshapes, contexts, hypotheses, seed, friction,
                        table_friction, mass, density, grip_force, decomposition,
                        sampler, max_faces, hypotheses_from, tcp_offset)  # fmt: skip
    engine = warp_backend(backend, address, nworld, device)
    with Progress("simulate", enabled=progress) as bar:
        stats = run_simulation(config, out, workers=workers, backend=backend, address=address,
                               progress=bar, execute_tasks=engine)  # fmt: skip
    print_stats(stats, out)
    if as_json:
        echo_json({"out": str(out), "planned": stats.planned, "simulated": stats.done,
                   "already_stored": stats.skipped, "outcomes": dict(stats.outcomes),
                   "seconds": round(stats.wall_time, 3)})  # fmt: skip


def warp_backend(backend: str, address: str | None, nworld: int | None, device: str | None) -> Any:
    """The warp backend that --nworld and --device ask for (None for the other backends)."""
    if backend != "warp":
        for flag, value in (("--nworld", nworld), ("--device", device)):
            if value is not None:
                raise click.UsageError(f"{flag} applies to --backend warp (not {backend})")
        return None
    if address is not None:
        raise click.UsageError("--address applies to --backend ray; the warp backend has none")
    from grasplens.runner.warp_backend import WarpBackend

    return WarpBackend(nworld=nworld, device=device)


# ------------------------------------------------------------------------------------ robustness
def parent_ids(
    db: Path,
    ids: str | None,
    successes: int | None,
    in_context: str | None,
    contexts: tuple[str, ...],
) -> tuple[int, ...]:
    """The parents of a neighbourhood run: the ``--ids`` given, each a hypothesis stored in
    ``db``, or the first ``--successes`` hypotheses that succeeded in ``--context`` (default:
    the run's first context)."""
    from grasplens.database import read

    if (ids is None) == (successes is None):
        raise click.UsageError("give exactly one of --ids and --successes")
    if in_context is not None and in_context not in contexts:
        raise click.BadParameter(
            f"{in_context!r} is not a context of {str(db)!r}; expected one of "
            f"{', '.join(contexts)}",
            param_hint="--context",
        )
    if ids is not None:
        try:
            given = tuple(int(v) for v in ids.split(","))
        except ValueError:
            raise click.BadParameter(
                f"{ids!r}; expected ids like 3,17,42", param_hint="--ids"
            ) from None
        _check_stored(db, given, ids)
        return given
    trials = read(db, columns=["context", "hypothesis_id", "outcome"])
    context = in_context or contexts[0]
    chosen = trials[(trials["context"] == context) & (trials["outcome"] == "success")]
    if chosen.empty:
        raise click.UsageError(
            f"no successful hypothesis in context {context!r} of {db}; expected --context to "
            f"name a context of the run with successes ({', '.join(contexts)}), or give --ids"
        )
    return tuple(sorted(int(i) for i in chosen["hypothesis_id"].unique())[:successes])


def _check_stored(db: Path, parents: tuple[int, ...], text: str) -> None:
    """Refuse parent ids that are not hypotheses stored in ``db`` (their neighbours would be
    perturbations of a grasp the database never tried)."""
    import numpy as np

    from grasplens.database import read

    stored = np.unique(read(db, columns=["hypothesis_id"])["hypothesis_id"].to_numpy())
    missing = [p for p in parents if p < 0 or not np.isin(p, stored)]
    if not missing:
        return
    if not len(stored):
        held = "no trials yet"
    elif len(stored) == stored[-1] - stored[0] + 1:
        held = f"hypothesis ids {stored[0]} to {stored[-1]}"
    else:
        held = f"{len(stored):,} hypothesis ids from {stored[0]} to {stored[-1]}"
    shown = ", ".join(map(str, missing[:5])) + (", ..." if len(missing) > 5 else "")
    raise click.BadParameter(
        f"{text!r} names hypothesis {shown}, which {str(db)!r} does not hold (it holds "
        f"{held}); expected ids of its hypotheses, or --successes N",
        param_hint="--ids",
    )


def _print_table(frame: Any, empty: str) -> None:
    """A table as text, numbers with three decimals, undefined values as UNDEFINED; ``empty``
    says why there are no rows."""
    from grasplens._numbers import UNDEFINED

    if frame.empty:
        click.echo(f"  none: {empty}")
        return
    click.echo(frame.to_string(index=False, float_format=lambda v: f"{v:.3f}", na_rep=UNDEFINED))


@cli.command()
@click.argument("db", metavar="OUT", type=click.Path(path_type=Path))
@click.option("--ids", default=None, help="Parent hypothesis ids of OUT, comma-separated.")
@click.option(
    "--successes",
    type=click.IntRange(min=1),
    default=None,
    help="Use the first N hypotheses that succeeded in --context as parents.",
)
@click.option(
    "--context",
    "in_context",
    default=None,
    help="Context whose successes --successes picks (default: the run's first).",
)
@click.option("--in", "old_in", default=None, hidden=True)  # the old spelling of --context
@click.option(
    "--neighbours",
    type=click.IntRange(min=1, max=MAX_NEIGHBOURS),
    default=10,
    show_default=True,
    help=f"Perturbed neighbours per parent (1 .. {MAX_NEIGHBOURS:,}).",
)
@click.option("--k", "old_k", type=click.IntRange(min=1, max=MAX_NEIGHBOURS), default=None,
              hidden=True)  # the old spelling of --neighbours  # fmt: skip
@click.option(
    "--translation",
    type=float,
    default=0.005,
    show_default=True,
    help=f"Translation noise, standard deviation per axis, metres (0 .. {MAX_TRANSLATION:g}).",
)
@click.option(
    "--rotation",
    type=float,
    default=0.05,
    show_default=True,
    help=f"Rotation noise, standard deviation per axis, radians (0 .. {MAX_ROTATION:.4g}).",
)
@click.option(
    "--source",
    default=None,
    help="Context the transfer compares from (default: free_float if simulated, else the first).",
)
@click.option(
    "--out",
    "nb_out",
    type=click.Path(file_okay=False, path_type=Path),
    required=True,
    help="Neighbourhood database folder (rerun resumes).",
)
@click.option("--workers", type=click.IntRange(min=1), default=None)
@click.option("--json", "as_json", is_flag=True, help="Print JSON.")
@progress_option
@shows_database_warnings
def robustness(db: Path, ids: str | None, successes: int | None, in_context: str | None,
               old_in: str | None, neighbours: int, old_k: int | None, translation: float,
               rotation: float, source: str | None, nb_out: Path, workers: int | None,
               as_json: bool, progress: bool) -> None:  # fmt: skip
    """Neighbourhood robustness: simulate small perturbations (--neighbours per parent) of
    chosen hypotheses of OUT in the same contexts, and report their mean success per context
    and its transfer.

    The neighbours are stored in their own database (--out), each linked to its parent by
    parent_id; the object, gripper, contexts, seed and physics are those of OUT's run.

    \b
    Examples:
      grasplens robustness mug-db --successes 20 --context free_float --out mug-nb
      grasplens robustness mug-db --ids 3,17,42 --neighbours 25 --translation 0.003 \\
          --out mug-nb3 --json
    """
    from grasplens.analysis import (
        neighbourhood_robustness,
        robustness_per_context,
        robustness_transfer,
    )
    from grasplens.database import read
    from grasplens.runner import Neighbourhood
    from grasplens.runner import simulate as run_simulation
    from grasplens.runner.config import load_run_config

    notes: list[str] = []
    in_context = renamed("--in", "--context", old_in, in_context, notes=notes)
    k = renamed("--k", "--neighbours", old_k, neighbours, default=10, notes=notes)
    if nb_out.resolve() == db.resolve():
        raise click.BadParameter(
            f"{str(nb_out)!r} is OUT itself; expected a folder of its own for the neighbours",
            param_hint="--out",
        )
    base = load_run_config(db)
    contexts = list(base.context_names())
    if source is not None and source not in contexts:
        raise click.BadParameter(
            f"{source!r} is not a context of {str(db)!r}; expected one of {', '.join(contexts)}",
            param_hint="--source",
        )
    parents = parent_ids(db, ids, successes, in_context, tuple(contexts))
    config = base.with_neighbourhood(Neighbourhood(parents, k, translation, rotation))
    for note in notes:
        click.echo(note, err=True)
    with Progress("neighbourhood", enabled=progress) as bar:
        stats = run_simulation(config, nb_out, workers=workers, progress=bar)
    print_stats(stats, nb_out)
    rob = neighbourhood_robustness(read(nb_out))
    source = source or ("free_float" if "free_float" in contexts else contexts[0])
    change = robustness_transfer(rob, source)
    per_context = robustness_per_context(rob)
    if as_json:
        echo_json(
            {
                "parents": list(parents),
                "per_parent": json.loads(rob.to_json(orient="records")),
                "per_context": json.loads(per_context.to_json(orient="records")),
                "transfer": json.loads(change.to_json(orient="records")),
            }
        )
        return
    click.echo("Mean neighbourhood robustness per context (successes / non-colliding neighbours)")
    _print_table(per_context, "no neighbour was stored")
    click.echo()
    click.echo(f"Robustness transfer from {source}")
    _print_table(
        change,
        f"no parent has a defined robustness in {source} and another context (every neighbour "
        "of a parent collided somewhere)",
    )
