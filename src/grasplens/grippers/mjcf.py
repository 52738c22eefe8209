"""A user's MJCF or URDF gripper, made usable in every context through a small TOML adapter.

The adapter says what grasplens cannot guess from a model: where the TCP is, which bodies are
fingers, and which actuator commands open and close the hand in each preshape. The model is
attached, unchanged in its kinematics and dynamics, under the scene's TCP body; only what the
scene needs is adjusted (collision bitmasks, gravity compensation, nothing left in the model's
own world body). This module does not write grippers or tune their controllers.

Adapter format (``my_gripper.toml`` beside ``my_gripper.xml`` unless given explicitly)::

    name = "my_gripper"          # optional; default: the model file's stem
    tcp_site = "tcp"             # a site of the model: its frame is the TCP (+z approach)
    fingers = ["left_finger", "right_finger"]  # bodies; a finger is the body and its subtree
    opening_joints = ["left_slide", "right_slide"]  # optional, see below
    opening_offset = 0.0         # optional, metres

    [preshapes.default]          # one table per preshape, the first is the default
    open = { left_act = 0.0, right_act = 0.0 }      # actuator -> ctrl holding the hand open
    close = { left_act = 0.04, right_act = 0.04 }   # actuator -> ctrl closing it
    qpos = { left_slide = 0.0 }  # optional: joint -> initial position of the open preshape

A model without a site (URDF has none) gives the TCP as a pose in one of its bodies instead of
``tcp_site``; a model without actuators (URDF again) lets the adapter add position servos::

    [tcp]
    body = "palm"
    pos = [0.0, 0.0, 0.1]        # m, in the body frame
    quat = [1.0, 0.0, 0.0, 0.0]  # wxyz, optional

    [actuators.left_act]
    joint = "left_slide"
    kp = 2000.0                  # N/m (or N m/rad)
    kv = 0.0                     # optional damping, N s/m
    forcerange = [-30.0, 30.0]   # optional force limit, N
    ctrlrange = [0.0, 0.04]      # optional

Rules. The actuators a preshape drives are the keys of the first preshape's ``close`` table, in
that order; every ``open`` and ``close`` table names exactly those (other actuators of the model
stay at ctrl 0). The gripper's joints are the joints those actuators drive plus every joint of
the finger subtrees; their open positions come from ``qpos``, else from the open ctrl of a
position actuator on that joint, else from the model's ``qpos0``. The TCP frame is read at
``qpos0``, so put the site on the palm, not on a moving finger.

``opening`` is the scalar grasplens records as ``finger_opening`` (it never decides an
outcome): ``opening_offset + sum(w_j * q_j)`` over ``opening_joints``, a list (every ``w_j`` = 1)
or a table ``{joint = w_j}``. For slides that close towards each other from an opening of 8 cm,
``opening_offset = 0.08`` and ``opening_joints = {left = -1.0, right = -1.0}`` give the distance
between the pads. Without ``opening_joints`` it is NaN.

Every geom that collides in the model gets the gripper's collision bitmasks and group (so the
hand never collides with itself but does with the object and the table) and priority 0 (so the
object's friction rules its contacts with the fingers); geoms that collide with nothing in the
model (visual meshes) stay visual. Every body gets gravity compensation, as the built-in hands.

Every file the gripper is made of is hashed: the model, the adapter and every file the model
makes MuJoCo read (``<include>`` files, meshes, height fields, textures, skins, flexcomp meshes,
``<model>`` assets and what they reference; a URDF's collision meshes, and its visual meshes when
it keeps them). They are found by reading the XML (never by running anything) and resolved as
MuJoCo resolves them (:func:`referenced_files`). :meth:`MjcfGripper.config` records their
sha256, so a run refuses to resume, naming the file, after any of them changed, disappeared or
stopped being read; a file the model names but that does not exist is an error before MuJoCo
sees the model. Loading the same files again in one process (a run asks for its gripper many
times) re-hashes them but neither compiles the model nor reads the adapter again: the gripper and
its prepared ``MjSpec`` are cached under the sha256 of all its files, and every scene attaches a
copy of that spec.
"""

from __future__ import annotations

import functools
import hashlib
import math
import os
import threading
import tomllib
import xml.etree.ElementTree as ET
from collections import OrderedDict
from collections.abc import Iterator, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import mujoco
import numpy as np

from grasplens.errors import GripperError
from grasplens.geometry.se3 import SE3
from grasplens.grippers.base import (
    GRIPPER_CONAFFINITY,
    GRIPPER_CONTYPE,
    GRIPPER_GROUP,
    Gripper,
    GripperBuild,
)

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
_ADDED_TCP_SITE = "grasplens_tcp"
_OPTION_FIELDS = tuple(n for n in dir(mujoco.MjSpec().option) if not n.startswith("_"))
_SIZE_FIELDS = ("memory", "nconmax", "nemax", "njmax", "nkey", "nstack", "nuserdata") + tuple(
    n for n in dir(mujoco.MjSpec()) if n.startswith("nuser_")
)
_ADAPTER_KEYS = (
    "name",
    "tcp_site",
    "tcp",
    "fingers",
    "opening_joints",
    "opening_offset",
    "actuators",
    "preshapes",
)
_PRESHAPE_KEYS = ("open", "close", "qpos")
_ACTUATOR_KEYS = ("joint", "kp", "kv", "forcerange", "ctrlrange")
_TCP_KEYS = ("body", "pos", "quat")
_EXAMPLE = """\
    tcp_site = "tcp"
    fingers = ["left_finger", "right_finger"]

    [preshapes.default]
    open = { left_act = 0.0, right_act = 0.0 }
    close = { left_act = 0.04, right_act = 0.04 }"""


