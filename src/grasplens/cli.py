"""The ``grasplens`` command: one subcommand per step, each with --help and examples.

Errors a user can cause (a wrong name, path or value) end the command with one line naming the
problem and a non-zero exit status, never a traceback. The work is done by the library; this
module only parses options, shows progress and prints results.
"""

from __future__ import annotations

import json
import sys
import warnings
from pathlib import Path

import click

from grasplens.errors import GraspLensError

__all__ = ["main", "cli"]

EXIT_USAGE = 2
EXIT_ERROR = 1


def _echo_json(data) -> None:
    click.echo(json.dumps(data, indent=2, default=_json_default))


def _json_default(value):
    import numpy as np

    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, np.ndarray):
        return value.tolist()
    raise TypeError(f"not JSON serialisable: {type(value).__name__}")


def _markdown(frame) -> str:
    """A flat DataFrame as a Markdown table (no tabulate dependency)."""
    cells = [[str(v).replace("|", "\\|") for v in row] for row in frame.itertuples(index=False)]
    lines = ["| " + " | ".join(map(str, frame.columns)) + " |"]
    lines.append("|" + "---|" * len(frame.columns))
    lines += ["| " + " | ".join(row) + " |" for row in cells]
    return "\n".join(lines)


class _Progress:
    """A rich progress bar with trials/s and ETA, on stderr."""

    def __init__(self, description: str, enabled: bool = True) -> None:
        from rich.console import Console
        from rich.progress import (
            BarColumn,
            MofNCompleteColumn,
            Progress,
            TaskProgressColumn,
            TextColumn,
            TimeElapsedColumn,
            TimeRemainingColumn,
        )

        self._progress = Progress(
            TextColumn("[bold]{task.description}"),
            BarColumn(),
            MofNCompleteColumn(),
            TaskProgressColumn(),
            TextColumn("{task.fields[rate]}"),
            TimeElapsedColumn(),
            TextColumn("ETA"),
            TimeRemainingColumn(),
            console=Console(stderr=True),
            disable=not enabled,
            # Redrawn on each update instead of by a refresh thread: a process without extra
            # threads can fork its workers (see grasplens.runner.local.start_method).
            auto_refresh=False,
        )
        self._description = description
        self._task = None
        self._start = None

    def __enter__(self) -> _Progress:
        self._progress.__enter__()
        return self

    def __exit__(self, *exc) -> None:
        self._progress.__exit__(*exc)

    def __call__(self, done: int, total: int) -> None:
        import time

        if self._task is None:
            self._task = self._progress.add_task(self._description, total=total, rate="")
            self._start = time.perf_counter()
        elapsed = time.perf_counter() - self._start
        rate = f"{done / elapsed:.0f} trials/s" if elapsed > 0 and done else ""
        self._progress.update(self._task, completed=done, total=total, rate=rate, refresh=True)


@click.group(context_settings={"help_option_names": ["-h", "--help"], "max_content_width": 100})
@click.version_option(package_name="grasplens")
def cli() -> None:
    """grasplens: how likely a grasp is to hold, why, and whether it transfers between contexts.

    \b
    Examples:
      grasplens demo --out demo-out
      grasplens objects list
      grasplens simulate mug --context free_float --context table:0 --hypotheses 500 --out mug-db
      grasplens db summary mug-db
      grasplens transfer mug-db --source free_float
      grasplens train soft-db --features q1,q2 --out models
    """


# --------------------------------------------------------------------------------------- objects
SIZE_SYNTAX = {
    "box:XxYxZ": "box with full extents X, Y, Z in metres (box:0.12x0.12x0.12)",
    "cylinder:RxH": "cylinder of radius R and height H in metres (cylinder:0.03x0.10)",
    "sphere:R": "sphere of radius R in metres (sphere:0.035)",
}


