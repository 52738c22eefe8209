"""The configuration of a simulation run: what a ``run.json`` records and a resume compares.

Only what changes results belongs here (objects, gripper and its parameters, preshapes,
contexts, number of hypotheses, seed, physics settings); how the run is executed (workers,
backend, progress bar) does not, so a run may resume with a different number of workers. A
neighbourhood run's parents and noise are a :class:`~grasplens.runner.neighbourhood.Neighbourhood`
(imported here too); the checks of a stored configuration's keys and types are in
:mod:`grasplens.runner.stored_config`.
"""

from __future__ import annotations

import dataclasses
import os
from collections.abc import Callable
from dataclasses import InitVar, dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from grasplens._numbers import is_finite_number
from grasplens.errors import ConfigError
from grasplens.geometry.se3 import SE3
from grasplens.grippers import Gripper, get_gripper
from grasplens.objects.loading import MAX_FACES
from grasplens.objects.mass import check_density, check_mass
from grasplens.runner.neighbourhood import (
    MAX_NEIGHBOURS,
    MAX_ROTATION,
    MAX_TRANSLATION,
    Neighbourhood,
)
from grasplens.runner.stored_config import check_config_dict
from grasplens.sim.context_files import resolve_context
from grasplens.sim.contexts import (
    CONTEXT_KINDS,
    DEFAULT_TABLE_FRICTION,
    MAX_FRICTION,
    Context,
    is_context_file,
)
from grasplens.sim.given import GivenPoses, GivenSampler, read_given_poses, tcp_offset_pose
from grasplens.sim.sampler import SAMPLER_VERSION, Sampler, SurfaceSampler
from grasplens.sim.scene import SimOptions
from grasplens.sim.trial import TRIAL_VERSION

if TYPE_CHECKING:
    from grasplens.objects.model import ObjectModel
    from grasplens.runner.plan import RunPlan

__all__ = [
    "MAX_HYPOTHESES",
    "MAX_NEIGHBOURS",
    "MAX_ROTATION",
    "MAX_TRANSLATION",
    "MAX_SEED",
    "Neighbourhood",
    "RunConfig",
    "load_run_config",
    "load_run_objects",
]

#: The largest seed: seeds are stored as int64 and key NumPy's Philox generator.
MAX_SEED = 2**63 - 1
#: The most hypotheses per object, context and preshape in one run (ids are stored as int64;
#: at about 300 trials/s per core a billion is decades of one core).
MAX_HYPOTHESES = 10**9


def _top_down(pose_world_obj: SE3) -> Sampler:
    from grasplens.sim.top_down import TopDownSampler

    return TopDownSampler(pose_world_obj=pose_world_obj)


#: The sampler name of a run on poses given in a file (``hypotheses_from``).
GIVEN_SAMPLER = "given"

SAMPLERS: dict[str, Callable[[SE3], Sampler]] = {
    "surface": lambda pose_world_obj: SurfaceSampler(),
    "top_down": _top_down,
}