@dataclass(frozen=True)
class _AddedActuator:
    """A position servo the adapter adds to a model that has none (URDF)."""

    name: str
    joint: str
    kp: float
    kv: float = 0.0
    forcerange: tuple[float, float] | None = None
    ctrlrange: tuple[float, float] | None = None


@dataclass(frozen=True)
class MjcfPreshape:
    """One preshape, every vector ordered as the gripper's actuators or joints."""

    name: str
    open_ctrl: tuple[float, ...]
    close_ctrl: tuple[float, ...]
    open_qpos: tuple[float, ...]
    closed_qpos: tuple[float, ...]  # NaN where no position actuator says where a joint goes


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
    added_actuators: tuple[_AddedActuator, ...] = ()
    # (path relative to the model's folder, posix; sha256) of every file the model references
    files: tuple[tuple[str, str], ...] = ()

    @property
    def preshapes(self) -> tuple[str, ...]:
        return tuple(s.name for s in self.shapes)

    def _shape(self, preshape: str) -> MjcfPreshape:
        self.check_preshape(preshape)
        return self.shapes[self.preshapes.index(preshape)]

    def build(self, spec: mujoco.MjSpec, base: mujoco.MjsBody) -> GripperBuild:
        # The scene's compile reads the meshes and textures again: they must be the hashed ones.
        if _sha256(Path(self.model_path)) != self.model_sha256:
            raise GripperError(
                f"gripper model {self.model_path!r} changed after it was loaded; "
                "load it again (a run started with the old file refuses to resume)"
            )
        folder = Path(self.model_path).parent
        for rel, digest in self.files:
            if _sha256(folder / rel) != digest:
                raise GripperError(
                    f"gripper file {rel!r} of model {self.model_path!r} changed after the model "
                    "was loaded; load it again (a run started with the old file refuses to "
                    "resume)"
                )
        child = _attachable_spec(self)
        _take_scene_globals(child, spec)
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

    def open_qpos(self, preshape: str) -> np.ndarray:
        return np.array(self._shape(preshape).open_qpos)

    def open_ctrl(self, preshape: str) -> np.ndarray:
        return np.array(self._shape(preshape).open_ctrl)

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
    model = Path(model_path).expanduser().resolve()
    if not model.is_file():
        raise GripperError(f"gripper model {str(model)!r} not found; expected an MJCF or URDF file")
    adapter = (
        model.with_suffix(".toml")
        if adapter_path is None
        else Path(adapter_path).expanduser().resolve()
    )
    if not adapter.is_file():
        raise GripperError(
            f"gripper model {str(model)!r} needs an adapter; none at {str(adapter)!r}. "
            f"Write one there, for example:\n{_EXAMPLE}"
        )
    hashes = {"model": _sha256(model), "adapter": _sha256(adapter)}
    for kind, path, expected in (
        ("model", model, model_sha256),
        ("adapter", adapter, adapter_sha256),
    ):
        if expected is not None and hashes[kind] != expected:
            raise GripperError(
                f"gripper {kind} {str(path)!r} changed since the run was configured "
                f"(sha256 {expected[:12]}... recorded, {hashes[kind][:12]}... now); "
                "restore the file or simulate into a new database"
            )
    references = _references(model)
    files = {}
    for ref in references:
        if ref.key not in files and ref.path.is_file():
            files[ref.key] = _sha256(ref.path)
    if files_sha256 is not None:
        _check_recorded_files(model, dict(files_sha256), files)
    for ref in references:
        if not ref.path.is_file():
            raise _missing_file(model, ref)
    file_hashes = tuple(sorted(files.items()))
    key = _cache_key(model, adapter, hashes["model"], hashes["adapter"], file_hashes)
    cached = _CACHE.get(key)
    if cached is not None:
        return cached.gripper
    table = _read_toml(adapter)
    gripper, spec = _resolve(model, adapter, table, hashes, file_hashes)
    _CACHE.put(key, _Loaded(gripper, spec))
    return gripper


def _check_recorded_files(model: Path, recorded: dict[str, str], now: dict[str, str]) -> None:
    """Refuse, naming the first file, unless the model reads exactly the recorded files."""
    folder = str(model.parent)
    fix = "restore the file or simulate into a new database"
    for rel, old in sorted(recorded.items()):
        new = now.get(rel)
        if new is None and not (model.parent / rel).is_file():
            raise GripperError(
                f"user gripper file {rel!r} (in {folder!r}) disappeared since the run started "
                f"(sha256 {str(old)[:12]}... recorded); {fix}"
            )
        if new is None:
            raise GripperError(
                f"user gripper model {str(model)!r} no longer reads {rel!r}, which it read when "
                f"the run started (it reads {_listing(now) if now else 'no other file'} now); "
                "restore the files as they were or simulate into a new database"
            )
        if new != old:
            raise GripperError(
                f"user gripper file {rel!r} (in {folder!r}) changed since the run started "
                f"(sha256 {str(old)[:12]}... recorded, {new[:12]}... now); {fix}"
            )
    unrecorded = sorted(set(now) - set(recorded))
    if unrecorded:
        was = _listing(recorded) if recorded else "no other file"
        raise GripperError(
            f"user gripper model {str(model)!r} reads {unrecorded[0]!r}, which the run did not "
            f"record when it started (it recorded {was}); restore the files as they were or "
            "simulate into a new database"
        )


