"""A user's MJCF or URDF gripper, made usable in every context through a small TOML adapter.

The adapter says what grasplens cannot guess from a model: where the TCP is, which bodies are
fingers, and which actuator commands open and close the hand in each preshape (its format:
:mod:`grasplens.grippers.mjcf_adapter`). The model is attached, unchanged in its kinematics and
dynamics, under the scene's TCP body; only what the scene needs is adjusted (collision bitmasks,
gravity compensation, nothing left in the model's own world body:
:mod:`grasplens.grippers.mjcf_prepare`). This module holds :class:`MjcfGripper`, loads it
(:func:`load_mjcf_gripper`) and keeps what it loaded; it does not write grippers or tune their
controllers. Names are resolved in :mod:`grasplens.grippers.mjcf_resolve`, the files a model
reads are found in :mod:`grasplens.grippers.mjcf_files`; every public name of the family is
imported from here.

Every file the gripper is made of is hashed: the model, the adapter and every file the model
makes MuJoCo read (:func:`referenced_files`). :meth:`MjcfGripper.config` records their sha256,
so a run refuses to resume, naming the file, after any of them changed, disappeared or stopped
being read; a file the model names but that does not exist is an error before MuJoCo sees the
model. Loading the same files again in one process (a run asks for its gripper many times)
re-hashes them but neither compiles the model nor reads the adapter again: the gripper and its
prepared ``MjSpec`` are cached under the sha256 of all its files, and every scene attaches a copy
of that spec.
"""

from __future__ import annotations

import threading
from collections import OrderedDict
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import mujoco
import numpy as np

from grasplens.errors import GripperError
from grasplens.geometry.se3 import SE3
from grasplens.grippers.base import Gripper, GripperBuild
from grasplens.grippers.mjcf_adapter import EXAMPLE_LINE, listing, load_adapter
from grasplens.grippers.mjcf_files import (
    missing_file_error,
    referenced_files,
    references,
    sha256_file,
)
from grasplens.grippers.mjcf_prepare import (
    AddedActuator,
    SpecSettings,
    prepare_spec,
    take_scene_globals,
)
from grasplens.grippers.mjcf_resolve import MjcfPreshape, Resolved
from grasplens.grippers.mjcf_resolve import resolve as _resolve

__all__ = [
    "MODEL_SUFFIXES",
    "PREFIX",
    "MjcfGripper",
    "MjcfPreshape",
    "gripper_from_path",
    "is_model_path",
    "load_mjcf_gripper",
    "referenced_files",
]

MODEL_SUFFIXES = (".xml", ".mjcf", ".urdf")
PREFIX = "gripper/"  # names of the attached model inside a scene
_RESUME_FIX = "restore the file or simulate into a new database"