@dataclass(frozen=True)
class RunConfig:
    """A simulation run.

    objects : object specs (built-in name, size syntax or mesh path).
    preshapes : gripper preshapes; empty means the gripper's default, ("all",) every preshape.
    contexts : context names (``free_float``, ``table:K``, ``bin:K``, ``shelf:K``) or TOML context
        files (paths ending in ``.toml``); kept canonical (``table:0``; a file's absolute path).
        Trials are stored under each context's name (:meth:`context_names`).
    hypotheses : hypothesis ids 0 .. hypotheses-1 are run in every context and preshape.
    gripper_params : overrides of the gripper's parameters (e.g. ``grip_force``).
    neighbourhood : instead of ids 0 .. hypotheses-1, the perturbed neighbours of these parent
        hypotheses (then ``hypotheses`` = parents x k); see :meth:`with_neighbourhood`.
    sampler : "surface" (seed 001 eq. 2, the same object-frame pose in every context) or
        "top_down" (straight down onto the object as it rests in each context, for flat
        objects on a table; the same world-relative grasp in every context).
    max_faces : mesh files with more faces are refused (see ``grasplens.objects.MAX_FACES``);
        recorded in run.json only when not the default.
    hypotheses_from : a file of given grasp poses (CSV/Parquet ``x y z qw qx qy qz [id]``,
        NPY (N, 4, 4), ACRONYM ``.h5``; see :mod:`grasplens.sim.given`) simulated instead of
        sampled; kept as its absolute path. The file is read when the configuration is made:
        ``hypotheses`` becomes its number of poses (the value given is replaced), the ids are its
        ``id`` column (else 0 .. N-1) and ``sampler`` is ``"given"``.
    tcp_offset : (x, y, z, qw, qx, qy, qz), m and unit quaternion: grasplens' TCP in the file's
        gripper frame (T_gripper_tcp); each pose becomes pose_obj_gripper @ tcp_offset. None:
        the file's poses are TCP poses. Only with ``hypotheses_from``.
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
    max_faces: int = MAX_FACES
    hypotheses_from: str | None = None
    tcp_offset: tuple[float, ...] | None = None
    # False (a stored configuration): the file is read when first needed, not at once, so that
    # analyses of a finished run do not need it.
    read_hypotheses: InitVar[bool] = True

    def __post_init__(self, read_hypotheses: bool = True) -> None:
        if not self.objects:
            raise ConfigError("a run needs at least one object")
        for spec in self.objects:
            if not isinstance(spec, str | os.PathLike):
                raise ConfigError(f"object {spec!r} is not a name or path; expected e.g. 'mug'")
        if len(set(self.objects)) != len(self.objects):
            twice = sorted({o for o in self.objects if self.objects.count(o) > 1})
            raise ConfigError(f"object {twice[0]!r} is given twice; give each object once")
        if not self.contexts:
            raise ConfigError("a run needs at least one context")
        # Canonical names (' table:00' -> 'table:0', a context file's absolute path) before
        # anything is stored or looked up; two contexts stored under one name are refused.
        given = tuple(os.fspath(c) if isinstance(c, os.PathLike) else c for c in self.contexts)
        parsed = [resolve_context(c, table_friction=self.table_friction) for c in given]
        names = [context.name for context in parsed]
        for i, name in enumerate(names):
            if name in names[:i]:
                first = given[names.index(name)]
                raise ConfigError(
                    f"contexts {first!r} and {given[i]!r} are both {name!r}; give each context once"
                )
        canonical = tuple(
            str(Path(c.strip()).expanduser().resolve()) if is_context_file(c) else context.name
            for c, context in zip(given, parsed, strict=True)
        )
        object.__setattr__(self, "contexts", canonical)
        _check_count("hypotheses", self.hypotheses, 1, MAX_HYPOTHESES)
        _check_count("seed", self.seed, 0, MAX_SEED)
        for name in ("friction", "table_friction"):
            _check_friction(name, getattr(self, name))
        if self.mass is not None:
            check_mass(self.mass)
        check_density(self.density)
        object.__setattr__(self, "sim", dataclasses.replace(self.sim, friction=self.friction))
        self._check_given(read_hypotheses)
        if self.sampler not in SAMPLERS and self.hypotheses_from is None:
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
        self.resolved_preshapes()

    def _check_given(self, read: bool) -> None:
        """Check the options of given poses; read the file now unless ``read`` is False."""
        if self.tcp_offset is not None and self.hypotheses_from is None:
            raise ConfigError(
                "tcp_offset is given without hypotheses_from; it applies to poses read from a "
                "file, so give the file too or drop the offset"
            )
        if self.hypotheses_from is None:
            if self.sampler == GIVEN_SAMPLER:
                raise ConfigError(
                    f"sampler {GIVEN_SAMPLER!r} needs hypotheses_from (the file of poses)"
                )
            return
        if self.sampler not in ("surface", GIVEN_SAMPLER):
            raise ConfigError(
                f"sampler {self.sampler!r} and hypotheses_from {self.hypotheses_from!r} both "
                "choose the poses; give one of them"
            )
        path = str(Path(os.fspath(self.hypotheses_from)).expanduser().resolve())
        object.__setattr__(self, "hypotheses_from", path)
        if self.tcp_offset is not None:
            offset = tcp_offset_pose(self.tcp_offset)
            object.__setattr__(self, "tcp_offset", (*offset.pos, *offset.quat))
        object.__setattr__(self, "sampler", GIVEN_SAMPLER)
        if not read:
            return
        given = self._read_poses()
        if self.neighbourhood is None:
            object.__setattr__(self, "hypotheses", len(given))
            object.__setattr__(self, "_given", given)
        else:
            self._check_poses(given)

    def _read_poses(self) -> GivenPoses:
        assert self.hypotheses_from is not None
        offset = None if self.tcp_offset is None else tcp_offset_pose(self.tcp_offset)
        return read_given_poses(self.hypotheses_from, offset)

    def _check_poses(self, given: GivenPoses) -> None:
        nb = self.neighbourhood
        if nb is not None:
            given.rows(np.asarray(nb.parents))  # every parent must be one of the file's ids
        elif len(given) != self.hypotheses:
            raise ConfigError(
                f"hypotheses file {given.path!r} now holds {len(given)} poses but the run has "
                f"{self.hypotheses}; restore the file the run was made from"
            )
        object.__setattr__(self, "_given", given)

    def given_poses(self) -> GivenPoses | None:
        """The poses read from ``hypotheses_from`` (None for a sampled run); a stored
        configuration reads its file here, the first time.

        Raises
        ------
        ConfigError
            The file cannot be read or no longer matches the run (another number of poses).
        """
        if self.hypotheses_from is None:
            return None
        given = getattr(self, "_given", None)
        if given is None:
            given = self._read_poses()
            self._check_poses(given)
        return given

    def with_neighbourhood(self, neighbourhood: Neighbourhood) -> RunConfig:
        """The same run (objects, gripper, contexts, seed, physics) on the neighbours of
        ``neighbourhood.parents`` instead of its own hypotheses."""
        return dataclasses.replace(
            self,
            neighbourhood=neighbourhood,
            hypotheses=len(neighbourhood.parents) * neighbourhood.k,
        )

    def hypothesis_ids(self) -> range | list[int]:
        """The ids this run simulates in every context and preshape."""
        given = self.given_poses()
        if self.neighbourhood is None:
            return range(self.hypotheses) if given is None else sorted(given.ids.tolist())
        return self.neighbourhood.sampler().neighbour_ids(self.neighbourhood.parents).tolist()

    def resolve(self) -> RunPlan:
        """Load the objects, build the gripper and parse the contexts once, for the whole run.

        The main process resolves a run at its start and hands the plan to the workers; its
        :meth:`~grasplens.runner.plan.RunPlan.identity` is recorded in ``run.json``.

        Raises
        ------
        ConfigError
            Two objects would be stored under one name, or an input file cannot be read.
        MeshError, GripperError
            An object or the gripper cannot be built.
        """
        from grasplens.runner.plan import resolve_plan

        return resolve_plan(self)

    def make_sampler(self, pose_world_obj: SE3) -> Sampler:
        """The sampler of this run in a context where the object rests at ``pose_world_obj``."""
        given = self.given_poses()
        base = GivenSampler(given) if given is not None else SAMPLERS[self.sampler](pose_world_obj)
        if self.neighbourhood is None:
            return base
        return dataclasses.replace(self.neighbourhood.sampler(), base=base)

    def make_gripper(self) -> Gripper:
        return get_gripper(self.gripper, **self.gripper_params)

    def resolved_preshapes(self, gripper: Gripper | None = None) -> tuple[str, ...]:
        """The preshapes every hypothesis is tried with (``gripper``: the built gripper)."""
        gripper = self.make_gripper() if gripper is None else gripper
        if not self.preshapes:
            return gripper.preshapes[:1]
        if self.preshapes == ("all",):
            return gripper.preshapes
        for p in self.preshapes:
            gripper.check_preshape(p)
        return self.preshapes

    def context(self, name: str) -> Context:
        """The context ``name``: a built-in name (``table:0``), a context file's path, or the
        stored name of one of this run's context files (the file is read again)."""
        kind = name.strip().partition(":")[0] if isinstance(name, str) else None
        if isinstance(name, str) and not is_context_file(name) and kind not in CONTEXT_KINDS:
            for spec in self.contexts:
                if is_context_file(spec):
                    context = resolve_context(spec)
                    if context.name == name:
                        return context
        return resolve_context(name, table_friction=self.table_friction)

    def context_names(self) -> tuple[str, ...]:
        """The names the run's trials are stored under, in ``contexts`` order (a context
        file's ``name``, not its path)."""
        return tuple(resolve_context(c).name if is_context_file(c) else c for c in self.contexts)

    @classmethod
    def from_dict(cls, d: dict) -> RunConfig:
        """The configuration :meth:`to_dict` wrote (e.g. ``read_run_config(out)``).

        Raises
        ------
        ConfigError
            A key is missing or holds a value of the wrong type (the message names the key).
        """
        check_config_dict(d)
        d = dict(d)
        d.pop("sampler_version", None)  # checked by the resume comparison, not fields
        d.pop("trial_version", None)
        d.pop("physics", None)  # the engine (see runner.local.simulate), compared likewise
        d["sim"] = SimOptions(**d["sim"])
        d["gripper_params"] = {
            k: tuple(v) if isinstance(v, list) else v
            for k, v in d["gripper_params"].items()
            if k != "name"
        }
        for key in ("objects", "contexts", "preshapes"):
            d[key] = tuple(d[key])
        if d.get("tcp_offset") is not None:
            d["tcp_offset"] = tuple(d["tcp_offset"])
        if d.get("neighbourhood") is not None:
            nb = dict(d["neighbourhood"])
            nb["parents"] = tuple(nb["parents"])
            d["neighbourhood"] = Neighbourhood(**nb)
        return cls(**d, read_hypotheses=False)

    def to_dict(
        self, *, gripper: Gripper | None = None, preshapes: tuple[str, ...] | None = None
    ) -> dict:
        """JSON-friendly form, stored in run.json and compared on resume.

        gripper, preshapes : the run's built gripper and resolved preshapes, when already at
            hand (a :class:`~grasplens.runner.plan.RunPlan` passes its own).
        """
        gripper = self.make_gripper() if gripper is None else gripper
        d = dataclasses.asdict(self)
        d["objects"] = list(self.objects)
        d["contexts"] = list(self.contexts)
        d["preshapes"] = list(self.resolved_preshapes(gripper) if preshapes is None else preshapes)
        d["gripper_params"] = gripper.config()
        if self.neighbourhood is not None:
            d["neighbourhood"]["parents"] = list(self.neighbourhood.parents)
        if self.max_faces == MAX_FACES:  # run.json written before the limit stay resumable
            del d["max_faces"]
        for key in ("hypotheses_from", "tcp_offset"):  # recorded only for runs on given poses
            if d[key] is None:
                del d[key]
        if self.tcp_offset is not None:
            d["tcp_offset"] = list(self.tcp_offset)
        d["sampler_version"] = SAMPLER_VERSION
        d["trial_version"] = TRIAL_VERSION
        return d


