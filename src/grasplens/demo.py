"""The demo: every paper's experiment on built-in objects, summarised in one HTML report.

Seed 001: the mug and box simulated in three contexts; seed 000: the soft hand on four planar
shapes; seed 003: a small parameter sweep and the success predictor beside its baselines; seed
002: a power grasp planned on a rendered partial cloud and executed, and a short learning
session. It is the quick start of the README and a smoke test of the whole pipeline; later
features add their sections to the same report.
"""

from __future__ import annotations

from collections.abc import Callable
from contextlib import AbstractContextManager, nullcontext
from pathlib import Path
from typing import TYPE_CHECKING, TypeAlias

from grasplens.runner import RunConfig, simulate

if TYPE_CHECKING:
    from grasplens.report import Section

__all__ = ["DEMO_OBJECTS", "DEMO_CONTEXTS", "run_demo"]

#: Objects of the context-transfer experiment: folder name under OUT -> object spec. The
#: parallel jaw (6.8 cm opening) succeeds on both in every context (a 5 cm wide can); the
#: built-in 5 x 15 x 20 cm box and a 5 x 6 x 15 cm one got no success on the table.
DEMO_OBJECTS: dict[str, str] = {"mug": "mug", "can": "cylinder:0.025x0.12"}
DEMO_CONTEXTS = ("free_float", "table:0", "table:1")
#: Seed 000's experiment: the soft hand lowered onto four planar shapes on the table.
SOFT_OBJECTS = ("triangle", "star", "blob", "zigzag")
#: Seed 002: the object whose partial cloud is planned on, and the learning session's size
#: (grasps per test session; 5x as many exploratory ones, as many per object overall).
PLAN_OBJECT = "cylinder:0.03x0.12"
SESSION_TRIALS = 2

#: Called with a step's name and what it counts ("trials", "epochs"); entering it gives the
#: step's ``progress(done, total)`` callback (or None).
ProgressFactory: TypeAlias = Callable[
    [str, str], AbstractContextManager[Callable[[int, int], None] | None]
]


def run_demo(
    out: str | Path,
    *,
    hypotheses: int = 2000,
    soft_hypotheses: int = 150,
    sweep_samples: int = 1000,
    epochs: int = 1000,
    session_trials: int = SESSION_TRIALS,
    seed: int = 0,
    workers: int | None = None,
    progress_factory: ProgressFactory | None = None,
) -> Path:
    """Simulate the demo into ``out`` and write ``out/report.html``.

    ``out/mug`` and ``out/can``: the parallel jaw in free float and on the table in two poses
    (seed 001). ``out/soft``: the soft hand lowered onto the four planar shapes (seed 000),
    ``soft_hypotheses`` grasps per shape. ``out/sweep``: seed 003's parameter sweep,
    ``sweep_samples`` lift-and-shake trials, on which the network (``epochs``), logistic
    regression and gradient boosting are trained; without PyTorch that section says how to
    install it and the rest of the report is written as usual. Seed 002: a grasp planned on a
    rendered partial cloud of :data:`PLAN_OBJECT` and executed with the three-finger hand, and a
    learning session of ``session_trials`` grasps per test session (needs OpenGL for the
    virtual camera; without it the section says why).
    """
    from grasplens.report import (
        simulation_meta,
        simulation_sections,
        transfer_sections,
        visual_sections,
        write_report,
    )

    out = Path(out)
    runs = [
        (name, RunConfig(objects=(spec,), contexts=DEMO_CONTEXTS, hypotheses=hypotheses, seed=seed))
        for name, spec in DEMO_OBJECTS.items()
    ]
    soft = RunConfig(
        objects=SOFT_OBJECTS, contexts=("table:0",), hypotheses=soft_hypotheses, seed=seed,
        gripper="soft_hand", sampler="top_down",
    )  # fmt: skip
    folders = []
    for name, config in [*runs, ("soft", soft)]:
        folder = out / name
        bar = progress_factory(f"demo {name}", "trials") if progress_factory else nullcontext()
        with bar as callback:
            simulate(config, folder, workers=workers, progress=callback)
        folders.append(folder)
    solid, soft_folder = folders[:-1], folders[-1]
    sections = simulation_sections(solid) + transfer_sections(solid)
    sections += visual_sections(soft_folder)
    sections += _predictor_sections(out / "sweep", sweep_samples, epochs, seed, workers,
                                    progress_factory)  # fmt: skip
    sections += _power_grasp_sections(session_trials, seed, progress_factory)
    return write_report(out / "report.html", "grasplens demo", sections, simulation_meta(folders))


