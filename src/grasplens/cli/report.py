"""``grasplens report`` and ``grasplens demo``: the self-contained HTML report of databases, and
the four papers' experiments on built-in objects run into one such report.

The help texts name the papers by the short names of :data:`grasplens.report.papers.PAPERS`
(repeated here, as help text is written before any module is imported; a test checks they
match)."""

from __future__ import annotations

from pathlib import Path

import click

from grasplens.cli.common import Progress, cli, progress_option, shows_database_warnings

__all__ = ["REPORT_FILE", "demo", "report"]

#: The file ``report --out DIR`` writes in DIR (and ``demo`` in its OUT).
REPORT_FILE = "report.html"


def _given(name: str) -> bool:
    """Whether the option ``name`` of the running command was given (not its default)."""
    source = click.get_current_context().get_parameter_source(name)
    return source is not click.core.ParameterSource.DEFAULT


@cli.command()
@click.argument("outs", nargs=-1, required=True, metavar="DATABASE...")
@click.option(
    "--out",
    "out",
    type=click.Path(file_okay=False, path_type=Path),
    default=Path("."),
    show_default=True,
    help=f"Output folder: the report is OUT/{REPORT_FILE} (the folder is made if needed).",
)
# The old spelling (a file, not a folder): still written where asked, with a note.
@click.option("--html", "html_path", type=click.Path(dir_okay=False, path_type=Path),
              default=None, hidden=True)  # fmt: skip
@click.option(
    "--source",
    default="free_float",
    show_default=True,
    help="Source context of the transfer section (databases without the default one get a "
    "note instead of the section).",
)
@click.option("--title", default="grasplens report", show_default=True)
@progress_option
@shows_database_warnings
def report(outs: tuple[str, ...], out: Path, html_path: Path | None, source: str, title: str,
           progress: bool) -> None:  # fmt: skip
    """Write a self-contained HTML report (opens offline) of one or several databases.

    Success rates per context, the successful grasp positions around each object per context
    (Fig. 7 of the paper "Context transfer of grasp databases"), and the transfer from --source
    to the other contexts (its Tables 2-4, MCC heat-map). Writes OUT/report.html.

    \b
    Examples:
      grasplens report mug-db --out mug-report
      grasplens report demo-out/mug demo-out/can --source free_float --out both
    """
    from grasplens.report import write_simulation_report
    from grasplens.report.simulation import database_contexts

    contexts = database_contexts(list(outs))  # every folder checked before any work
    if source not in contexts and _given("source"):
        raise click.BadParameter(
            f"{source!r} is not a context of the databases; expected one of {', '.join(contexts)}",
            param_hint="'--source'",
        )
    if html_path is not None:
        if _given("out"):
            raise click.UsageError(
                f"--html {html_path} and --out {out} both given; give --out DIR only (the "
                f"report is DIR/{REPORT_FILE})"
            )
        click.echo(
            f"note: --html FILE is now --out DIR (the report is DIR/{REPORT_FILE}); "
            f"writing {html_path} as asked",
            err=True,
        )
    path = html_path if html_path is not None else out / REPORT_FILE
    with Progress("report", enabled=progress, unit="steps") as bar:
        written = write_simulation_report(list(outs), path, title=title, source=source,
                                          progress=bar)  # fmt: skip
    click.echo(f"report: {written}")


@cli.command()
@click.option("--out", type=click.Path(file_okay=False, path_type=Path), default=Path("demo-out"),
              show_default=True, help=f"Output folder: databases and {REPORT_FILE}.")  # fmt: skip
@click.option("--hypotheses", type=click.IntRange(min=1), default=2000, show_default=True)
@click.option(
    "--soft-hypotheses",
    type=click.IntRange(min=1),
    default=150,
    show_default=True,
    help="Soft-hand grasps per planar shape.",
)
@click.option("--sweep-samples", type=click.IntRange(min=1), default=1000, show_default=True,
              help="Neural-network success prediction: lift-and-shake trials of the "
                   "parameter sweep.")  # fmt: skip
@click.option("--epochs", type=click.IntRange(min=1), default=1000, show_default=True,
              help="Neural-network success prediction: the network's training epochs (the "
                   "paper: 1000).")  # fmt: skip
@click.option("--session-trials", type=click.IntRange(min=1), default=2, show_default=True,
              help="Power grasp on incomplete point clouds: grasps per test session of the "
                   "learning session (the paper: 20); 5x as many exploratory grasps.")  # fmt: skip
@click.option("--seed", type=click.IntRange(min=0, max=2**32 - 1), default=0, show_default=True,
              help="Random seed of the runs and the models (scikit-learn's range).")  # fmt: skip
@click.option("--workers", type=click.IntRange(min=1), default=None,
              help="Worker processes (default: number of cores).")  # fmt: skip
@progress_option
def demo(out: Path, hypotheses: int, soft_hypotheses: int, sweep_samples: int, epochs: int,
         session_trials: int, seed: int, workers: int | None,
         progress: bool) -> None:  # fmt: skip
    """Run the four papers' experiments on built-in objects and write one HTML report.

    Context transfer of grasp databases: the mug and a 5 cm wide can with the parallel jaw in
    free_float, table:0 and table:1 (OUT/mug, OUT/can): success rates,
    successful grasp positions per context (Fig. 7), the transfer tables and MCC heat-map.
    Soft-gripper visual metrics: the soft hand lowered onto four planar shapes (OUT/soft): which
    of Q1-Q3 predicts success next to the paper's finding, classifiers with ROC curves and
    confusion matrix, and explanations with pictures from below the table. Neural-network
    success prediction: a parameter sweep (OUT/sweep; position, force, angle, object type, each
    labelled by a lift-and-shake trial) and the success predictor beside logistic regression and
    gradient boosting, with the paper's figures (needs PyTorch: pip install 'grasplens[nn]').
    Power grasp on incomplete point clouds: a power grasp planned on a rendered partial cloud of
    a cylinder and executed with the three-finger hand, then a short learning session (needs
    OpenGL: MUJOCO_GL=egl). Writes OUT/report.html. Rerunning resumes.

    \b
    Examples:
      grasplens demo --out demo-out
      grasplens demo --out demo-out --hypotheses 5000 --workers 2
      grasplens demo --out demo-out --sweep-samples 10000
    """
    from grasplens.demo import run_demo

    path = run_demo(out, hypotheses=hypotheses, soft_hypotheses=soft_hypotheses,
                    sweep_samples=sweep_samples, epochs=epochs,
                    session_trials=session_trials, seed=seed, workers=workers,
                    progress_factory=lambda name, unit: Progress(name, enabled=progress,
                                                                 unit=unit))  # fmt: skip
    click.echo(f"report: {path}")