@dataclass(frozen=True)
class MjcfGripper(Gripper):
    """A gripper read from a user's MJCF/URDF model and its adapter; see the module docstring.

    Made by :func:`load_mjcf_gripper`, which resolves and checks every name. Names (actuators,
    joints, finger geoms, fingers) are those of the model, without the scene's ``gripper/``
    prefix. pose_model_tcp : T_model_tcp, the TCP frame in the model's world frame at qpos0.
    """

    name: str
    model_path: str
    adapter_path: str
    model_sha256: str
    adapter_sha256: str
    tcp_site: str | None
    tcp_body: str | None
    tcp_pose: SE3 | None  # T_body_tcp when the adapter gives [tcp] instead of a site
    fingers: tuple[str, ...]
    actuators: tuple[str, ...]
    joints: tuple[str, ...]
    finger_geoms: tuple[tuple[str, ...], ...]
    shapes: tuple[MjcfPreshape, ...]
    opening_weights: tuple[float, ...]  # per joint; empty: opening is NaN
    opening_offset: float
    pose_model_tcp: SE3
    added_actuators: tuple[AddedActuator, ...] = ()
    # (path relative to the model's folder, posix; sha256) of every file the model references
    files: tuple[tuple[str, str], ...] = ()

    @property
    def preshapes(self) -> tuple[str, ...]:
        return tuple(s.name for s in self.shapes)

    def _shape(self, preshape: str) -> MjcfPreshape:
        self.check_preshape(preshape)
        return self.shapes[self.preshapes.index(preshape)]

    def build(self, spec: mujoco.MjSpec, base: mujoco.MjsBody) -> GripperBuild:
        self._check_unchanged()
        child = _attachable_spec(self)
        take_scene_globals(child, spec)
        # The model's world frame goes where T_tcp_model puts it, so its TCP is the base frame.
        pose_tcp_model = self.pose_model_tcp.inverse()
        frame = base.add_frame(pos=list(pose_tcp_model.pos), quat=list(pose_tcp_model.quat))
        try:
            spec.attach(child, frame=frame, prefix=PREFIX)
        except Exception as exc:  # MuJoCo raises ValueError with its own message
            raise GripperError(
                f"cannot attach gripper model {self.model_path!r} to the scene: {exc}"
            ) from exc
        return GripperBuild(
            actuators=tuple(PREFIX + a for a in self.actuators),
            joints=tuple(PREFIX + j for j in self.joints),
            finger_geoms=tuple(tuple(PREFIX + g for g in f) for f in self.finger_geoms),
        )

    def _check_unchanged(self) -> None:
        """The scene's compile reads the meshes and textures again: they must be the hashed
        ones."""
        if sha256_file(Path(self.model_path)) != self.model_sha256:
            raise GripperError(
                f"gripper model {self.model_path!r} changed after it was loaded; "
                "load it again (a run started with the old file refuses to resume)"
            )
        folder = Path(self.model_path).parent
        for rel, digest in self.files:
            if sha256_file(folder / rel) != digest:
                raise GripperError(
                    f"gripper file {rel!r} of model {self.model_path!r} changed after the model "
                    "was loaded; load it again (a run started with the old file refuses to "
                    "resume)"
                )

    def open_qpos(self, preshape: str) -> np.ndarray:
        return np.array(self._shape(preshape).open_qpos)

    def close_ctrl(self, preshape: str) -> np.ndarray:
        return np.array(self._shape(preshape).close_ctrl)

    def closed_qpos(self, preshape: str) -> np.ndarray:
        return np.array(self._shape(preshape).closed_qpos)

    def opening(self, qpos: np.ndarray) -> float:
        """``opening_offset + sum(w_j q_j)`` (m, as the adapter defines it); NaN if undefined.

        qpos : (j,) float, joint positions ordered as ``joints``.
        """
        if not self.opening_weights:
            return float("nan")
        return float(self.opening_offset + np.dot(self.opening_weights, qpos))

    def config(self) -> dict:
        """What run.json records, and exactly what :func:`gripper_from_path` accepts back."""
        return {
            "name": self.name,
            "model_path": self.model_path,
            "adapter_path": self.adapter_path,
            "model_sha256": self.model_sha256,
            "adapter_sha256": self.adapter_sha256,
            "files": dict(self.files),
        }

    @property
    def _cache_key(self) -> tuple:
        return _cache_key(
            Path(self.model_path), Path(self.adapter_path), self.model_sha256,
            self.adapter_sha256, self.files,
        )  # fmt: skip


def is_model_path(name: str) -> bool:
    """Whether a gripper name is a model file (by suffix) rather than a built-in's name."""
    return Path(name).suffix.lower() in MODEL_SUFFIXES


def gripper_from_path(path: str | Path, **params: Any) -> MjcfGripper:
    """The gripper of a model file, as ``get_gripper(path, **params)`` returns it.

    params : empty, ``adapter_path``, or what :meth:`MjcfGripper.config` returned (a run
        resuming from run.json): the recorded hashes must match the files.
    """
    accepted = ("adapter_path", "model_path", "model_sha256", "adapter_sha256", "files", "name")
    unknown = sorted(set(params) - set(accepted))
    if unknown:
        raise GripperError(
            f"gripper model {str(path)!r} takes no parameter {', '.join(map(repr, unknown))}; "
            f"expected only {', '.join(accepted)} (set everything else in its model or adapter)"
        )
    model = Path(path).expanduser().resolve()
    recorded = params.get("model_path")
    if recorded is not None and Path(recorded).resolve() != model:
        raise GripperError(
            f"gripper model {str(path)!r} resolves to {str(model)!r}, but the run recorded "
            f"{recorded!r}; run from the same folder or give an absolute path"
        )
    gripper = load_mjcf_gripper(
        model,
        params.get("adapter_path"),
        model_sha256=params.get("model_sha256"),
        adapter_sha256=params.get("adapter_sha256"),
        files_sha256=params.get("files"),
    )
    if params.get("name") not in (None, gripper.name):
        raise GripperError(
            f"gripper model {str(model)!r} is named {gripper.name!r} by its adapter, but the "
            f"run recorded {params['name']!r}; restore the adapter's name or simulate into a new "
            "database"
        )
    return gripper


