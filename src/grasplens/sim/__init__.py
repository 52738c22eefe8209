"""Grasp simulation in MuJoCo: contexts, hypothesis sampling (seed 001 eq. 2), scenes, trials,
and a virtual depth / stereo camera (seed 002).

Every name is imported from its module on first use (``_EXPORTS``; see
:mod:`grasplens`), so importing the package loads none of them.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

if TYPE_CHECKING:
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

#: Where each lazily imported name of ``__all__`` is defined.
_EXPORTS: dict[str, str] = {
    "OUTCOMES": "grasplens.sim.trial",
    "BatchTask": "grasplens.sim.batch",
    "CameraIntrinsics": "grasplens.sim.camera",
    "Context": "grasplens.sim.contexts",
    "DepthNoise": "grasplens.sim.camera",
    "Hypotheses": "grasplens.sim.sampler",
    "Scene": "grasplens.sim.scene",
    "SimOptions": "grasplens.sim.scene",
    "SurfaceSampler": "grasplens.sim.sampler",
    "TopDownSampler": "grasplens.sim.top_down",
    "TrialResult": "grasplens.sim.trial",
    "bottom_view": "grasplens.sim.render",
    "build_scene": "grasplens.sim.scene",
    "camera_scene": "grasplens.sim.camera",
    "close_grasp": "grasplens.sim.trial",
    "hypothesis_rng": "grasplens.sim.sampler",
    "look_at": "grasplens.sim.camera",
    "parse_context": "grasplens.sim.contexts",
    "render_bottom_view": "grasplens.sim.render",
    "render_depth": "grasplens.sim.camera",
    "render_stereo": "grasplens.sim.camera",
    "run_batch": "grasplens.sim.batch",
    "run_trial": "grasplens.sim.trial",
}

if not TYPE_CHECKING:  # type checkers see the imports above, not a catch-all __getattr__

    def __getattr__(name: str) -> object:
        from grasplens import _lazy_attribute

        return _lazy_attribute(__name__, _EXPORTS, name)

    def __dir__() -> list[str]:
        return sorted({*globals(), *__all__})
