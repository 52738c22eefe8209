"""The files a user's gripper model makes MuJoCo read, found by reading its XML, and their hashes.

Every file the gripper is made of is hashed: the model, the adapter and every file the model
makes MuJoCo read (``<include>`` files, meshes, height fields, textures, skins, flexcomp meshes,
``<model>`` assets and what they reference; a URDF's collision meshes, and its visual meshes when
it keeps them). They are found by reading the XML (never by running anything) and resolved as
MuJoCo resolves them (:func:`referenced_files`). This module neither loads the model into MuJoCo
nor reads the adapter (see :mod:`grasplens.grippers.mjcf`).

Resolved as MuJoCo's XML reader and compiler do (checked against MuJoCo 4.0.1):

- ``<include file>``: the main model's folder first, else the folder of the file that includes it.
- an asset file (mesh, ...): the reader looks for it in its "look-up folder" (model folder +
  meshdir, assetdir or texturedir, per kind below); found, the name is kept and the compiler
  reads it from its own folder (model folder + the compiler's meshdir or texturedir, which an
  assetdir sets and a later meshdir/texturedir overrides); not found, a name written in an
  included file becomes that file's folder + name. strippath keeps only the file name.
- the reader's folders take the last value of each ``<compiler>`` attribute anywhere in the
  expanded document; the compiler's are set element by element in document order.
- ``<model file>`` (an attachable sub-model): read from the model's folder, and is a model of its
  own, with its own folder and compiler settings.
"""

from __future__ import annotations

import functools
import hashlib
import os
import xml.etree.ElementTree as ET
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

import mujoco

from grasplens.errors import GripperError

__all__ = [
    "Reference",
    "missing_file_error",
    "referenced_files",
    "references",
    "sha256_file",
]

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
class Reference:
    """One file a model makes MuJoCo read."""

    kind: str  # "mesh file", "include file", ...
    value: str  # the attribute as written
    source: Path  # the XML file it is written in
    path: Path  # where MuJoCo reads it
    key: str  # path relative to the main model's folder, posix


@dataclass(frozen=True)
class _Folders:
    """Where one model's reader looks asset names up, and where its compiler reads them."""

    look_up: dict[str, Path]  # "model", "assetdir", "meshdir", "texturedir" -> folder
    read_from: dict[str, Path]  # "meshdir", "texturedir" -> folder
    strip: bool  # strippath


def sha256_file(path: Path) -> str:
    """The hex sha256 of a file's bytes; GripperError naming the file if it cannot be read."""
    try:
        return hashlib.sha256(path.read_bytes()).hexdigest()
    except OSError as exc:
        raise GripperError(f"cannot read gripper file {str(path)!r}: {exc}") from exc


def referenced_files(model_path: str | Path) -> dict[str, Path]:
    """Every file a gripper model makes MuJoCo read, found by reading its XML (nothing is run).

    Returns {path relative to the model's folder (posix, ``..`` where outside): absolute path},
    in the order MuJoCo meets them; the model file itself is not included. Files that do not
    exist are included too (:func:`grasplens.grippers.mjcf.load_mjcf_gripper` refuses them).

    Raises
    ------
    GripperError
        The model or a file it includes is not well-formed XML or cannot be read.
    """
    model = Path(model_path).expanduser().resolve()
    files: dict[str, Path] = {}
    for ref in references(model):
        files.setdefault(ref.key, ref.path)
    return files


def references(model: Path) -> list[Reference]:
    """Every reference of ``model`` (an absolute path), in the order MuJoCo meets them; a file
    named twice appears twice."""
    refs: list[Reference] = []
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


def missing_file_error(model: Path, ref: Reference) -> GripperError:
    """The error for a referenced file that does not exist, with a hint for URIs."""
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


def _reference(kind: str, value: str, source: Path, path: Path, model: Path) -> Reference:
    path = Path(os.path.normpath(path))
    return Reference(kind, value, source, path, _key(path, model))


def _expanded(
    root: ET.Element, current: Path, model: Path, seen: set[Path], refs: list[Reference]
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
        ref = _include_reference(value, folder, source, model)
        refs.append(ref)
        if not ref.path.is_file() or ref.path in seen:
            continue  # missing: refused later; twice: MuJoCo refuses a file included twice
        seen.add(ref.path)
        included = _parse_xml(ref.path, model, source)
        stack.append((iter(included), ref.path, ref.path.parent))


def _include_reference(value: str, folder: Path, source: Path, model: Path) -> Reference:
    """An ``<include file=value>`` written in ``source``, in a model whose folder is ``folder``."""
    path = Path(value)
    if not path.is_absolute():
        # The model's folder first, then the including file's, as MuJoCo looks.
        path = folder / value if (folder / value).is_file() else source.parent / value
    return _reference("include file", value, source, path, model)


def _mjcf_references(
    root: ET.Element, current: Path, model: Path, seen: set[Path]
) -> list[Reference]:
    refs: list[Reference] = []
    elements = list(_expanded(root, current, model, seen, refs))
    folders = _asset_folders(elements, current.parent)
    for elem, source, include_dir in elements:
        if elem.tag == "model" and elem.get("file") is not None:
            refs.append(_model_reference(elem, source, include_dir, current.parent, model))
        elif elem.tag in _MJCF_FILES:
            refs += _asset_references(elem, source, include_dir, folders, model)
    return refs


def _asset_folders(elements: list[tuple[ET.Element, Path, Path | None]], folder: Path) -> _Folders:
    """The reader's and the compiler's folders of one model (its folder: ``folder``)."""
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
    look_up = {
        "model": folder,
        "assetdir": folder / reader["assetdir"],
        "meshdir": folder / (reader["meshdir"] or reader["assetdir"]),
        "texturedir": folder / (reader["texturedir"] or reader["assetdir"]),
    }
    read_from = {name: folder / value for name, value in compiler.items()}
    return _Folders(look_up, read_from, strip)


def _model_reference(
    elem: ET.Element, source: Path, include_dir: Path | None, folder: Path, model: Path
) -> Reference:
    """A ``<model file>`` asset: read from the model's folder (``folder``)."""
    value = elem.get("file", "")
    path = Path(value)
    if not path.is_absolute():
        # MuJoCo's own quirk: written in an include, the name is kept (so read from the
        # model's folder) if the working folder has such a file.
        if include_dir is None or (Path.cwd() / value).is_file():
            path = folder / value
        else:
            path = include_dir / value
    return _reference("model file", value, source, path, model)


def _asset_references(
    elem: ET.Element, source: Path, include_dir: Path | None, folders: _Folders, model: Path
) -> list[Reference]:
    """The files of one asset element (a mesh, a texture's six sides, ...)."""
    kind, attributes, look_up_dir, read_dir = _MJCF_FILES[elem.tag]
    refs = []
    for attribute in attributes:
        value = elem.get(attribute)
        if not value:
            continue
        name = value
        if not Path(name).is_absolute() and not (folders.look_up[look_up_dir] / name).is_file():
            if include_dir is not None:
                name = str(include_dir / name)
        if folders.strip:
            name = _strip(name)
        path = folders.read_from[read_dir] / name  # an absolute name stays as it is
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


def _urdf_references(root: ET.Element, current: Path, model: Path) -> list[Reference]:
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