def load_mjcf_gripper(
    model_path: str | Path,
    adapter_path: str | Path | None = None,
    *,
    model_sha256: str | None = None,
    adapter_sha256: str | None = None,
    files_sha256: Mapping[str, str] | None = None,
) -> MjcfGripper:
    """Read a gripper model (MJCF ``.xml`` or ``.urdf``) and its TOML adapter, check every name.

    adapter_path : default, the model's path with the suffix ``.toml``.
    model_sha256, adapter_sha256 : if given, the files must still have these hashes.
    files_sha256 : if given (``config()["files"]``), the model must still reference exactly these
        files (paths relative to its folder), each with this hash.

    Every file is hashed at each call; the model is compiled and the adapter read only the first
    time a process sees these hashes (the result is cached and immutable).

    Raises
    ------
    GripperError
        A file is missing, unreadable or changed; the model references a file that does not
        exist; the adapter is not valid TOML, lacks a key or names something the model does not
        have (the message lists what it has).
    """
    model, adapter = _model_and_adapter(model_path, adapter_path)
    hashes = {"model": sha256_file(model), "adapter": sha256_file(adapter)}
    for kind, path, expected in (
        ("model", model, model_sha256),
        ("adapter", adapter, adapter_sha256),
    ):
        if expected is not None and hashes[kind] != expected:
            raise GripperError(
                f"gripper {kind} {str(path)!r} changed since the run was configured "
                f"(sha256 {expected[:12]}... recorded, {hashes[kind][:12]}... now); {_RESUME_FIX}"
            )
    file_hashes = _referenced_hashes(model, files_sha256)
    key = _cache_key(model, adapter, hashes["model"], hashes["adapter"], file_hashes)
    cached = _CACHE.get(key)
    if cached is not None:
        return cached.gripper
    table = load_adapter(adapter, model)
    resolved, spec = _resolve(table, _load_spec(model))
    gripper = _gripper(resolved, model, adapter, hashes, file_hashes)
    _CACHE.put(key, _Loaded(gripper, spec))
    return gripper


def _model_and_adapter(
    model_path: str | Path, adapter_path: str | Path | None
) -> tuple[Path, Path]:
    """The absolute paths of the model and its adapter, both existing files."""
    model = Path(model_path).expanduser().resolve()
    if not model.is_file():
        what = "is a directory, not a file" if model.is_dir() else "not found"
        raise GripperError(f"gripper model {str(model)!r} {what}; expected an MJCF or URDF file")
    adapter = (
        model.with_suffix(".toml")
        if adapter_path is None
        else Path(adapter_path).expanduser().resolve()
    )
    if not adapter.is_file():
        raise GripperError(
            f"gripper model {str(model)!r} needs an adapter; none at {str(adapter)!r}. "
            f"Write one there, {EXAMPLE_LINE}"
        )
    return model, adapter


def _referenced_hashes(
    model: Path, recorded: Mapping[str, str] | None
) -> tuple[tuple[str, str], ...]:
    """((key, sha256), ...) of the files the model references, sorted by key; checked against
    the ``recorded`` ones (a resumed run) first, then every referenced file must exist."""
    refs = references(model)
    files = {}
    for ref in refs:
        if ref.key not in files and ref.path.is_file():
            files[ref.key] = sha256_file(ref.path)
    if recorded is not None:
        _check_recorded_files(model, dict(recorded), files)
    for ref in refs:
        if not ref.path.is_file():
            raise missing_file_error(model, ref)
    return tuple(sorted(files.items()))