# --- the files a model references -----------------------------------------------------------
#
# Resolved as MuJoCo's XML reader and compiler do (checked against MuJoCo 4.0.1):
# - <include file>: the main model's folder first, else the folder of the file that includes it.
# - an asset file (mesh, ...): the reader looks for it in its "look-up folder" (model folder +
#   meshdir, assetdir or texturedir, per kind below); found, the name is kept and the compiler
#   reads it from its own folder (model folder + the compiler's meshdir or texturedir, which an
#   assetdir sets and a later meshdir/texturedir overrides); not found, a name written in an
#   included file becomes that file's folder + name. strippath keeps only the file name.
# - the reader's folders take the last value of each <compiler> attribute anywhere in the
#   expanded document; the compiler's are set element by element in document order.
# - <model file> (an attachable sub-model): read from the model's folder, and is a model of its
#   own, with its own folder and compiler settings.

_TEXTURE_FILES = ("file", "fileright", "fileleft", "fileup", "filedown", "filefront", "fileback")
# tag -> (words for messages, file attributes, reader's look-up folder, compiler's folder)
_MJCF_FILES = {
    "mesh": ("mesh file", ("file",), "meshdir", "meshdir"),
    "skin": ("skin file", ("file",), "assetdir", "meshdir"),
    "hfield": ("height field file", ("file",), "assetdir", "meshdir"),
    "flexcomp": ("flexcomp mesh file", ("file",), "model", "meshdir"),
    "texture": ("texture file", _TEXTURE_FILES, "texturedir", "texturedir"),
}
_BOOL = {"true": True, "false": False}


@dataclass(frozen=True)
class _Reference:
    """One file a model makes MuJoCo read."""

    kind: str  # "mesh file", "include file", ...
    value: str  # the attribute as written
    source: Path  # the XML file it is written in
    path: Path  # where MuJoCo reads it
    key: str  # path relative to the main model's folder, posix


def referenced_files(model_path: str | Path) -> dict[str, Path]:
    """Every file a gripper model makes MuJoCo read, found by reading its XML (nothing is run).

    Returns {path relative to the model's folder (posix, ``..`` where outside): absolute path},
    in the order MuJoCo meets them; the model file itself is not included. Files that do not
    exist are included too (:func:`load_mjcf_gripper` refuses them).

    Raises
    ------
    GripperError
        The model or a file it includes is not well-formed XML or cannot be read.
    """
    model = Path(model_path).expanduser().resolve()
    files: dict[str, Path] = {}
    for ref in _references(model):
        files.setdefault(ref.key, ref.path)
    return files


def _references(model: Path) -> list[_Reference]:
    refs: list[_Reference] = []
    seen = {model}
    pending = [model]  # the main model, then <model> assets: each a model of its own
    while pending:
        current = pending.pop(0)
        root = _parse_xml(current, model)
        tag = root.tag.lower() if isinstance(root.tag, str) else ""  # MuJoCo ignores the case
        if tag == "robot":
            refs += _urdf_references(root, current, model)
        elif tag == "mujoco":
            for ref in _mjcf_references(root, current, model, seen):
                refs.append(ref)
                if ref.kind == "model file" and ref.path.is_file() and ref.path not in seen:
                    seen.add(ref.path)
                    pending.append(ref.path)
        # Any other root: MuJoCo refuses the model itself, with its own message.
    return refs


def _parse_xml(path: Path, model: Path, source: Path | None = None) -> ET.Element:
    try:
        return ET.fromstring(path.read_bytes())
    except (ET.ParseError, OSError) as exc:
        if path == model:
            raise GripperError(
                f"cannot read gripper model {str(model)!r}: {exc}; expected an MJCF or URDF file"
            ) from exc
        raise GripperError(
            f"cannot read gripper file {_key(path, model)!r} of model {str(model)!r}"
            + (f" (named in {_key(source, model)!r})" if source not in (None, model) else "")
            + f": {exc}; expected an XML file"
        ) from exc


def _key(path: Path, model: Path) -> str:
    """The path relative to the model's folder, as run.json records it."""
    try:
        return Path(os.path.relpath(path, model.parent)).as_posix()
    except ValueError:  # another drive (Windows)
        return path.as_posix()


def _reference(kind: str, value: str, source: Path, path: Path, model: Path) -> _Reference:
    path = Path(os.path.normpath(path))
    return _Reference(kind, value, source, path, _key(path, model))


def _expanded(
    root: ET.Element, current: Path, model: Path, seen: set[Path], refs: list[_Reference]
) -> Iterator[tuple[ET.Element, Path, Path | None]]:
    """(element, file it is written in, folder of the nearest include or None), in document
    order with includes expanded where they stand, as MuJoCo assembles one document.

    The include files themselves are appended to ``refs``. Iterative: a crafted deep document
    cannot exhaust the stack.
    """
    folder = current.parent
    stack: list[tuple[Iterator[ET.Element], Path, Path | None]] = [(iter(root), current, None)]
    while stack:
        children, source, include_dir = stack[-1]
        elem = next(children, None)
        if elem is None:
            stack.pop()
            continue
        if not isinstance(elem.tag, str):
            continue  # comments, processing instructions
        if elem.tag.lower() != "include":
            yield elem, source, include_dir
            stack.append((iter(elem), source, include_dir))
            continue
        value = elem.get("file")
        if value is None:
            continue  # MuJoCo refuses it with its own message
        path = Path(value)
        if not path.is_absolute():
            # The model's folder first, then the including file's, as MuJoCo looks.
            path = folder / value if (folder / value).is_file() else source.parent / value
        ref = _reference("include file", value, source, path, model)
        refs.append(ref)
        if not ref.path.is_file() or ref.path in seen:
            continue  # missing: refused later; twice: MuJoCo refuses a file included twice
        seen.add(ref.path)
        included = _parse_xml(ref.path, model, source)
        stack.append((iter(included), ref.path, ref.path.parent))


