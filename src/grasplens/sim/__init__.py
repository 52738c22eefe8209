"""Grasp simulation in MuJoCo: contexts, hypothesis sampling (seed 001 eq. 2), scenes, trials."""

from grasplens.sim.batch import BatchTask, run_batch
from grasplens.sim.contexts import Context, parse_context
from grasplens.sim.sampler import Hypotheses, SurfaceSampler, hypothesis_rng
from grasplens.sim.scene import Scene, SimOptions, build_scene
from grasplens.sim.trial import OUTCOMES, TrialResult, run_trial

__all__ = [
    "OUTCOMES",
    "BatchTask",
    "Context",
    "Hypotheses",
    "Scene",
    "SimOptions",
    "SurfaceSampler",
    "TrialResult",
    "build_scene",
    "hypothesis_rng",
    "parse_context",
    "run_batch",
    "run_trial",
]
