"""Executing simulation runs: configuration, its resolved plan, local and Ray backends, resume."""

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