def load_run_objects(config: RunConfig) -> list[ObjectModel]:
    """The run's objects, loaded as the configuration says (mass, density, decomposition)."""
    from grasplens.objects import load_object

    return [
        load_object(
            spec,
            mass=config.mass,
            density=config.density,
            decomposition=config.decomposition,
            max_faces=config.max_faces,
        )
        for spec in config.objects
    ]


def _check_friction(name: str, value: Any) -> None:
    if not (is_finite_number(value) and 0 <= value <= MAX_FRICTION):
        raise ConfigError(
            f"{name}={value!r}; expected a sliding friction coefficient from 0 to "
            f"{MAX_FRICTION:g} (real surfaces: about 0.04 for PTFE to 2 for soft rubber)"
        )


def _check_count(name: str, value: Any, low: int, high: int) -> None:
    if isinstance(value, bool) or not isinstance(value, int | np.integer):
        raise ConfigError(f"{name}={value!r}; expected an integer from {low} to {high:,}")
    if not low <= value <= high:
        raise ConfigError(f"{name}={value:,} is outside {low} .. {high:,}; expected a value in it")


def load_run_config(out: str | os.PathLike[str]) -> RunConfig:
    """The configuration of the run stored in the database folder ``out``.

    Raises
    ------
    DatabaseError
        ``out`` is not a grasplens database or its run.json cannot be read.
    ConfigError
        run.json's configuration lacks a key or holds a wrong value; the message names the file
        and the key.
    """
    from grasplens.database import read_run_config

    stored = read_run_config(out)
    try:
        return RunConfig.from_dict(stored)
    except ConfigError as exc:
        raise ConfigError(f"{str(Path(out, 'run.json'))!r}: {exc}") from exc
    except (TypeError, ValueError, KeyError) as exc:  # a value the checks above let through
        raise ConfigError(f"{str(Path(out, 'run.json'))!r}: unusable configuration: {exc}") from exc