@cli.group()
def objects() -> None:
    """Built-in objects and user meshes: list them, inspect one.

    \b
    Examples:
      grasplens objects list
      grasplens objects show mug
      grasplens objects show box:0.12x0.08x0.04 --json
      grasplens objects show path/to/mesh.obj --mass 0.3
    """


@objects.command("list")
@click.option("--json", "as_json", is_flag=True, help="Print JSON instead of a table.")
def objects_list(as_json: bool) -> None:
    """List the built-in objects and the size syntax of primitives.

    \b
    Example:
      grasplens objects list --json
    """
    from grasplens.objects import BUILTIN_DESCRIPTIONS

    if as_json:
        _echo_json({"builtin": dict(BUILTIN_DESCRIPTIONS), "size_syntax": SIZE_SYNTAX})
        return
    click.echo("Built-in objects:")
    for name, text in BUILTIN_DESCRIPTIONS.items():
        click.echo(f"  {name:<10} {text}")
    click.echo("Sized primitives:")
    for form, text in SIZE_SYNTAX.items():
        click.echo(f"  {form:<26} {text}")
    click.echo("Or give the path of an OBJ, STL, PLY or GLB mesh.")


@objects.command("show")
@click.argument("object_spec", metavar="OBJECT")
@click.option("--mass", type=float, default=None, help="Mass in kg (default: density x volume).")
@click.option("--density", type=float, default=500.0, show_default=True, help="kg/m^3.")
@click.option(
    "--decomposition",
    type=click.Choice(["coacd", "vhacd", "hull"]),
    default="coacd",
    show_default=True,
    help="Convex decomposition of mesh files for collisions.",
)
@click.option("--json", "as_json", is_flag=True, help="Print JSON.")
def objects_show(
    object_spec: str, mass: float | None, density: float, decomposition: str, as_json: bool
) -> None:
    """Mass, extents, volume, stable poses with probabilities and convex parts of OBJECT.

    OBJECT is a built-in name (mug), a sized primitive (cylinder:0.03x0.10) or a mesh path.

    \b
    Examples:
      grasplens objects show mug
      grasplens objects show ../shared/data/ycb/YcbTomatoSoupCan/textured_simple_reoriented.obj
    """
    from grasplens.objects import describe, load_object

    obj = load_object(object_spec, mass=mass, density=density, decomposition=decomposition)
    info = describe(obj)
    if as_json:
        _echo_json(info)
        return
    ext = info["extents_m"]
    click.echo(f"object      {info['name']}   ({info['source']})")
    click.echo(f"mass        {info['mass_kg']:.4g} kg")
    click.echo(f"volume      {info['volume_m3'] * 1e6:.4g} cm^3")
    click.echo(f"extents     {ext[0]:.4f} x {ext[1]:.4f} x {ext[2]:.4f} m")
    kinds = ", ".join(f"{n} {k}" for k, n in info["collision_part_kinds"].items())
    click.echo(f"collision   {info['n_collision_parts']} parts ({kinds})")
    click.echo("stable poses (context table:K uses pose K):")
    for pose in info["stable_poses"]:
        click.echo(f"  table:{pose['index']:<3} probability {pose['probability']:.3f}")