def _predictor_sections(
    folder: Path,
    samples: int,
    epochs: int,
    seed: int,
    workers: int | None,
    progress_factory: ProgressFactory | None,
) -> list[Section]:
    """Seed 003: the sweep into ``folder``, the three models on it, their report section."""
    from grasplens.errors import LearnError
    from grasplens.learn.fnn import import_torch
    from grasplens.report import Section, fnn_sections, paragraph_html
    from grasplens.report.papers import PAPERS
    from grasplens.runner.sweep import SweepConfig, run_sweep

    try:
        import_torch()
    except LearnError as exc:
        title = f"Success from operating parameters: {PAPERS['seed003'].short}"
        return [Section(title, paragraph_html(f"Not run: {exc}"))]
    bar = progress_factory("demo sweep", "trials") if progress_factory else nullcontext()
    with bar as callback:
        run_sweep(SweepConfig(samples=samples, seed=seed), folder, workers=workers,
                  progress=callback)  # fmt: skip
    from grasplens.learn.fnn_study import run_study

    bar = progress_factory("demo training", "epochs") if progress_factory else nullcontext()
    with bar as callback:
        study = run_study(folder, seed=seed, epochs=epochs, progress=callback)
    return fnn_sections(study)


def _power_grasp_sections(
    trials: int, seed: int, progress_factory: ProgressFactory | None
) -> list[Section]:
    """Seed 002: plan a grasp on a rendered partial cloud, execute it, and a short session."""
    import numpy as np

    from grasplens.errors import SimulationError
    from grasplens.grippers import SDH2
    from grasplens.planning import plan_grasp, simulated_cloud
    from grasplens.planning.arm import build_arm
    from grasplens.planning.execution import execute_grasp, plan_power_grasp
    from grasplens.planning.session import SessionConfig, run_session, standing_context
    from grasplens.report import Section, image_html, paragraph_html
    from grasplens.report.papers import PAPERS
    from grasplens.report.planning import planning_sections
    from grasplens.report.power_grasp import executed_grasp_picture, power_grasp_sections
    from grasplens.sim.scene import build_scene

    obj, context, _ = standing_context(PLAN_OBJECT)
    try:
        cloud = simulated_cloud(PLAN_OBJECT, seed=seed, context=context.name)
    except SimulationError as exc:
        title = f"Power grasp plan: {PAPERS['seed002'].short}"
        return [Section(title, paragraph_html(f"Not run: {exc}"))]
    plan = plan_grasp(cloud.points, "explore", viewpoint=cloud.viewpoint, seed=seed)
    sections = planning_sections(plan)
    chosen, candidates = plan.chosen, plan.candidates
    if chosen is not None and candidates is not None:
        scene = build_scene(obj, SDH2, context)
        rng = np.random.default_rng(seed)
        pose, _notes = plan_power_grasp(scene, build_arm(), chosen.point, chosen.normal, rng)
        if pose is not None:
            region = int(candidates.region[chosen.candidate])
            n_region = next(r.n_points for r in plan.regions if r.id == region)
            done = execute_grasp(scene, pose.pose_world_tcp, n_region)
            verdict = "held it through the lift" if done.lifted else f"ended in {done.outcome}"
            body = paragraph_html(
                f"The chosen grasp on {PLAN_OBJECT}, executed with the three-finger hand's "
                f"power preshape (ccyl) from a {pose.gap * 100:.0f} cm palm gap, "
                f"{verdict}; the fingers deviated {done.deviation:.3f} rad from their "
                f"commanded closing (the paper's measure: {done.measure:.2e} rad per region "
                "point)."
            )
            png = executed_grasp_picture(PLAN_OBJECT, pose.pose_world_tcp, chosen.normal)
            if png is not None:  # None without OpenGL: the sentence stands alone
                body += image_html(png, "the planned grasp, executed",
                                   f"The hand closed on {PLAN_OBJECT} at the planned pose, "
                                   "seen from the side.")  # fmt: skip
            sections.append(Section("The planned grasp, executed", body))
    bar = progress_factory("demo grasp session", "grasps") if progress_factory else nullcontext()
    with bar as callback:
        session = run_session(SessionConfig.scaled(trials, seed=seed), progress=callback)
    return sections + power_grasp_sections(session)
