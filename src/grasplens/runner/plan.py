"""A run resolved once: the loaded objects, the built gripper, parsed contexts, preshapes, ids.

:meth:`RunConfig.resolve` makes a :class:`RunPlan` in the main process at the start of every run;
the plan (not the configuration) travels to worker processes and Ray tasks, so nothing is loaded,
hashed or compiled twice for the same run. ``RunPlan.identity()`` is what ``run.json`` records
under ``"plan"``: the names rows are stored under, the planned ids and the sha256 of every input
file; a resume compares it (:func:`check_inputs` names a changed file) and ``grasplens db verify``
counts rows against it. This module does not simulate or write anything.
"""

from __future__ import annotations

import hashlib
import json
import os
from collections.abc import Iterator, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from grasplens.errors import ConfigError
from grasplens.geometry.se3 import SE3
from grasplens.grippers import Gripper
from grasplens.sim.contexts import Context, is_context_file

if TYPE_CHECKING:
    from grasplens.objects import ObjectModel
    from grasplens.runner.config import RunConfig
    from grasplens.sim.sampler import Sampler
    from grasplens.sim.scene import Scene

__all__ = ["RunPlan", "check_inputs", "file_sha256", "resolve_plan"]

_CHUNK = 1 << 16  # hypothesis ids examined at a time when planning: memory stays flat


def file_sha256(path: str | os.PathLike[str]) -> str:
    """Hex sha256 of a file's bytes, read in 1 MiB blocks."""
    digest = hashlib.sha256()
    try:
        with open(path, "rb") as f:
            for block in iter(lambda: f.read(1 << 20), b""):
                digest.update(block)
    except OSError as exc:
        raise ConfigError(f"cannot read input file {str(path)!r} to hash it: {exc}") from exc
    return digest.hexdigest()


@dataclass(frozen=True, eq=False)
class RunPlan:
    """Everything a run needs, built once (see :meth:`RunConfig.resolve`).

    config : the configuration it was resolved from (contexts already canonical).
    objects : loaded objects, in ``config.objects`` order; their names are distinct.
    gripper : the built gripper.
    contexts : parsed contexts, in ``config.contexts`` order.
    preshapes : the preshapes every hypothesis is tried with.
    inputs : for every input file (object meshes, object files, a user gripper's model, adapter
        and the files they reference, context files, a file of given grasp poses):
        ``{"role", "name", "path", "sha256"}``;
        built-ins have no file; an object's first entry also records ``mass_kg`` and
        ``mass_source``.
    key : sha256 of :meth:`identity` and the configuration; names this plan in per-process caches.
    """

    config: RunConfig
    objects: tuple[ObjectModel, ...]
    gripper: Gripper
    contexts: tuple[Context, ...]
    preshapes: tuple[str, ...]
    inputs: tuple[dict[str, Any], ...]
    key: str = field(default="")

    @property
    def object_names(self) -> tuple[str, ...]:
        return tuple(o.name for o in self.objects)

    def context(self, name: str) -> Context:
        """The plan's context stored as ``name``."""
        for context in self.contexts:
            if context.name == name:
                return context
        raise ConfigError(
            f"context {name!r} is not in this run; expected one of "
            f"{', '.join(c.name for c in self.contexts)}"
        )

    def make_sampler(self, pose_world_obj: SE3) -> Sampler:
        """The run's hypothesis sampler where the object rests at ``pose_world_obj``."""
        return self.config.make_sampler(pose_world_obj)

    def build_scene(self, object_index: int, context: str) -> Scene:
        """The compiled MuJoCo scene of one object in one context (compiles every call)."""
        from grasplens.sim.scene import build_scene

        return build_scene(
            self.objects[object_index], self.gripper, self.context(context), self.config.sim
        )

    def explicit_ids(self) -> np.ndarray | None:
        """The planned ids, ascending, when they are not simply 0 .. hypotheses-1 (neighbourhood
        runs, and given poses whose file has its own ``id`` column)."""
        nb, given = self.config.neighbourhood, self.config.given_poses()
        if nb is None and given is None:
            return None  # never build 0 .. hypotheses-1 (up to 10**9 of them) as an array
        ids = np.asarray(self.config.hypothesis_ids(), dtype=np.int64)
        if nb is None and np.array_equal(ids, np.arange(len(ids))):
            return None
        return ids

    def planned_trials(self) -> int:
        """Rows a complete database of this run holds."""
        return len(self.objects) * len(self.contexts) * len(self.preshapes) * self.config.hypotheses

    def config_dict(self) -> dict[str, Any]:
        """The configuration as ``run.json`` records it (and a resume compares)."""
        return self.config.to_dict(gripper=self.gripper, preshapes=self.preshapes)

    def identity(self) -> dict[str, Any]:
        """What ``run.json`` records under ``"plan"``: stored names, planned ids, input hashes."""
        ids = self.explicit_ids()
        return {
            "objects": list(self.object_names),
            "gripper": self.gripper.name,
            "preshapes": list(self.preshapes),
            "contexts": [c.name for c in self.contexts],
            "hypotheses": self.config.hypotheses,
            "hypothesis_ids": None if ids is None else ids.tolist(),
            "inputs": [dict(i) for i in self.inputs],
        }

    def missing_ids(self, stored: set[int] | frozenset[int] | None) -> Iterator[np.ndarray]:
        """The planned ids not in ``stored``, ascending, in blocks of at most 65,536.

        Memory stays flat whatever the number of hypotheses (only ``stored`` grows, with the
        rows already written).
        """
        done = _sorted_ids(stored)
        explicit = self.explicit_ids()
        n = self.config.hypotheses if explicit is None else len(explicit)
        for start in range(0, n, _CHUNK):
            if explicit is None:
                block = np.arange(start, min(start + _CHUNK, n), dtype=np.int64)
            else:
                block = explicit[start : start + _CHUNK]
            if len(done):
                block = block[~_contains(done, block)]
            if len(block):
                yield block

    def count_missing(self, stored: set[int] | frozenset[int] | None) -> int:
        """How many planned ids are not in ``stored``."""
        done = _sorted_ids(stored)
        explicit = self.explicit_ids()
        if explicit is None:
            n = self.config.hypotheses
            inside = np.count_nonzero((done >= 0) & (done < n))
            return int(n - inside)
        return int(np.count_nonzero(~_contains(done, explicit))) if len(done) else len(explicit)


