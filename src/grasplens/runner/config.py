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
from grasplens.geometry.se3 import SE3
from grasplens.grippers import Gripper, get_gripper
from grasplens.sim.contexts import DEFAULT_TABLE_FRICTION, Context, parse_context
from grasplens.sim.sampler import SAMPLER_VERSION, NeighbourhoodSampler, SurfaceSampler
from grasplens.sim.scene import SimOptions

__all__ = ["Neighbourhood", "RunConfig", "load_run_objects"]


def _top_down(pose_world_obj: SE3):
    from grasplens.sim.top_down import TopDownSampler

    return TopDownSampler(pose_world_obj=pose_world_obj)


SAMPLERS = {"surface": lambda pose_world_obj: SurfaceSampler(), "top_down": _top_down}


@dataclass(frozen=True)
class Neighbourhood:
    """Which hypotheses to perturb, how many times and how much (SI units: m, rad).

    See :class:`grasplens.sim.sampler.NeighbourhoodSampler`.
    """

    parents: tuple[int, ...]
    k: int = 10
    translation: float = 0.005
    rotation: float = 0.05

    def __post_init__(self) -> None:
        if not self.parents:
            raise ConfigError("a neighbourhood run needs at least one parent hypothesis id")
        if any(int(p) != p or p < 0 for p in self.parents):
            raise ConfigError(f"parent ids {list(self.parents)}; expected non-negative integers")
        if len(set(self.parents)) != len(self.parents):
            raise ConfigError(f"parent ids {list(self.parents)} repeat an id; give each once")
        if int(self.k) != self.k or self.k < 1:
            raise ConfigError(f"k={self.k!r} neighbours; expected a positive integer")
        for name in ("translation", "rotation"):
            value = getattr(self, name)
            if not (np.isfinite(value) and value >= 0):
                raise ConfigError(f"{name} noise {value!r}; expected a number >= 0")

    def sampler(self) -> NeighbourhoodSampler:
        return NeighbourhoodSampler(k=self.k, translation=self.translation, rotation=self.rotation)


@dataclass(frozen=True)
class RunConfig:
    """A simulation run.

    objects : object specs (built-in name, size syntax or mesh path).
    preshapes : gripper preshapes; empty means the gripper's default, ("all",) every preshape.
    contexts : context names (``free_float``, ``table:K``).
    hypotheses : hypothesis ids 0 .. hypotheses-1 are run in every context and preshape.
    gripper_params : overrides of the gripper's parameters (e.g. ``grip_force``).
    neighbourhood : instead of ids 0 .. hypotheses-1, the perturbed neighbours of these parent
        hypotheses (then ``hypotheses`` = parents x k); see :meth:`with_neighbourhood`.
    sampler : "surface" (seed 001 eq. 2, the same object-frame pose in every context) or
        "top_down" (straight down onto the object as it rests in each context, for flat
        objects on a table; the same world-relative grasp in every context).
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
    neighbourhood: Neighbourhood | None = None
    sampler: str = "surface"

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
        if self.sampler not in SAMPLERS:
            raise ConfigError(
                f"unknown sampler {self.sampler!r}; expected one of {', '.join(SAMPLERS)}"
            )
        nb = self.neighbourhood
        if nb is not None and self.hypotheses != len(nb.parents) * nb.k:
            raise ConfigError(
                f"hypotheses={self.hypotheses} but the neighbourhood has {len(nb.parents)} "
                f"parents x {nb.k} neighbours; build it with RunConfig.with_neighbourhood"
            )
        # Fail early, at the boundary, on names that would only fail inside a worker.
        for name in self.contexts:
            self.context(name)
        self.resolved_preshapes()

    def with_neighbourhood(self, neighbourhood: Neighbourhood) -> RunConfig:
        """The same run (objects, gripper, contexts, seed, physics) on the neighbours of
        ``neighbourhood.parents`` instead of its own hypotheses."""
        return dataclasses.replace(
            self,
            neighbourhood=neighbourhood,
            hypotheses=len(neighbourhood.parents) * neighbourhood.k,
        )

    def hypothesis_ids(self) -> list[int]:
        """The ids this run simulates in every context and preshape."""
        if self.neighbourhood is None:
            return list(range(self.hypotheses))
        return self.neighbourhood.sampler().neighbour_ids(self.neighbourhood.parents).tolist()

    def make_sampler(self, pose_world_obj: SE3):
        """The sampler of this run in a context where the object rests at ``pose_world_obj``."""
        base = SAMPLERS[self.sampler](pose_world_obj)
        if self.neighbourhood is None:
            return base
        return dataclasses.replace(self.neighbourhood.sampler(), base=base)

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
        d.pop("sampler_version", None)  # checked by the resume comparison, not a field
        d["sim"] = SimOptions(**d["sim"])
        d["gripper_params"] = {
            k: tuple(v) if isinstance(v, list) else v
            for k, v in d["gripper_params"].items()
            if k != "name"
        }
        for key in ("objects", "contexts", "preshapes"):
            d[key] = tuple(d[key])
        if d.get("neighbourhood") is not None:
            nb = dict(d["neighbourhood"])
            nb["parents"] = tuple(nb["parents"])
            d["neighbourhood"] = Neighbourhood(**nb)
        return cls(**d)

    def to_dict(self) -> dict:
        """JSON-friendly form, stored in run.json and compared on resume."""
        d = dataclasses.asdict(self)
        d["objects"] = list(self.objects)
        d["contexts"] = list(self.contexts)
        d["preshapes"] = list(self.resolved_preshapes())
        d["gripper_params"] = self.make_gripper().config()
        if self.neighbourhood is not None:
            d["neighbourhood"]["parents"] = list(self.neighbourhood.parents)
        d["sampler_version"] = SAMPLER_VERSION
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