def _mjcf_references(
    root: ET.Element, current: Path, model: Path, seen: set[Path]
) -> list[_Reference]:
    refs: list[_Reference] = []
    elements = list(_expanded(root, current, model, seen, refs))
    # The reader keeps the last value of each attribute; the compiler applies them in order.
    reader = {"assetdir": "", "meshdir": "", "texturedir": ""}
    compiler = {"meshdir": "", "texturedir": ""}
    strip = False
    for elem, _, _ in elements:
        if elem.tag.lower() != "compiler":
            continue
        for name in reader:
            if elem.get(name) is not None:
                reader[name] = elem.get(name, "")
        if elem.get("assetdir") is not None:
            compiler = dict.fromkeys(compiler, elem.get("assetdir", ""))
        for name in compiler:
            if elem.get(name) is not None:
                compiler[name] = elem.get(name, "")
        strip = _BOOL.get(elem.get("strippath", ""), strip)
    folder = current.parent
    look_up = {
        "model": folder,
        "assetdir": folder / reader["assetdir"],
        "meshdir": folder / (reader["meshdir"] or reader["assetdir"]),
        "texturedir": folder / (reader["texturedir"] or reader["assetdir"]),
    }
    read_from = {name: folder / value for name, value in compiler.items()}
    for elem, source, include_dir in elements:
        if elem.tag == "model" and elem.get("file") is not None:
            value = elem.get("file", "")
            path = Path(value)
            if not path.is_absolute():
                # MuJoCo's own quirk: written in an include, the name is kept (so read from the
                # model's folder) if the working folder has such a file.
                kept = include_dir is None or (Path.cwd() / value).is_file()
                path = folder / value if kept else include_dir / value
            refs.append(_reference("model file", value, source, path, model))
            continue
        if elem.tag not in _MJCF_FILES:
            continue
        kind, attributes, look_up_dir, read_dir = _MJCF_FILES[elem.tag]
        for attribute in attributes:
            value = elem.get(attribute)
            if not value:
                continue
            name = value
            if not Path(name).is_absolute() and not (look_up[look_up_dir] / name).is_file():
                if include_dir is not None:
                    name = str(include_dir / name)
            if strip:
                name = _strip(name)
            path = read_from[read_dir] / name  # an absolute name stays as it is
            refs.append(_reference(kind, value, source, path, model))
    return refs


def _strip(name: str) -> str:
    """The file name alone, as MuJoCo's strippath keeps it (either separator)."""
    return name.replace("\\", "/").rsplit("/", 1)[-1]


@functools.cache
def _urdf_defaults() -> tuple[bool, bool]:
    """(strippath, discardvisual) of a URDF without settings. MuJoCo versions differ (older ones
    strip the paths of a URDF's meshes), so the installed one is asked, with a constant URDF."""
    spec = mujoco.MjSpec.from_string('<robot name="probe"><link name="base"/></robot>')
    return bool(getattr(spec, "strippath", False)), bool(spec.compiler.discardvisual)


def _urdf_references(root: ET.Element, current: Path, model: Path) -> list[_Reference]:
    strip, discard_visual = _urdf_defaults()
    meshdir = ""
    settings = root.find("mujoco")
    compiler = settings.find("compiler") if settings is not None else None
    if compiler is not None:
        meshdir = compiler.get("assetdir", meshdir)
        meshdir = compiler.get("meshdir", meshdir)
        strip = _BOOL.get(compiler.get("strippath", ""), strip)
        discard_visual = _BOOL.get(compiler.get("discardvisual", ""), discard_visual)
    # Visual elements never reach the model when MuJoCo discards them: their meshes are not read.
    parts = ("collision",) if discard_visual else ("collision", "visual")
    refs = []
    for link in root.findall("link"):
        for part in link:
            if part.tag not in parts:
                continue
            mesh = part.find("geometry/mesh")
            value = mesh.get("filename") if mesh is not None else None
            if not value:
                continue
            name = _strip(value) if strip else value
            path = current.parent / meshdir / name
            refs.append(_reference("mesh file", value, current, path, model))
    return refs


def _missing_file(model: Path, ref: _Reference) -> GripperError:
    where = "" if ref.source == model else f" in {_key(ref.source, model)!r}"
    hint = ""
    if "://" in ref.value:
        hint = (
            "; MuJoCo does not resolve URIs such as package://: write the path relative to the "
            'model, or set <mujoco><compiler strippath="true" meshdir="<folder of the meshes>"/>'
            "</mujoco> in the URDF"
        )
    return GripperError(
        f"gripper model {str(model)!r} references {ref.kind} {ref.value!r}{where}, which does "
        f"not exist: MuJoCo would read {str(ref.path)!r} and fail to compile the model; add the "
        f"file there or correct the path{hint}"
    )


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
    _prepare(spec, gripper)
    _CACHE.put(key, _Loaded(gripper, spec))
    return spec.copy()


# --- reading -------------------------------------------------------------------------------


def _sha256(path: Path) -> str:
    try:
        return hashlib.sha256(path.read_bytes()).hexdigest()
    except OSError as exc:
        raise GripperError(f"cannot read gripper file {str(path)!r}: {exc}") from exc