def _sorted_ids(ids: set[int] | frozenset[int] | None) -> np.ndarray:
    if not ids:
        return np.empty(0, dtype=np.int64)
    return np.sort(np.fromiter(ids, dtype=np.int64, count=len(ids)))


def _contains(sorted_ids: np.ndarray, values: np.ndarray) -> np.ndarray:
    """Boolean mask: which ``values`` occur in ``sorted_ids`` (ascending)."""
    if not len(sorted_ids):
        return np.zeros(len(values), dtype=bool)
    where = np.searchsorted(sorted_ids, values).clip(max=len(sorted_ids) - 1)
    return sorted_ids[where] == values


def _gripper_inputs(gripper: Gripper) -> list[dict[str, Any]]:
    """The files a user gripper was built from, with the hashes its ``config()`` records."""
    params = gripper.config()
    inputs = []
    for kind in ("model", "adapter"):
        path, digest = params.get(f"{kind}_path"), params.get(f"{kind}_sha256")
        if path is not None and digest is not None:
            inputs.append({"role": f"gripper {kind}", "name": gripper.name, "path": str(path),
                           "sha256": digest})  # fmt: skip
    base = Path(params["model_path"]).parent if params.get("model_path") else Path()
    for rel, digest in sorted((params.get("files") or {}).items()):
        inputs.append(
            {
                "role": "gripper asset",
                "name": gripper.name,
                "path": str(base / rel),
                "sha256": digest,
            }
        )
    return inputs


def _object_input(spec: str, obj: ObjectModel) -> list[dict[str, Any]]:
    """The input entries of one object: its mesh (role ``"object mesh"``; path and sha256 None
    for a built-in), and first its URDF/MJCF file (``"object file"``) when it was read from
    one. The object's first entry records its mass and where that came from (``mass_kg``,
    ``mass_source``: ``"file"``, ``"user"`` or ``"density"``)."""
    path = Path(obj.source)
    is_file = path.is_absolute() and path.is_file()
    # 12 digits: a resume on another machine compares equal through last-bit differences.
    mass = {"mass_kg": float(f"{obj.mass:.12g}"), "mass_source": obj.mass_source}
    mesh = Path(obj.mesh_file) if obj.mesh_file is not None else path
    if is_file and mesh != path:  # an object file and the mesh it names
        return [
            {"role": "object file", "name": obj.name, "path": str(path), "spec": spec,
             "sha256": file_sha256(path), **mass},
            {"role": "object mesh", "name": obj.name, "path": str(mesh),
             "sha256": file_sha256(mesh), "mesh_sha256": obj.mesh_hash},
        ]  # fmt: skip
    return [
        {
            "role": "object mesh",
            "name": obj.name,
            "path": str(path) if is_file else None,
            "spec": spec,
            "sha256": file_sha256(path) if is_file else None,
            "mesh_sha256": obj.mesh_hash,
            **mass,
        }
    ]


def _check_distinct_names(specs: tuple[str, ...], objects: list[ObjectModel]) -> None:
    first: dict[str, str] = {}
    for spec, obj in zip(specs, objects, strict=True):
        if obj.name in first:
            raise ConfigError(
                f"objects {first[obj.name]!r} and {spec!r} would both be stored as "
                f"{obj.name!r}, mixing their trials; simulate them into separate --out folders "
                "(mesh files: give the files distinct names)"
            )
        first[obj.name] = spec


