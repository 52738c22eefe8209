"""Executing simulation runs: configuration, the local process-pool backend, resume."""

from grasplens.runner.config import Neighbourhood, RunConfig
from grasplens.runner.local import RunStats, default_workers, plan_batches, simulate

__all__ = ["Neighbourhood", "RunConfig", "RunStats", "default_workers", "plan_batches", "simulate"]