def _take_scene_globals(child: mujoco.MjSpec, spec: mujoco.MjSpec) -> None:
    """Give the model the scene's physics options and sizes before it is attached.

    The scene's values win anyway; a model made to be simulated alone that sets its own (a
    timestep, an integrator, memory) would otherwise make MuJoCo warn at every scene built, and
    append each warning to MUJOCO_LOG.TXT in the working folder.
    """
    for name in _OPTION_FIELDS:
        value = getattr(spec.option, name)
        setattr(child.option, name, value.copy() if isinstance(value, np.ndarray) else value)
    for name in _SIZE_FIELDS:
        setattr(child, name, getattr(spec, name))


def _load_spec(model: Path) -> mujoco.MjSpec:
    try:
        return mujoco.MjSpec.from_file(str(model))
    except Exception as exc:  # MuJoCo raises ValueError with its parser's message
        raise GripperError(
            f"cannot read gripper model {str(model)!r}: {exc}; expected an MJCF or URDF file"
        ) from exc


def _read_toml(adapter: Path) -> dict:
    try:
        return tomllib.loads(adapter.read_text(encoding="utf-8"))
    except tomllib.TOMLDecodeError as exc:  # its message gives the line and column
        raise GripperError(f"gripper adapter {str(adapter)!r} is not valid TOML: {exc}") from exc
    except (OSError, UnicodeDecodeError) as exc:
        raise GripperError(
            f"cannot read gripper adapter {str(adapter)!r}: {exc}; expected a UTF-8 TOML file"
        ) from exc


def _plural(kind: str) -> str:
    return kind[:-1] + "ies" if kind.endswith("y") else kind + "s"


def _listing(names) -> str:
    names = sorted(n for n in names if n)
    return ", ".join(names) if names else "(none)"


class _Adapter:
    """The adapter's table with errors that name its file."""

    def __init__(self, path: Path, model: Path) -> None:
        self.path, self.model = path, model

    def error(self, message: str) -> GripperError:
        return GripperError(f"gripper adapter {str(self.path)!r}: {message}")

    def check_keys(self, table: dict, allowed: tuple[str, ...], where: str) -> None:
        unknown = [k for k in table if k not in allowed]
        if unknown:
            raise self.error(
                f"unknown key {unknown[0]!r} in {where}; expected one of {', '.join(allowed)}"
            )

    def number(self, value: Any, where: str) -> float:
        if (
            isinstance(value, bool)
            or not isinstance(value, (int, float))
            or not math.isfinite(value)
        ):
            raise self.error(f"{where} = {value!r}; expected a finite number")
        return float(value)

    def vector(self, value: Any, n: int, where: str) -> tuple[float, ...]:
        if not isinstance(value, list) or len(value) != n:
            raise self.error(f"{where} = {value!r}; expected a list of {n} numbers")
        return tuple(self.number(v, where) for v in value)

    def names(self, value: Any, where: str) -> list[str]:
        if not isinstance(value, list) or not value or not all(isinstance(v, str) for v in value):
            raise self.error(f"{where} = {value!r}; expected a non-empty list of names")
        return value

    def table(self, value: Any, where: str) -> dict:
        if not isinstance(value, dict):
            raise self.error(f"{where} = {value!r}; expected a table")
        return value

    def unknown(self, kind: str, name: str, available, where: str) -> GripperError:
        return self.error(
            f"{where} names {kind} {name!r}, which model {str(self.model)!r} lacks; "
            f"its {_plural(kind)} are: {_listing(available)}"
        )


# --- preparing the model -------------------------------------------------------------------


def _prepare(spec: mujoco.MjSpec, gripper: _Prepared | MjcfGripper) -> None:
    """Make a freshly loaded model attachable: identical for the loader's check and ``build``."""
    # A URDF's fixed root link would otherwise be fused into the world body and lost.
    spec.compiler.fusestatic = False
    world = spec.worldbody
    # What sits in the model's own world (a floor, lights, cameras) does not belong to a hand.
    for kind in (mujoco.mjtObj.mjOBJ_GEOM, mujoco.mjtObj.mjOBJ_LIGHT, mujoco.mjtObj.mjOBJ_CAMERA):
        for element in list(_direct(world, kind)):
            spec.delete(element)
    for element in list(_direct(world, mujoco.mjtObj.mjOBJ_SITE)):
        if element.name != gripper.tcp_site:
            spec.delete(element)
    for key in list(spec.keys):  # sized for the model alone, wrong in a scene
        spec.delete(key)
    # Scenes find geoms and joints by name, and MuJoCo does not prefix empty names.
    taken = {e.name for e in [*spec.bodies, *spec.geoms, *spec.joints] if e.name}
    for i, body in enumerate(spec.bodies):
        if body is not world and not body.name:
            body.name = _fresh(f"body{i}", taken)
    for body in spec.bodies:
        for k, geom in enumerate(_direct(body, mujoco.mjtObj.mjOBJ_GEOM)):
            if not geom.name:
                geom.name = _fresh(f"{body.name}_geom{k}", taken)
        for k, joint in enumerate(_direct(body, mujoco.mjtObj.mjOBJ_JOINT)):
            if not joint.name:
                joint.name = _fresh(f"{body.name}_joint{k}", taken)
    for body in spec.bodies:
        if body is world:
            continue
        body.gravcomp = 1.0
        for geom in _direct(body, mujoco.mjtObj.mjOBJ_GEOM):
            if geom.contype == 0 and geom.conaffinity == 0:
                geom.group = GRIPPER_GROUP
                continue  # visual only: making it collide would double the collision shape
            geom.contype, geom.conaffinity = GRIPPER_CONTYPE, GRIPPER_CONAFFINITY
            geom.group = GRIPPER_GROUP
            geom.priority = 0
    if gripper.tcp_body is not None:
        pose = gripper.tcp_pose or SE3()
        spec.body(gripper.tcp_body).add_site(
            name=_ADDED_TCP_SITE, pos=list(pose.pos), quat=list(pose.quat)
        )
    for act in gripper.added_actuators:
        kw: dict[str, Any] = {}
        if act.forcerange is not None:
            kw.update(forcerange=list(act.forcerange), forcelimited=True)
        if act.ctrlrange is not None:
            kw.update(ctrlrange=list(act.ctrlrange), ctrllimited=True)
        spec.add_actuator(
            name=act.name,
            target=act.joint,
            trntype=mujoco.mjtTrn.mjTRN_JOINT,
            gaintype=mujoco.mjtGain.mjGAIN_FIXED,
            biastype=mujoco.mjtBias.mjBIAS_AFFINE,
            gainprm=[act.kp] + [0] * 9,
            biasprm=[0, -act.kp, -act.kv] + [0] * 7,
            **kw,
        )