def _check_placements(
    objects: list[ObjectModel], contexts: tuple[Context, ...], files: Mapping[str, str]
) -> None:
    """Refuse a context that rests an object in a stable pose it does not have (``table:999``,
    a context file's ``stable_pose = 999``) before anything is written; ``files``: the path of
    each context read from a file, by its name."""
    from grasplens.objects import stable_poses

    for context in contexts:
        index = context.placement.stable_pose
        if context.placement.kind != "stable_pose" or index is None:
            continue
        for obj in objects:
            count = len(stable_poses(obj))
            if index < count:
                continue
            where = (
                f"context file {files[context.name]!r}: placement.stable_pose = {index}"
                if context.name in files
                else f"context {context.name!r}"
            )
            raise ConfigError(
                f"{where}: object {obj.name!r} has {count} stable poses; expected an index "
                f"from 0 to {count - 1} (0 = most probable)"
            )


def _check_names(
    objects: list[ObjectModel], gripper: Gripper, contexts: tuple[Context, ...]
) -> None:
    """Refuse a name the database cannot store its rows under (empty, too long for a folder
    name, or the partition null marker), before anything is written."""
    from grasplens.database.layout import check_partition_names

    check_partition_names(
        {
            "objects": [o.name for o in objects],
            "gripper": gripper.name,
            "contexts": [c.name for c in contexts],
        }
    )


def _contexts(config: RunConfig) -> tuple[tuple[Context, ...], list[dict[str, Any]]]:
    """The run's contexts, and an input entry for each context file (hashed from the very
    bytes its context was read from)."""
    from grasplens.sim.context_files import read_context_file

    contexts, inputs = [], []
    for spec in config.contexts:
        if not is_context_file(spec):
            contexts.append(config.context(spec))
            continue
        read = read_context_file(spec)
        contexts.append(read.context)
        inputs.append(
            {"role": "context file", "name": read.context.name, "path": read.path,
             "sha256": read.sha256}
        )  # fmt: skip
    return tuple(contexts), inputs


def _given_inputs(config: RunConfig) -> list[dict[str, Any]]:
    """The entry of a file of given poses (hashed from the very bytes the poses came from)."""
    given = config.given_poses()
    if given is None:
        return []
    return [
        {"role": "hypotheses file", "name": Path(given.path).name, "path": given.path,
         "sha256": given.sha256, "poses": len(given)}
    ]  # fmt: skip


def resolve_plan(config: RunConfig) -> RunPlan:
    """Load the objects and build the gripper of ``config`` once: see :meth:`RunConfig.resolve`."""
    from grasplens.runner.config import load_run_objects

    objects = load_run_objects(config)
    _check_distinct_names(config.objects, objects)
    gripper = config.make_gripper()
    preshapes = config.resolved_preshapes(gripper)
    contexts, context_inputs = _contexts(config)
    _check_names(objects, gripper, contexts)
    _check_placements(objects, contexts, {i["name"]: i["path"] for i in context_inputs})
    inputs = tuple(
        [i for s, o in zip(config.objects, objects, strict=True) for i in _object_input(s, o)]
        + _gripper_inputs(gripper)
        + context_inputs
        + _given_inputs(config)
    )
    plan = RunPlan(config, tuple(objects), gripper, contexts, preshapes, inputs)
    identity = {"plan": plan.identity(), "config": plan.config_dict()}
    key = hashlib.sha256(json.dumps(identity, sort_keys=True).encode()).hexdigest()
    object.__setattr__(plan, "key", key)
    return plan


def check_inputs(
    out: str | os.PathLike[str], stored: Mapping[str, Any] | None, plan: RunPlan
) -> None:
    """Refuse to resume ``out`` when an input file differs from the one its run started with.

    stored : the ``"plan"`` that ``out/run.json`` recorded (None for a new folder or an older
        run.json that recorded none; then only the configuration is compared).

    Raises
    ------
    ConfigError
        A file the stored run was built from now has another sha256, naming the file.
    """
    if not stored or not isinstance(stored.get("inputs"), list):
        return
    recorded = {
        (i.get("role"), i.get("name"), i.get("path")): i
        for i in stored["inputs"]
        if isinstance(i, dict)
    }
    for now in plan.inputs:
        before = recorded.get((now["role"], now["name"], now["path"]))
        if before is None or now["path"] is None:
            continue
        for key in ("sha256", "mesh_sha256"):
            if key in now and before.get(key) != now[key]:
                old = str(before.get(key))[:12]
                raise ConfigError(
                    f"{now['role']} {now['path']!r} changed since the run in "
                    f"{str(out)!r} started (sha256 {old}... recorded, {now[key][:12]}... now); "
                    "resuming would mix two versions of it. Restore the file, or choose a new "
                    "--out folder"
                )
