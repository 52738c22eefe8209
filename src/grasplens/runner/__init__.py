"""Executing simulation runs: configuration, its resolved plan, local and Ray backends, resume.

Every name is imported from its module on first use (``_EXPORTS``; see
:mod:`grasplens`), so importing the package loads none of them.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from grasplens.runner.config import Neighbourhood, RunConfig, load_run_config
    from grasplens.runner.local import RunStats, default_workers, plan_batches, simulate
    from grasplens.runner.plan import RunPlan

__all__ = [
    "Neighbourhood",
    "RunConfig",
    "RunPlan",
    "RunStats",
    "default_workers",
    "load_run_config",
    "plan_batches",
    "simulate",
]

#: Where each lazily imported name of ``__all__`` is defined.
_EXPORTS: dict[str, str] = {
    "Neighbourhood": "grasplens.runner.config",
    "RunConfig": "grasplens.runner.config",
    "RunPlan": "grasplens.runner.plan",
    "RunStats": "grasplens.runner.local",
    "default_workers": "grasplens.runner.local",
    "load_run_config": "grasplens.runner.config",
    "plan_batches": "grasplens.runner.local",
    "simulate": "grasplens.runner.local",
}

if not TYPE_CHECKING:  # type checkers see the imports above, not a catch-all __getattr__

    def __getattr__(name: str) -> object:
        from grasplens import _lazy_attribute

        return _lazy_attribute(__name__, _EXPORTS, name)

    def __dir__() -> list[str]:
        return sorted({*globals(), *__all__})