def _check_recorded_files(model: Path, recorded: dict[str, str], now: dict[str, str]) -> None:
    """Refuse, naming the first file, unless the model reads exactly the recorded files."""
    folder = str(model.parent)
    for rel, old in sorted(recorded.items()):
        new = now.get(rel)
        if new is None and not (model.parent / rel).is_file():
            raise GripperError(
                f"user gripper file {rel!r} (in {folder!r}) disappeared since the run started "
                f"(sha256 {str(old)[:12]}... recorded); {_RESUME_FIX}"
            )
        if new is None:
            raise GripperError(
                f"user gripper model {str(model)!r} no longer reads {rel!r}, which it read when "
                f"the run started (it reads {listing(now) if now else 'no other file'} now); "
                "restore the files as they were or simulate into a new database"
            )
        if new != old:
            raise GripperError(
                f"user gripper file {rel!r} (in {folder!r}) changed since the run started "
                f"(sha256 {str(old)[:12]}... recorded, {new[:12]}... now); {_RESUME_FIX}"
            )
    unrecorded = sorted(set(now) - set(recorded))
    if unrecorded:
        was = listing(recorded) if recorded else "no other file"
        raise GripperError(
            f"user gripper model {str(model)!r} reads {unrecorded[0]!r}, which the run did not "
            f"record when it started (it recorded {was}); restore the files as they were or "
            "simulate into a new database"
        )


def _gripper(
    resolved: Resolved,
    model: Path,
    adapter: Path,
    hashes: dict[str, str],
    files: tuple[tuple[str, str], ...],
) -> MjcfGripper:
    return MjcfGripper(
        name=resolved.name,
        model_path=str(model),
        adapter_path=str(adapter),
        model_sha256=hashes["model"],
        adapter_sha256=hashes["adapter"],
        tcp_site=resolved.tcp_site,
        tcp_body=resolved.tcp_body,
        tcp_pose=resolved.tcp_pose,
        fingers=resolved.fingers,
        actuators=resolved.actuators,
        joints=resolved.joints,
        finger_geoms=resolved.finger_geoms,
        shapes=resolved.shapes,
        opening_weights=resolved.opening_weights,
        opening_offset=resolved.opening_offset,
        pose_model_tcp=resolved.pose_model_tcp,
        added_actuators=resolved.added_actuators,
        files=files,
    )


def _load_spec(model: Path) -> mujoco.MjSpec:
    try:
        return mujoco.MjSpec.from_file(str(model))
    except Exception as exc:  # MuJoCo raises ValueError with its parser's message
        raise GripperError(
            f"cannot read gripper model {str(model)!r}: {exc}; expected an MJCF or URDF file"
        ) from exc


# --- one load per process ------------------------------------------------------------------


@dataclass(frozen=True)
class _Loaded:
    """A loaded gripper and its prepared, never compiled or attached spec (copied for scenes)."""

    gripper: MjcfGripper
    spec: mujoco.MjSpec


class _LoadCache:
    """The grippers this process loaded, by the sha256 of all their files (least recent out).

    One per process, on purpose: a run asks for its gripper many times, and compiling a user
    model is the expensive part. The key changes whenever a file does, so a stale entry is never
    returned; entries are immutable (``MjcfGripper``) or handed out as copies (``MjSpec``).
    """

    def __init__(self, size: int) -> None:
        self._size = size
        self._entries: OrderedDict[tuple, _Loaded] = OrderedDict()
        self._lock = threading.Lock()

    def get(self, key: tuple) -> _Loaded | None:
        with self._lock:
            entry = self._entries.get(key)
            if entry is not None:
                self._entries.move_to_end(key)
            return entry

    def put(self, key: tuple, entry: _Loaded) -> None:
        with self._lock:
            self._entries[key] = entry
            self._entries.move_to_end(key)
            while len(self._entries) > self._size:
                self._entries.popitem(last=False)

    def spec_copy(self, key: tuple) -> mujoco.MjSpec | None:
        with self._lock:
            entry = self._entries.get(key)
            return None if entry is None else entry.spec.copy()


_CACHE = _LoadCache(size=16)


def _cache_key(
    model: Path, adapter: Path, model_sha256: str, adapter_sha256: str, files: tuple
) -> tuple:
    return (str(model), str(adapter), model_sha256, adapter_sha256, tuple(files))


def _attachable_spec(gripper: MjcfGripper) -> mujoco.MjSpec:
    """A fresh copy of the gripper's prepared spec, to attach to one scene (attaching and the
    scene's settings change it)."""
    key = gripper._cache_key
    spec = _CACHE.spec_copy(key)
    if spec is not None:
        return spec
    # A gripper made in another process (unpickled in a worker): load its spec here, once.
    spec = _load_spec(Path(gripper.model_path))
    settings = SpecSettings(
        gripper.tcp_site, gripper.tcp_body, gripper.tcp_pose, gripper.added_actuators
    )
    prepare_spec(spec, settings)
    _CACHE.put(key, _Loaded(gripper, spec))
    return spec.copy()