_DIRECT = {
    mujoco.mjtObj.mjOBJ_GEOM: "geoms",
    mujoco.mjtObj.mjOBJ_LIGHT: "lights",
    mujoco.mjtObj.mjOBJ_CAMERA: "cameras",
    mujoco.mjtObj.mjOBJ_SITE: "sites",
    mujoco.mjtObj.mjOBJ_JOINT: "joints",
}


def _direct(body: mujoco.MjsBody, kind: mujoco.mjtObj) -> list:
    """Elements of ``kind`` that belong to ``body`` itself, not to its descendants."""
    return list(getattr(body, _DIRECT[kind]))


def _fresh(name: str, taken: set[str]) -> str:
    candidate, k = name, 1
    while candidate in taken:
        candidate, k = f"{name}_{k}", k + 1
    taken.add(candidate)
    return candidate


@dataclass(frozen=True)
class _Prepared:
    """The adapter settings ``_prepare`` needs, before the gripper exists."""

    tcp_site: str | None
    tcp_body: str | None
    tcp_pose: SE3 | None
    added_actuators: tuple[_AddedActuator, ...]


# --- resolving the adapter against the model -----------------------------------------------


def _resolve(
    model_path: Path, adapter_path: Path, raw: dict, hashes: dict, files: tuple
) -> tuple[MjcfGripper, mujoco.MjSpec]:
    """The gripper, and its spec prepared for attaching (before compiling: compiling changes it).

    The expensive part of loading (the model's compile); :func:`load_mjcf_gripper` caches it.
    """
    a = _Adapter(adapter_path, model_path)
    a.check_keys(raw, _ADAPTER_KEYS, "the adapter")
    spec = _load_spec(model_path)
    spec_bodies = {b.name for b in spec.bodies if b.name}
    spec_joints = {j.name for j in spec.joints if j.name}

    # TCP: a site of the model, or a pose in one of its bodies.
    tcp_site = raw.get("tcp_site")
    tcp_body, tcp_pose = None, None
    if ("tcp_site" in raw) == ("tcp" in raw):
        raise a.error(
            'expected exactly one of tcp_site = "<site>" or a [tcp] table '
            f"(body, pos, quat); its sites are: {_listing(s.name for s in spec.sites)}"
        )
    if tcp_site is not None:
        if not isinstance(tcp_site, str):
            raise a.error(f"tcp_site = {tcp_site!r}; expected a site name")
        sites = {s.name for s in spec.sites}
        if tcp_site not in sites:
            raise a.unknown("site", tcp_site, sites, "tcp_site")
    else:
        tcp = a.table(raw["tcp"], "[tcp]")
        a.check_keys(tcp, _TCP_KEYS, "[tcp]")
        if "body" not in tcp:
            raise a.error(f"[tcp] lacks body; its bodies are: {_listing(spec_bodies)}")
        tcp_body = tcp["body"]
        if not isinstance(tcp_body, str) or tcp_body not in spec_bodies:
            raise a.unknown("body", tcp_body, spec_bodies, "[tcp] body")
        tcp_pose = SE3(
            a.vector(tcp.get("pos", [0.0, 0.0, 0.0]), 3, "[tcp] pos"),
            a.vector(tcp.get("quat", [1.0, 0.0, 0.0, 0.0]), 4, "[tcp] quat"),
        )

    added = []
    existing_actuators = {act.name for act in spec.actuators}
    for name, entry in a.table(raw.get("actuators", {}), "[actuators]").items():
        where = f"[actuators.{name}]"
        entry = a.table(entry, where)
        a.check_keys(entry, _ACTUATOR_KEYS, where)
        if name in existing_actuators:
            raise a.error(
                f"{where}: the model already has an actuator {name!r}; give the added one "
                "another name"
            )
        for key in ("joint", "kp"):
            if key not in entry:
                raise a.error(f'{where} lacks {key}; expected joint = "<joint>" and kp = <gain>')
        if not isinstance(entry["joint"], str) or entry["joint"] not in spec_joints:
            raise a.unknown("joint", entry["joint"], spec_joints, f"{where} joint")
        added.append(
            _AddedActuator(
                name=name,
                joint=entry["joint"],
                kp=a.number(entry["kp"], f"{where} kp"),
                kv=a.number(entry.get("kv", 0.0), f"{where} kv"),
                forcerange=(
                    a.vector(entry["forcerange"], 2, f"{where} forcerange")
                    if "forcerange" in entry
                    else None
                ),
                ctrlrange=(
                    a.vector(entry["ctrlrange"], 2, f"{where} ctrlrange")
                    if "ctrlrange" in entry
                    else None
                ),
            )
        )
    prepared = _Prepared(tcp_site, tcp_body, tcp_pose, tuple(added))
    for joint in spec.joints:
        if joint.type == mujoco.mjtJoint.mjJNT_FREE:
            raise GripperError(
                f"gripper model {str(model_path)!r}: body {joint.parent.name!r} has a free joint "
                f"{joint.name!r}; a gripper hangs from the scene's TCP, so remove the free joint"
            )
    _prepare(spec, prepared)
    attachable = spec.copy()
    try:
        m = spec.compile()
    except Exception as exc:  # MuJoCo raises ValueError with its compiler message
        raise GripperError(f"cannot compile gripper model {str(model_path)!r}: {exc}") from exc
    d = mujoco.MjData(m)
    mujoco.mj_kinematics(m, d)

    def name_of(kind: mujoco.mjtObj, i: int) -> str:
        return mujoco.mj_id2name(m, kind, i) or ""

    body_names = [name_of(mujoco.mjtObj.mjOBJ_BODY, i) for i in range(m.nbody)]
    joint_names = [name_of(mujoco.mjtObj.mjOBJ_JOINT, i) for i in range(m.njnt)]
    actuator_names = [name_of(mujoco.mjtObj.mjOBJ_ACTUATOR, i) for i in range(m.nu)]
    site = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SITE, tcp_site or _ADDED_TCP_SITE)
    pose_model_tcp = SE3.from_matrix(
        np.block([[d.site_xmat[site].reshape(3, 3), d.site_xpos[site][:, None]], [0, 0, 0, 1]])
    )

    # Fingers: disjoint subtrees.
    if "fingers" not in raw:
        raise a.error(f"lacks fingers = [...]; its bodies are: {_listing(body_names[1:])}")
    fingers = a.names(raw["fingers"], "fingers")
    finger_bodies = []
    for f in fingers:
        if f not in body_names:
            raise a.unknown("body", f, body_names[1:], "fingers")
        finger_bodies.append(body_names.index(f))
    subtree = [{b for b in range(m.nbody) if _is_descendant(m, b, root)} for root in finger_bodies]
    for i in range(len(fingers)):
        for j in range(i + 1, len(fingers)):
            if subtree[i] & subtree[j]:
                raise a.error(
                    f"fingers {fingers[i]!r} and {fingers[j]!r} share bodies; "
                    "list each finger's root body once"
                )
    finger_geoms = []
    for f, bodies in zip(fingers, subtree, strict=True):
        geoms = [g for g in range(m.ngeom) if m.geom_bodyid[g] in bodies]
        if not geoms:
            raise a.error(f"finger {f!r} has no geoms; a finger must be able to touch")
        finger_geoms.append(tuple(name_of(mujoco.mjtObj.mjOBJ_GEOM, g) for g in geoms))

    # Preshapes: the actuators of the first close table, in its order.
    if "preshapes" not in raw or not raw["preshapes"]:
        raise a.error(f"lacks [preshapes.<name>] tables; for example:\n{_EXAMPLE}")
    preshapes = a.table(raw["preshapes"], "[preshapes]")
    first_name, first = next(iter(preshapes.items()))
    first = a.table(first, f"[preshapes.{first_name}]")
    if "close" not in first:
        raise a.error(f"[preshapes.{first_name}] lacks close = {{ actuator = ctrl, ... }}")
    actuators = list(a.table(first["close"], f"[preshapes.{first_name}] close"))
    if not actuators:
        raise a.error(
            f"[preshapes.{first_name}] close names no actuator; expected "
            "{ actuator = ctrl, ... } for the actuators that close the hand"
        )
    for act in actuators:
        if act not in actuator_names:
            raise a.unknown("actuator", act, actuator_names, f"[preshapes.{first_name}] close")
    act_ids = [actuator_names.index(act) for act in actuators]

    # Joints: those the actuators drive, then the finger subtrees' joints.
    joint_ids: list[int] = []
    for u in act_ids:
        for j in _driven_joints(m, u):
            if j not in joint_ids:
                joint_ids.append(j)
    for bodies in subtree:
        for j in range(m.njnt):
            if m.jnt_bodyid[j] in bodies and j not in joint_ids:
                joint_ids.append(j)
    for j in joint_ids:
        if int(m.jnt_type[j]) not in (
            mujoco.mjtJoint.mjJNT_SLIDE.value,
            mujoco.mjtJoint.mjJNT_HINGE.value,
        ):
            raise a.error(
                f"gripper joint {joint_names[j]!r} is a {mujoco.mjtJoint(m.jnt_type[j]).name}; "
                "expected hinge or slide joints only"
            )
    joints = [joint_names[j] for j in joint_ids]

    shapes = []
    for name, entry in preshapes.items():
        where = f"[preshapes.{name}]"
        entry = a.table(entry, where)
        a.check_keys(entry, _PRESHAPE_KEYS, where)
        ctrls = {}
        for key in ("open", "close"):
            if key not in entry:
                raise a.error(f"{where} lacks {key} = {{ {', '.join(actuators)} }}")
            values = a.table(entry[key], f"{where} {key}")
            for act in values:
                if act not in actuator_names:
                    raise a.unknown("actuator", act, actuator_names, f"{where} {key}")
            missing = [act for act in actuators if act not in values]
            extra = [act for act in values if act not in actuators]
            if missing or extra:
                raise a.error(
                    f"{where} {key} must set exactly the actuators the gripper closes with "
                    f"({', '.join(actuators)}); "
                    + (f"it lacks {', '.join(missing)}" if missing else "")
                    + ("; " if missing and extra else "")
                    + (f"it adds {', '.join(extra)}" if extra else "")
                )
            ctrls[key] = np.array(
                [a.number(values[act], f"{where} {key} {act}") for act in actuators]
            )
        open_q = _servo_targets(m, act_ids, ctrls["open"], joint_ids, default=m.qpos0)
        closed_q = _servo_targets(m, act_ids, ctrls["close"], joint_ids, default=None)
        for joint, value in a.table(entry.get("qpos", {}), f"{where} qpos").items():
            if joint not in joints:
                raise a.unknown("gripper joint", joint, joints, f"{where} qpos")
            open_q[joints.index(joint)] = a.number(value, f"{where} qpos {joint}")
        shapes.append(
            MjcfPreshape(
                name=name,
                open_ctrl=tuple(map(float, ctrls["open"])),
                close_ctrl=tuple(map(float, ctrls["close"])),
                open_qpos=tuple(map(float, open_q)),
                closed_qpos=tuple(map(float, closed_q)),
            )
        )

    weights: tuple[float, ...] = ()
    if "opening_joints" in raw:
        spec_w = raw["opening_joints"]
        if isinstance(spec_w, list):
            spec_w = {j: 1.0 for j in a.names(spec_w, "opening_joints")}
        spec_w = a.table(spec_w, "opening_joints")
        w = np.zeros(len(joints))
        for joint, value in spec_w.items():
            if joint not in joints:
                raise a.unknown("gripper joint", joint, joints, "opening_joints")
            w[joints.index(joint)] = a.number(value, f"opening_joints {joint}")
        weights = tuple(map(float, w))
    name = raw.get("name", model_path.stem)
    if not isinstance(name, str) or not name:
        raise a.error(f"name = {name!r}; expected a non-empty string")
    return MjcfGripper(
        name=name,
        model_path=str(model_path),
        adapter_path=str(adapter_path),
        model_sha256=hashes["model"],
        adapter_sha256=hashes["adapter"],
        tcp_site=tcp_site,
        tcp_body=tcp_body,
        tcp_pose=tcp_pose,
        fingers=tuple(fingers),
        actuators=tuple(actuators),
        joints=tuple(joints),
        finger_geoms=tuple(finger_geoms),
        shapes=tuple(shapes),
        opening_weights=weights,
        opening_offset=a.number(raw.get("opening_offset", 0.0), "opening_offset"),
        pose_model_tcp=pose_model_tcp,
        added_actuators=tuple(added),
        files=files,
    ), attachable


