"""The demo: built-in mug and box, simulated in three contexts, summarised in one HTML report.

It is the quick start of the README and a smoke test of the whole pipeline; later features add
their sections to the same report.
"""

from __future__ import annotations

from collections.abc import Callable
from contextlib import AbstractContextManager, nullcontext
from pathlib import Path
from typing import TypeAlias

from grasplens.runner import RunConfig, simulate

__all__ = ["DEMO_OBJECTS", "DEMO_CONTEXTS", "run_demo"]

DEMO_OBJECTS = ("mug", "box")
DEMO_CONTEXTS = ("free_float", "table:0", "table:1")
#: Seed 000's experiment: the soft hand lowered onto four planar shapes on the table.
SOFT_OBJECTS = ("triangle", "star", "blob", "zigzag")

#: Called with a run's name; entering it gives simulate's ``progress(done, total)`` (or None).
ProgressFactory: TypeAlias = Callable[
    [str], AbstractContextManager[Callable[[int, int], None] | None]
]


def run_demo(
    out: str | Path,
    *,
    hypotheses: int = 2000,
    soft_hypotheses: int = 150,
    seed: int = 0,
    workers: int | None = None,
    progress_factory: ProgressFactory | None = None,
) -> Path:
    """Simulate the demo into ``out`` and write ``out/report.html``.

    ``out/mug`` and ``out/box``: the parallel jaw in free float and on the table in two poses
    (seed 001). ``out/soft``: the soft hand lowered onto the four planar shapes (seed 000),
    ``soft_hypotheses`` grasps per shape.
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
        (name, RunConfig(objects=(name,), contexts=DEMO_CONTEXTS, hypotheses=hypotheses, seed=seed))
        for name in DEMO_OBJECTS
    ]
    soft = RunConfig(
        objects=SOFT_OBJECTS, contexts=("table:0",), hypotheses=soft_hypotheses, seed=seed,
        gripper="soft_hand", sampler="top_down",
    )  # fmt: skip
    folders = []
    for name, config in [*runs, ("soft", soft)]:
        folder = out / name
        bar = progress_factory(f"demo {name}") if progress_factory else nullcontext()
        with bar as callback:
            simulate(config, folder, workers=workers, progress=callback)
        folders.append(folder)
    solid, soft_folder = folders[:-1], folders[-1]
    sections = simulation_sections(solid) + transfer_sections(solid)
    sections += visual_sections(soft_folder)
    return write_report(out / "report.html", "grasplens demo", sections, simulation_meta(folders))
