"""Grasp simulation in MuJoCo: contexts, hypothesis sampling (seed 001 eq. 2), scenes, trials,
and a virtual depth / stereo camera (seed 002)."""

from grasplens.sim.batch import BatchTask, run_batch
from grasplens.sim.camera import (
    CameraIntrinsics,
    DepthNoise,
    camera_scene,
    look_at,
    render_depth,
    render_stereo,
)
from grasplens.sim.contexts import Context, parse_context
from grasplens.sim.render import bottom_view, render_bottom_view
from grasplens.sim.sampler import Hypotheses, SurfaceSampler, hypothesis_rng
from grasplens.sim.scene import Scene, SimOptions, build_scene
from grasplens.sim.top_down import TopDownSampler
from grasplens.sim.trial import OUTCOMES, TrialResult, close_grasp, run_trial

__all__ = [
    "OUTCOMES",
    "BatchTask",
    "CameraIntrinsics",
    "Context",
    "DepthNoise",
    "Hypotheses",
    "Scene",
    "SimOptions",
    "SurfaceSampler",
    "TopDownSampler",
    "TrialResult",
    "bottom_view",
    "build_scene",
    "camera_scene",
    "close_grasp",
    "hypothesis_rng",
    "look_at",
    "parse_context",
    "render_bottom_view",
    "render_depth",
    "render_stereo",
    "run_batch",
    "run_trial",
]