def _is_descendant(m: mujoco.MjModel, body: int, root: int) -> bool:
    while body > 0:
        if body == root:
            return True
        body = int(m.body_parentid[body])
    return root == 0


def _driven_joints(m: mujoco.MjModel, actuator: int) -> list[int]:
    """Joints an actuator moves directly: its joint, or the joints its fixed tendon couples."""
    trn = int(m.actuator_trntype[actuator])
    target = int(m.actuator_trnid[actuator, 0])
    if trn in (mujoco.mjtTrn.mjTRN_JOINT.value, mujoco.mjtTrn.mjTRN_JOINTINPARENT.value):
        return [target]
    if trn == mujoco.mjtTrn.mjTRN_TENDON.value:
        adr, num = m.tendon_adr[target], m.tendon_num[target]
        return [
            int(m.wrap_objid[w])
            for w in range(adr, adr + num)
            if int(m.wrap_type[w]) == mujoco.mjtWrap.mjWRAP_JOINT.value
        ]
    return []


def _servo_targets(
    m: mujoco.MjModel,
    act_ids: list[int],
    ctrl: np.ndarray,
    joint_ids: list[int],
    default: np.ndarray | None,
) -> np.ndarray:
    """Where position servos on single joints settle for ``ctrl``; ``default`` elsewhere.

    default : (nq,) qpos to read other joints from, or None for NaN.
    """
    q = np.array(
        [np.nan if default is None else default[m.jnt_qposadr[j]] for j in joint_ids], dtype=float
    )
    for u, c in zip(act_ids, ctrl, strict=True):
        kp, bias = m.actuator_gainprm[u, 0], m.actuator_biasprm[u, :2]
        is_servo = (
            int(m.actuator_gaintype[u]) == mujoco.mjtGain.mjGAIN_FIXED.value
            and int(m.actuator_biastype[u]) == mujoco.mjtBias.mjBIAS_AFFINE.value
            and kp > 0
            and bias[0] == 0
            and math.isclose(bias[1], -kp)
        )
        if not is_servo or int(m.actuator_trntype[u]) != mujoco.mjtTrn.mjTRN_JOINT.value:
            continue
        j = int(m.actuator_trnid[u, 0])
        if m.actuator_ctrllimited[u]:
            c = np.clip(c, *m.actuator_ctrlrange[u])
        target = c / m.actuator_gear[u, 0]
        if m.jnt_limited[j]:
            target = np.clip(target, *m.jnt_range[j])
        q[joint_ids.index(j)] = target
    return q