# -------------------------------------------------------------------------------------- simulate
def _simulation_options(func):
    options = [
        click.option("--gripper", default="parallel_jaw", show_default=True, help="Gripper name."),
        click.option(
            "--preshape",
            "preshapes",
            multiple=True,
            help="Gripper preshape (repeatable; 'all' = every one). Default: the gripper's first.",
        ),
        click.option(
            "--context",
            "contexts",
            multiple=True,
            help="free_float or table:K (K-th most probable stable pose). Repeatable.",
        ),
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
        click.option(
            "--friction",
            type=click.FloatRange(min=0),
            default=None,
            help="Object-finger sliding friction (default 0.8).",
        ),
        click.option(
            "--table-friction",
            type=click.FloatRange(min=0),
            default=None,
            help="Object-table sliding friction (default 0.3).",
        ),
        click.option("--mass", type=click.FloatRange(min=0, min_open=True), default=None,
                     help="Object mass in kg (default: density x volume)."),
        click.option("--density", type=click.FloatRange(min=0, min_open=True), default=500.0,
                     show_default=True, help="Object density, kg/m^3."),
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
                     help="surface: seed 001 eq. 2 around the object; top_down: straight down "
                          "onto a flat object on the table (the soft-hand experiment)."),
        click.option("--backend", type=click.Choice(["local", "ray"]), default="local",
                     show_default=True,
                     help="local: processes here; ray: Ray tasks (pip install grasplens[ray])."),
        click.option("--address", default=None,
                     help="Ray cluster address (e.g. auto); default: a local Ray instance."),
        click.option("--progress/--no-progress", default=True, show_default=True),
    ]  # fmt: skip
    for option in reversed(options):
        func = option(func)
    return func


def _run_config(objects, gripper, preshapes, contexts, hypotheses, seed, friction,
                table_friction, mass, density, grip_force, decomposition, sampler,
                max_faces=200_000):  # fmt: skip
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
    )


def _print_stats(stats, out: Path) -> None:
    rate = stats.done / stats.wall_time if stats.wall_time > 0 else 0.0
    click.echo(
        f"{stats.done} trials simulated, {stats.skipped} already stored, "
        f"{stats.wall_time:.1f} s ({rate:.0f} trials/s) -> {out}",
        err=True,
    )


@cli.command()
@click.argument("objects", nargs=-1, required=True, metavar="OBJECT...")
@_simulation_options
@click.option("--out", type=click.Path(file_okay=False, path_type=Path), required=True,
              help="Database folder (created; rerunning the same command resumes).")  # fmt: skip
def simulate(objects, gripper, preshapes, contexts, hypotheses, seed, workers, friction,
             table_friction, mass, density, grip_force, max_faces, decomposition, sampler,
             backend, address, progress, out):  # fmt: skip
    """Simulate grasp hypotheses around OBJECT(s) in one or more contexts into a database.

    Hypothesis i is the same pose in every context (drawn from seed and i), so contexts can be
    compared grasp by grasp. Rerunning the same command on the same --out resumes: stored
    hypotheses are skipped. A different configuration on an existing --out is refused.

    \b
    Examples:
      grasplens simulate mug --context free_float --context table:0 --hypotheses 500 --out mug-db
      grasplens simulate box:0.05x0.15x0.2 --context table:0 --friction 0.5 --out box-db
      grasplens simulate my_part.obj --mass 0.25 --context table:1 --workers 2 --out part-db
      grasplens simulate triangle star blob zigzag --gripper soft_hand --sampler top_down \\
          --context table:0 --hypotheses 200 --out soft-db
      grasplens simulate mug --context free_float --hypotheses 1000000 --backend ray \\
          --address auto --out mug-big
    """
    from grasplens.runner import simulate as run_simulation

    config = _run_config(objects, gripper, preshapes, contexts, hypotheses, seed, friction,
                         table_friction, mass, density, grip_force, decomposition,
                         sampler, max_faces)  # fmt: skip
    with _Progress("simulate", enabled=progress) as bar:
        stats = run_simulation(
            config, out, workers=workers, backend=backend, address=address, progress=bar
        )
    _print_stats(stats, out)


