"""Safe reading of one untrusted object XML file, and the parsing helpers URDF and MJCF share.

:class:`XmlReader` parses an object file with :mod:`xml.etree` only after checking it: it must
exist, be at most :data:`MAX_DESCRIPTION_BYTES`, declare no DTD or entities and use no namespaces
(xacro); nothing in it is executed or included. Its helpers read numbers, positive values, mesh
file paths (relative to the file, no ``package://``) and inertias, and every refusal is a one-line
:class:`~grasplens.errors.MeshError` that names the file. :func:`mesh_scale` and
:func:`mesh_transform` place a mesh by its scale and origin. Not for what URDF or MJCF elements
mean (see :mod:`~grasplens.objects.urdf_reader` and :mod:`~grasplens.objects.mjcf_reader`).
"""

from __future__ import annotations

import os
import re
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np

from grasplens.errors import MeshError

__all__ = ["MAX_DESCRIPTION_BYTES", "XmlReader", "mesh_scale", "mesh_transform", "named"]

#: Largest object file accepted, bytes: one object's description is a few kB.
MAX_DESCRIPTION_BYTES = 4 * 2**20


class XmlReader:
    """Parsing helpers that name the file in every error."""

    def __init__(self, file: Path) -> None:
        self.file = file
        self.folder = file.parent

    def error(self, message: str) -> MeshError:
        return MeshError(f"{str(self.file)!r}: {message}")

    def parse(self) -> ET.Element:
        if not self.file.is_file():
            raise self.error("object file does not exist; expected a URDF or MJCF file")
        size = self.file.stat().st_size
        if size > MAX_DESCRIPTION_BYTES:
            raise self.error(
                f"object file has {size:,} bytes, more than the limit of "
                f"{MAX_DESCRIPTION_BYTES:,}; expected the description of one object"
            )
        try:
            data = self.file.read_bytes()
        except OSError as exc:
            raise self.error(f"cannot be read: {exc}") from exc
        if re.search(rb"<!\s*(DOCTYPE|ENTITY)", data, flags=re.IGNORECASE):
            raise self.error(
                "declares a DTD or entities (<!DOCTYPE>/<!ENTITY>); expected plain XML (object "
                "files are untrusted, and entities are never expanded)"
            )
        try:
            root = ET.fromstring(data)
        except ET.ParseError as exc:
            raise self.error(
                f"is not well-formed XML ({exc}); expected a URDF or MJCF file"
            ) from exc
        for elem in root.iter():
            if isinstance(elem.tag, str) and elem.tag.startswith("{"):
                raise self.error(
                    f"has a namespaced element <{elem.tag}> (xacro?); expected a plain URDF or "
                    "MJCF file (expand a xacro file first: xacro in.urdf.xacro > out.urdf)"
                )
        return root

    def numbers(
        self,
        value: str | None,
        count: int | tuple[int, ...],
        where: str,
        unit: str,
        *,
        default: tuple[float, ...] | None = None,
    ) -> np.ndarray:
        """``value`` as whitespace-separated finite numbers, ``count`` of them."""
        counts = (count,) if isinstance(count, int) else count
        if value is None:
            if default is None:
                raise self.error(f"{where} is missing; expected {_count_text(counts)} ({unit})")
            return np.asarray(default, dtype=float)
        try:
            out = np.asarray([float(v) for v in value.split()], dtype=float)
        except ValueError:
            out = np.asarray([np.nan])
        if len(out) not in counts or not np.isfinite(out).all():
            raise self.error(f"{where} is {value!r}; expected {_count_text(counts)} ({unit})")
        return out

    def positive(self, value: str | None, where: str, unit: str) -> float:
        number = float(self.numbers(value, 1, where, unit)[0])
        if number <= 0:
            raise self.error(f"{where} is {value!r}; expected a value > 0 ({unit})")
        return number

    def mesh_file(self, value: str | None, folder: Path, where: str) -> Path:
        """The mesh file ``value`` names, resolved against ``folder``; it must exist."""
        if value is None or not value.strip():
            raise self.error(f"{where} names no mesh file; expected a path relative to the file")
        text = value.strip()
        if text.startswith("file://"):
            text = text[len("file://") :]
        elif "://" in text:
            scheme = text.split("://", 1)[0]
            raise self.error(
                f"{where} names mesh {value!r}, a {scheme}:// URI; expected a path relative to "
                f"the file (grasplens resolves no ROS packages: replace '{scheme}://<package>/' "
                "by the path from this file's folder)"
            )
        mesh = Path(os.path.normpath(folder / Path(text).expanduser()))
        if not mesh.is_file():
            raise self.error(
                f"{where} names mesh {value!r}, which does not exist at {str(mesh)!r}; expected "
                "a mesh file (paths are relative to the object file's folder)"
            )
        return mesh

    def inertia(self, inertia: np.ndarray, where: str) -> np.ndarray:
        """``inertia`` if it is a physical inertia (MuJoCo's checks); an error otherwise."""
        moments = np.sort(np.linalg.eigvalsh(inertia))
        text = ", ".join(f"{m:.4g}" for m in moments)
        if not np.isfinite(moments).all() or moments[0] <= 0:
            raise self.error(
                f"{where} has principal moments {text}; expected positive values (kg m^2)"
            )
        if moments[0] + moments[1] < moments[2] * (1 - 1e-9):
            raise self.error(
                f"{where} has principal moments {text}, which break the triangle inequality "
                "(the two smallest must sum to at least the largest, as for any rigid body); "
                "expected a physical inertia"
            )
        return inertia


def _count_text(counts: tuple[int, ...]) -> str:
    words = " or ".join(str(c) for c in counts)
    return f"{words} number{'s' if counts != (1,) else ''}"


def mesh_transform(rotation: np.ndarray, position: np.ndarray, scale: np.ndarray) -> np.ndarray:
    matrix = np.eye(4)
    matrix[:3, :3] = rotation @ np.diag(scale)
    matrix[:3, 3] = position
    return matrix


def mesh_scale(reader: XmlReader, value: str | None, where: str) -> np.ndarray:
    scale = reader.numbers(value, (1, 3), where, "positive factors", default=(1.0, 1.0, 1.0))
    if (scale <= 0).any():
        raise reader.error(
            f"{where} is {value!r}; expected positive factors (mirroring is refused)"
        )
    return np.broadcast_to(scale, 3).astype(float)


def named(elem: ET.Element) -> str:
    return repr(elem.get("name", "(unnamed)"))
