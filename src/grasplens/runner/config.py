"""The configuration of a simulation run: what a ``run.json`` records and a resume compares.

Only what changes results belongs here (objects, gripper and its parameters, preshapes,
contexts, number of hypotheses, seed, physics settings); how the run is executed (workers,
backend, progress bar) does not, so a run may resume with a different number of workers.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field

import numpy as np

from grasplens.errors import ConfigError
from grasplens.grippers import Gripper, get_gripper
from grasplens.sim.contexts import DEFAULT_TABLE_FRICTION, Context, parse_context
from grasplens.sim.scene import SimOptions

__all__ = ["RunConfig", "load_run_objects"]


@dataclass(frozen=True)
class RunConfig:
    """A simulation run.

    objects : object specs (built-in name, size syntax or mesh path).
    preshapes : gripper preshapes; empty means the gripper's default, ("all",) every preshape.
    contexts : context names (``free_float``, ``table:K``).
    hypotheses : hypothesis ids 0 .. hypotheses-1 are run in every context and preshape.
    gripper_params : overrides of the gripper's parameters (e.g. ``grip_force``).
    """

    objects: tuple[str, ...]
    contexts: tuple[str, ...] = ("free_float",)
    hypotheses: int = 1000
    seed: int = 0
    gripper: str = "parallel_jaw"
    preshapes: tuple[str, ...] = ()
    gripper_params: dict = field(default_factory=dict)
    friction: float = SimOptions.friction
    table_friction: float = DEFAULT_TABLE_FRICTION
    mass: float | None = None
    density: float = 500.0
    decomposition: str = "coacd"
    sim: SimOptions = SimOptions()

    def __post_init__(self) -> None:
        if not self.objects:
            raise ConfigError("a run needs at least one object")
        if not self.contexts:
            raise ConfigError("a run needs at least one context")
        if len(set(self.contexts)) != len(self.contexts):
            raise ConfigError(f"contexts {list(self.contexts)} repeat a name; give each once")
        if int(self.hypotheses) != self.hypotheses or self.hypotheses < 1:
            raise ConfigError(f"hypotheses={self.hypotheses!r}; expected a positive integer")
        if int(self.seed) != self.seed or self.seed < 0:
            raise ConfigError(f"seed={self.seed!r}; expected a non-negative integer")
        if not (np.isfinite(self.friction) and self.friction >= 0):
            raise ConfigError(f"friction={self.friction!r}; expected a number >= 0")
        if self.mass is not None and not (np.isfinite(self.mass) and self.mass > 0):
            raise ConfigError(f"mass={self.mass!r} kg; expected a positive number")
        if not (np.isfinite(self.density) and self.density > 0):
            raise ConfigError(f"density={self.density!r} kg/m^3; expected a positive number")
        object.__setattr__(self, "sim", dataclasses.replace(self.sim, friction=self.friction))
        # Fail early, at the boundary, on names that would only fail inside a worker.
        for name in self.contexts:
            self.context(name)
        self.resolved_preshapes()

    def make_gripper(self) -> Gripper:
        return get_gripper(self.gripper, **self.gripper_params)

    def resolved_preshapes(self) -> tuple[str, ...]:
        gripper = self.make_gripper()
        if not self.preshapes:
            return gripper.preshapes[:1]
        if self.preshapes == ("all",):
            return gripper.preshapes
        for p in self.preshapes:
            gripper.check_preshape(p)
        return self.preshapes

    def context(self, name: str) -> Context:
        return parse_context(name, table_friction=self.table_friction)

    @classmethod
    def from_dict(cls, d: dict) -> RunConfig:
        """The configuration :meth:`to_dict` wrote (e.g. ``read_run_config(out)``)."""
        d = dict(d)
        d["sim"] = SimOptions(**d["sim"])
        d["gripper_params"] = {
            k: tuple(v) if isinstance(v, list) else v
            for k, v in d["gripper_params"].items()
            if k != "name"
        }
        for key in ("objects", "contexts", "preshapes"):
            d[key] = tuple(d[key])
        return cls(**d)

    def to_dict(self) -> dict:
        """JSON-friendly form, stored in run.json and compared on resume."""
        d = dataclasses.asdict(self)
        d["objects"] = list(self.objects)
        d["contexts"] = list(self.contexts)
        d["preshapes"] = list(self.resolved_preshapes())
        d["gripper_params"] = self.make_gripper().config()
        return d


def load_run_objects(config: RunConfig) -> list:
    """The run's objects, loaded as the configuration says (mass, density, decomposition)."""
    from grasplens.objects import load_object

    return [
        load_object(
            spec, mass=config.mass, density=config.density, decomposition=config.decomposition
        )
        for spec in config.objects
    ]