# -------------------------------------------------------------------------------------------- db
def _shows_database_warnings(func):
    """Run a command that reads databases so that each IncompleteDatabaseWarning of its reads
    is one ``warning:`` line on stderr, printed once however often the database is read."""
    import functools

    @functools.wraps(func)
    def wrapper(*args, **kwargs):
        from grasplens.errors import IncompleteDatabaseWarning

        shown: set[str] = set()
        with warnings.catch_warnings():
            previous = warnings.showwarning

            def show(message, category, filename, lineno, file=None, line=None):
                if not issubclass(category, IncompleteDatabaseWarning):
                    previous(message, category, filename, lineno, file, line)
                elif str(message) not in shown:
                    shown.add(str(message))
                    click.echo(f"warning: {message}", err=True)

            warnings.showwarning = show
            warnings.simplefilter("always", IncompleteDatabaseWarning)
            return func(*args, **kwargs)

    return wrapper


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
@click.option("--json", "as_json", is_flag=True, help="Print JSON records.")
@_shows_database_warnings
def db_summary(out: Path, as_json: bool) -> None:
    """Trials, collisions and success rates per object, gripper, preshape and context.

    Success rates are given without and with colliding hypotheses, as seed 001 Table 2. A
    database that fails `grasplens db verify` is refused; an incomplete one is summarised with
    a warning.

    \b
    Example:
      grasplens db summary mug-db --json
    """
    from grasplens.database import summary

    table = summary(out)
    if as_json:
        _echo_json(json.loads(table.to_json(orient="records")))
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
        _echo_json(report.to_dict())
    else:
        click.echo(report.to_text())
    load_run_config(out)  # a configuration with a missing key or a wrong type: one line
    if not report.ok:
        raise DatabaseError(
            f"{str(out)!r} fails verification: {len(report.errors())} problem(s), listed above"
        )


# -------------------------------------------------------------------------------------- transfer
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
@click.option("--csv", "fmt", flag_value="csv", help="Print CSV blocks, one per table.")
@click.option(
    "--metrics",
    is_flag=True,
    help="Instead: AUC of analytic quality metrics computed from the source contacts "
    "against the outcome in each context.",
)
@_shows_database_warnings
def transfer(outs, source, targets, fmt, metrics):  # fmt: skip
    """How well outcomes in --source predict outcomes in other contexts (seed 001).

    Prints Table 2 (success % without / with colliding hypotheses), Table 3 (confusion
    matrices: rows target success / failure, columns source success / failure), Table 4 (the
    Matthews correlation coefficient; "-" where undefined) and TP/(TP+FP), the chance that a
    source success also succeeds in the target. Hypotheses colliding in either context are
    left out. Several OUT folders (e.g. one per object) are analysed together.

    \b
    Examples:
      grasplens transfer mug-db --source free_float
      grasplens transfer demo-out/mug demo-out/box --markdown
      grasplens transfer mug-db --json > transfer.json
      grasplens transfer mug-db --metrics
    """
    from grasplens.analysis import TRANSFER_TABLES, to_csv, to_json_dict, to_markdown, to_text
    from grasplens.analysis.pipeline import load_trials, source_metric_auc

    if metrics:
        table = source_metric_auc(list(outs), source)
        if fmt == "json":
            _echo_json(json.loads(table.to_json(orient="records")))
        elif fmt == "csv":
            click.echo(table.to_csv(index=False), nl=False)
        else:
            shown = table.copy()
            shown["auc"] = shown["auc"].map(lambda v: "-" if v != v else f"{v:.3f}")
            shown = shown.fillna("")
            click.echo(_markdown(shown) if fmt == "markdown" else shown.to_string(index=False))
        return
    from grasplens.analysis import transfer_tables

    tables = transfer_tables(load_trials(list(outs)), source, list(targets) or None)
    if fmt == "json":
        _echo_json({"source": source, **{k: to_json_dict(tables[k]) for k in TRANSFER_TABLES}})
        return
    render = {"markdown": to_markdown, "csv": None}.get(fmt, to_text)
    for name in TRANSFER_TABLES:
        if render is None:
            click.echo(f"# {name}")
            click.echo(to_csv(tables[name]), nl=False)
        else:
            click.echo(render(tables[name]))
        click.echo()


