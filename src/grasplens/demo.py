"""The demo: built-in mug and box, simulated in three contexts, summarised in one HTML report.

It is the quick start of the README and a smoke test of the whole pipeline; later features add
their sections to the same report.
"""

from __future__ import annotations

from collections.abc import Callable
from contextlib import nullcontext
from pathlib import Path

from grasplens.runner import RunConfig, simulate

__all__ = ["DEMO_OBJECTS", "DEMO_CONTEXTS", "run_demo"]

DEMO_OBJECTS = ("mug", "box")
DEMO_CONTEXTS = ("free_float", "table:0", "table:1")


def run_demo(
    out: str | Path,
    *,
    hypotheses: int = 2000,
    seed: int = 0,
    workers: int | None = None,
    progress_factory: Callable[[str], object] | None = None,
) -> Path:
    """Simulate the demo objects into ``out/<object>`` and write ``out/report.html``."""
    from grasplens.report import write_simulation_report

    out = Path(out)
    folders = []
    for name in DEMO_OBJECTS:
        config = RunConfig(
            objects=(name,), contexts=DEMO_CONTEXTS, hypotheses=hypotheses, seed=seed
        )
        folder = out / name
        bar = progress_factory(f"demo {name}") if progress_factory else nullcontext()
        with bar as callback:
            simulate(config, folder, workers=workers, progress=callback)
        folders.append(folder)
    return write_simulation_report(folders, out / "report.html", title="grasplens demo")
