"""``grasplens report`` and ``grasplens demo``: the self-contained HTML report of databases, and
the four papers' experiments on built-in objects run into one such report.

The help texts name the papers by the short names of :data:`grasplens.report.papers.PAPERS`
(repeated here, since importing the report package would load matplotlib for ``--help``; a test
checks they match)."""

from __future__ import annotations

from pathlib import Path

import click

from grasplens.cli.common import Progress, cli, shows_database_warnings

__all__ = ["demo", "report"]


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
@shows_database_warnings
def report(outs: tuple[str, ...], html_path: Path, source: str, title: str) -> None:
    """Write a self-contained HTML report (opens offline) of one or several databases.

    Success rates per context, the successful grasp positions around each object per context
    (Fig. 7 of the paper "Context transfer of grasp databases"), and the transfer from --source
    to the other contexts (its Tables 2-4, MCC heat-map).

    \b
    Examples:
      grasplens report mug-db --html mug.html
      grasplens report demo-out/mug demo-out/can --source free_float --html both.html
    """
    from grasplens.report import write_simulation_report

    path = write_simulation_report(list(outs), html_path, title=title, source=source)
    click.echo(f"report: {path}")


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
@click.option("--progress/--no-progress", default=True, show_default=True)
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