# ------------------------------------------------------------------------------------ robustness
def _parent_ids(
    db: Path,
    ids: str | None,
    successes: int | None,
    in_context: str | None,
    contexts: tuple[str, ...],
):
    from grasplens.database import read

    if (ids is None) == (successes is None):
        raise click.UsageError("give exactly one of --ids and --successes")
    if ids is not None:
        try:
            return tuple(int(v) for v in ids.split(","))
        except ValueError:
            raise click.BadParameter(
                f"{ids!r}; expected ids like 3,17,42", param_hint="--ids"
            ) from None
    trials = read(db, columns=["context", "hypothesis_id", "outcome"])
    context = in_context or contexts[0]
    chosen = trials[(trials["context"] == context) & (trials["outcome"] == "success")]
    if chosen.empty:
        raise click.UsageError(
            f"no successful hypothesis in context {context!r} of {db}; expected --in to name a "
            f"context of the run with successes ({', '.join(contexts)}), or give --ids"
        )
    return tuple(sorted(int(i) for i in chosen["hypothesis_id"].unique())[:successes])


@cli.command()
@click.argument("db", metavar="OUT", type=click.Path(path_type=Path))
@click.option("--ids", default=None, help="Parent hypothesis ids, comma-separated.")
@click.option(
    "--successes",
    type=click.IntRange(min=1),
    default=None,
    help="Use the first N hypotheses that succeeded in --in as parents.",
)
@click.option(
    "--in",
    "in_context",
    default=None,
    help="Context whose successes --successes picks (default: the run's first).",
)
@click.option(
    "--k",
    type=click.IntRange(min=1),
    default=10,
    show_default=True,
    help="Perturbed neighbours per parent.",
)
@click.option(
    "--translation",
    type=click.FloatRange(min=0),
    default=0.005,
    show_default=True,
    help="Translation noise, standard deviation per axis, metres.",
)
@click.option(
    "--rotation",
    type=click.FloatRange(min=0),
    default=0.05,
    show_default=True,
    help="Rotation noise, standard deviation per axis, radians.",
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
@click.option("--progress/--no-progress", default=True, show_default=True)
@_shows_database_warnings
def robustness(db, ids, successes, in_context, k, translation, rotation, source, nb_out,
               workers, as_json, progress):  # fmt: skip
    """Neighbourhood robustness: simulate k small perturbations of chosen hypotheses of OUT
    in the same contexts, and report their mean success per context and its transfer.

    The neighbours are stored in their own database (--out), each linked to its parent by
    parent_id; the object, gripper, contexts, seed and physics are those of OUT's run.

    \b
    Examples:
      grasplens robustness mug-db --successes 20 --in free_float --out mug-nb
      grasplens robustness mug-db --ids 3,17,42 --k 25 --translation 0.003 --out mug-nb3 --json
    """
    from grasplens.analysis import neighbourhood_robustness, robustness_transfer
    from grasplens.database import read
    from grasplens.runner import Neighbourhood
    from grasplens.runner import simulate as run_simulation
    from grasplens.runner.config import load_run_config

    base = load_run_config(db)
    parents = _parent_ids(db, ids, successes, in_context, base.contexts)
    config = base.with_neighbourhood(Neighbourhood(parents, k, translation, rotation))
    with _Progress("neighbourhood", enabled=progress) as bar:
        stats = run_simulation(config, nb_out, workers=workers, progress=bar)
    _print_stats(stats, nb_out)
    rob = neighbourhood_robustness(read(nb_out))
    contexts = list(config.contexts)
    source = source or ("free_float" if "free_float" in contexts else contexts[0])
    change = robustness_transfer(rob, source)
    per_context = (
        rob.groupby(["object", "gripper", "preshape", "context"], sort=True)["robustness"]
        .agg(parents="count", mean_robustness="mean")
        .reset_index()
    )
    if as_json:
        _echo_json(
            {
                "parents": list(parents),
                "per_parent": json.loads(rob.to_json(orient="records")),
                "per_context": json.loads(per_context.to_json(orient="records")),
                "transfer": json.loads(change.to_json(orient="records")),
            }
        )
        return
    click.echo("Mean neighbourhood robustness per context (successes / non-colliding neighbours)")
    click.echo(per_context.to_string(index=False, float_format=lambda v: f"{v:.3f}"))
    click.echo()
    click.echo(f"Robustness transfer from {source}")
    click.echo(change.to_string(index=False, float_format=lambda v: f"{v:.3f}"))


# --------------------------------------------------------------------------------------- metrics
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
def metrics(annotations, table_path, as_json):  # fmt: skip
    """Seed 000's visual metrics Q1-Q3 of grasps in annotated photos.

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
        _echo_json(json.loads(table.to_json(orient="records")))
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
@click.option("--context", default=None, help="Use the trials of this context only.")
@click.option(
    "--test-size",
    type=click.FloatRange(0, 1, min_open=True, max_open=True),
    default=0.3,
    show_default=True,
    help="Fraction of grasps held out for testing.",
)
@click.option("--seed", type=click.IntRange(min=0), default=0, show_default=True)
@click.option(
    "--out",
    "models_out",
    type=click.Path(file_okay=False, path_type=Path),
    required=True,
    help="Folder for the models (.skops, threshold.json) and plots.",
)
@click.option("--json", "as_json", is_flag=True, help="Print the evaluation as JSON.")
@_shows_database_warnings
def train(sources, features, model_names, context, test_size, seed, models_out,
          as_json):  # fmt: skip
    """Train classifiers that predict success from quality metrics (seed 000) and test them on
    held-out grasps: ROC curves and AUC, the confusion matrix, accuracy.

    Sources are grasp databases (their simulated trials; success = the outcome) or CSV/Parquet
    tables with the metric columns and a label (e.g. from `grasplens metrics`). Models are saved
    with skops (and the threshold model as JSON), never pickled.

    \b
    Examples:
      grasplens train demo-out/soft --features q1,q2 --model all --out models
      grasplens train photos/metrics.csv --features q1,q2,q3 --model threshold,svc --out m2
    """
    from grasplens.learn import MODELS
    from grasplens.learn.pipeline import train_to_folder, training_table

    names = list(MODELS) if model_names == "all" else model_names.split(",")
    feature_list = [f.strip() for f in features.split(",") if f.strip()]
    table = training_table(list(sources), feature_list, context)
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
@click.option("--context", default=None, help="Use the trials of this context only.")
@click.option(
    "--out",
    "explain_out",
    type=click.Path(file_okay=False, path_type=Path),
    required=True,
    help="Folder for the explanation PNGs and JSON.",
)
@click.option("--json", "as_json", is_flag=True, help="Print the explanations as JSON.")
@_shows_database_warnings
def explain(sources, model_path, features, grasps, all_failures, limit, context, explain_out,
            as_json):  # fmt: skip
    """Contrastive explanations (seed 000): the query grasp beside the alternative grasp that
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
    feature_list = [f.strip() for f in features.split(",") if f.strip()]
    table = training_table(list(sources), feature_list, context)
    databases = [s for s in sources if Path(s).suffix.lower() not in TABLE_SUFFIXES]
    explanations = explain_to_folder(
        load_model(model_path), table, feature_list, explain_out, grasps=list(grasps),
        all_failures=all_failures, limit=limit, databases=databases,
    )  # fmt: skip
    if as_json:
        _echo_json([json.loads(e.to_json()) for e in explanations])
    else:
        for e in explanations:
            click.echo(f"{e.query_id} vs {e.alternative_id}: {e.sentence}")
    click.echo(f"{len(explanations)} explanation(s) -> {explain_out}", err=True)


# ---------------------------------------------------------------------------------------- report
@cli.command()
@click.argument("outs", nargs=-1, required=True, metavar="OUT...")
@click.option(
    "--html",
    "html_path",
    type=click.Path(dir_okay=False, path_type=Path),
    default=Path("report.html"),
    show_default=True,
    help="Where to write the report.",
)
@click.option(
    "--source",
    default="free_float",
    show_default=True,
    help="Source context of the transfer section.",
)
@click.option("--title", default="grasplens report", show_default=True)
@_shows_database_warnings
def report(outs, html_path, source, title):  # fmt: skip
    """Write a self-contained HTML report (opens offline) of one or several databases.

    Success rates per context, the successful grasp positions around each object per context
    (seed 001 Fig. 7), and the transfer from --source to the other contexts (Tables 2-4, MCC
    heat-map).

    \b
    Examples:
      grasplens report mug-db --html mug.html
      grasplens report demo-out/mug demo-out/box --source free_float --html both.html
    """
    from grasplens.report import write_simulation_report

    path = write_simulation_report(list(outs), html_path, title=title, source=source)
    click.echo(f"report: {path}")


# ------------------------------------------------------------------------------------------ demo
@cli.command()
@click.option("--out", type=click.Path(file_okay=False, path_type=Path), default=Path("demo-out"),
              show_default=True, help="Output folder: databases and report.html.")  # fmt: skip
@click.option("--hypotheses", type=click.IntRange(min=1), default=2000, show_default=True)
@click.option(
    "--soft-hypotheses",
    type=click.IntRange(min=1),
    default=150,
    show_default=True,
    help="Soft-hand grasps per planar shape.",
)
@click.option("--seed", type=click.IntRange(min=0), default=0, show_default=True)
@click.option("--workers", type=click.IntRange(min=1), default=None,
              help="Worker processes (default: number of cores).")  # fmt: skip
@click.option("--progress/--no-progress", default=True, show_default=True)
def demo(out: Path, hypotheses: int, soft_hypotheses: int, seed: int, workers: int | None,
         progress: bool) -> None:  # fmt: skip
    """Run both papers' experiments on built-in objects and write one HTML report.

    Seed 001: the mug and the box with the parallel jaw in free_float, table:0 and table:1
    (OUT/mug, OUT/box): success rates, successful grasp positions per context (Fig. 7), the
    transfer tables and MCC heat-map. Seed 000: the soft hand lowered onto four planar shapes
    (OUT/soft): which of Q1-Q3 predicts success next to the paper's finding, classifiers with
    ROC curves and confusion matrix, and explanations with pictures from below the table.
    Writes OUT/report.html. Rerunning resumes.

    \b
    Examples:
      grasplens demo --out demo-out
      grasplens demo --out demo-out --hypotheses 5000 --workers 2
    """
    from grasplens.demo import run_demo

    report = run_demo(out, hypotheses=hypotheses, soft_hypotheses=soft_hypotheses, seed=seed,
                      workers=workers,
                      progress_factory=lambda name: _Progress(name, enabled=progress))  # fmt: skip
    click.echo(f"report: {report}")


# ------------------------------------------------------------------------------------------ main
def _one_line_warning(message, category, filename, lineno, line=None) -> str:
    return f"warning: {message}\n"


def main(argv: list[str] | None = None) -> int:
    """Entry point of the console script; returns the exit status."""
    # A warning is one line for a person, not Python's file:line and source excerpt.
    warnings.formatwarning = _one_line_warning
    try:
        cli.main(args=argv, prog_name="grasplens", standalone_mode=False)
    except click.exceptions.Exit as exc:
        return exc.exit_code
    except click.ClickException as exc:
        click.echo(f"error: {exc.format_message()}", err=True)
        return EXIT_USAGE
    except GraspLensError as exc:
        click.echo(f"error: {exc}", err=True)
        return EXIT_ERROR
    except (KeyboardInterrupt, click.Abort):  # click turns a Ctrl-C into Abort
        click.echo("interrupted; rerun the same command to resume", err=True)
        return 130
    return 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
