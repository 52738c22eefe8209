"""Load an object mesh from a file, repair what can be repaired and refuse what cannot.

:func:`load_mesh` reads OBJ/STL/PLY/GLB with trimesh, merges duplicated vertices (including the
texture and normal seam duplicates of textured OBJ files, which otherwise leave a "closed" mesh
full of open edges), drops degenerate and duplicate faces, fills small holes, makes the winding
consistent and outward, and checks the result: at least one face and at most :data:`MAX_FACES`
(checked before any repair: the work downstream, from stable poses to convex decomposition,
grows with the face count), finite coordinates, a size between 1 mm and 2 m, closed, positive
volume. Every refusal is a
:class:`~grasplens.errors.MeshError` naming the file, the problem and what was expected. The
mesh keeps the file's frame (nothing is re-centred) so that user annotations stay valid.
Textures are not kept: merging seam vertices discards per-vertex UVs. Not for mass properties
or collision geometry (see :mod:`grasplens.objects.mass`, :mod:`grasplens.objects.decomposition`).
"""

from __future__ import annotations

from numbers import Integral
from os import PathLike
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from grasplens.errors import ConfigError, MeshError

if TYPE_CHECKING:
    import trimesh

__all__ = [
    "MAX_EXTENT_M",
    "MAX_FACES",
    "MIN_EXTENT_M",
    "SUPPORTED_EXTENSIONS",
    "check_max_faces",
    "load_mesh",
    "repair_mesh",
]

#: File extensions :func:`load_mesh` reads (lower case, with the dot).
SUPPORTED_EXTENSIONS: tuple[str, ...] = (".obj", ".stl", ".ply", ".glb")
#: Smallest accepted largest bounding-box side, metres.
MIN_EXTENT_M = 1e-3
#: Largest accepted largest bounding-box side, metres.
MAX_EXTENT_M = 2.0
#: Most faces a mesh file may have by default (as stored, before repair). Stable poses and the
#: convex decomposition grow with the face count: a 1.3M-face scan took minutes and 5 GB.
MAX_FACES = 200_000


def check_max_faces(max_faces: object) -> int:
    """``max_faces`` as an int if it is a positive integer; :class:`ConfigError` otherwise."""
    if isinstance(max_faces, bool) or not isinstance(max_faces, Integral) or max_faces < 1:
        raise ConfigError(
            f"max_faces {max_faces!r} is invalid; expected a positive integer number of faces "
            f"(default {MAX_FACES:,})"
        )
    return int(max_faces)


def load_mesh(
    path: str | PathLike[str],
    *,
    max_faces: int = MAX_FACES,
    transform: np.ndarray | None = None,
) -> trimesh.Trimesh:
    """Read, repair and validate a mesh file.

    Parameters
    ----------
    path : a ``.obj``, ``.stl``, ``.ply`` or ``.glb`` file, coordinates in metres. A GLB scene is
        flattened with its node transforms applied.
    max_faces : most faces the file may have (counted as stored, before repair); a larger mesh
        is refused before any work is done on it.
    transform : (4, 4) float, affine map applied to the vertices as read, before repair and
        the size checks (an object file's mesh scale and origin, e.g. a millimetre mesh with
        scale 0.001); None keeps the file's coordinates.

    Returns
    -------
    A watertight, consistently wound :class:`trimesh.Trimesh` with positive volume, in the
    file's frame (metres), or in the frame ``transform`` maps into.
    ``mesh.metadata["file_path"]`` holds the absolute path.

    Raises
    ------
    MeshError
        The file is missing, has an unsupported extension, cannot be parsed, has no faces or
        more than ``max_faces``, non-finite vertices, an absurd size, is not closed, or
        encloses no volume.
    ConfigError
        ``max_faces`` is not a positive integer.
    """
    max_faces = check_max_faces(max_faces)
    file = Path(path).expanduser().resolve()
    label = f"mesh '{file}'"
    if file.suffix.lower() not in SUPPORTED_EXTENSIONS:
        raise MeshError(
            f"{label} has unsupported extension {file.suffix or '(none)'!r}; "
            f"expected one of {', '.join(SUPPORTED_EXTENSIONS)}"
        )
    if file.is_dir():
        raise MeshError(f"{label} is a directory, not a file; expected a path to a mesh file")
    if not file.is_file():
        raise MeshError(f"{label} does not exist; expected a path to a mesh file")
    import trimesh

    try:
        raw = trimesh.load(file, force="mesh", process=False)
    except Exception as exc:  # trimesh raises anything from ValueError to IndexError
        raise MeshError(
            f"{label} cannot be read as {file.suffix.lower()[1:].upper()}: "
            f"{type(exc).__name__}: {exc}"
        ) from exc
    faces = np.asarray(getattr(raw, "faces", np.empty((0, 3))), dtype=np.int64).reshape(-1, 3)
    if len(faces) > max_faces:
        raise MeshError(
            f"{label} has {len(faces):,} faces, more than the limit of {max_faces:,}; simplify it "
            "(e.g. trimesh's simplify_quadric_decimation or MeshLab) or raise the limit with "
            "--max-faces N"
        )
    vertices = np.asarray(getattr(raw, "vertices", np.empty((0, 3))), dtype=float).reshape(-1, 3)
    matrix = np.eye(4) if transform is None else np.asarray(transform, dtype=float).reshape(4, 4)
    if not np.array_equal(matrix, np.eye(4)):  # identity: the file's floats, bit for bit
        vertices = vertices @ matrix[:3, :3].T + matrix[:3, 3]
    mesh = repair_mesh(vertices, faces, label=label)
    mesh.metadata["file_path"] = str(file)
    mesh.metadata["name"] = file.name
    return mesh


def repair_mesh(vertices: np.ndarray, faces: np.ndarray, *, label: str = "mesh") -> trimesh.Trimesh:
    """Repair and validate raw triangle soup (the work behind :func:`load_mesh`).

    vertices : (n, 3) float, metres. faces : (m, 3) int indices into ``vertices``.
    label : how error messages name the mesh (e.g. ``"mesh '/path/x.obj'"``).
    """
    import trimesh

    if len(faces) == 0:
        raise MeshError(f"{label} has 0 faces; expected a closed triangle surface")
    bad = ~np.isfinite(vertices).all(axis=1)
    if bad.any():
        raise MeshError(
            f"{label} has {int(bad.sum())} vertices with NaN or infinite coordinates "
            f"(first at index {int(np.flatnonzero(bad)[0])}); expected finite coordinates in metres"
        )
    if faces.min() < 0 or faces.max() >= len(vertices):
        raise MeshError(
            f"{label} has face indices outside 0..{len(vertices) - 1}; expected valid indices"
        )
    mesh = trimesh.Trimesh(vertices=vertices, faces=faces, process=False)
    # Exact duplicates first (texture/normal seams), then geometry clean-up on the merged mesh.
    mesh.merge_vertices(merge_tex=True, merge_norm=True)
    mesh.update_faces(mesh.nondegenerate_faces())
    mesh.update_faces(mesh.unique_faces())
    mesh.remove_unreferenced_vertices()
    if len(mesh.faces) == 0:
        raise MeshError(f"{label} has only degenerate faces; expected a closed triangle surface")

    extent = float(np.max(mesh.extents))
    if extent < MIN_EXTENT_M or extent > MAX_EXTENT_M:
        hint = ""
        if extent > MAX_EXTENT_M and MIN_EXTENT_M <= extent / 1000.0 <= MAX_EXTENT_M:
            hint = (
                f" (it looks like millimetres: scaled by 0.001 it would be {extent / 1000:.4g} m)"
            )
        raise MeshError(
            f"{label} has largest extent {extent:.4g}; expected metres, between "
            f"{MIN_EXTENT_M:g} and {MAX_EXTENT_M:g}{hint}"
        )

    if not mesh.is_watertight:
        trimesh.repair.fill_holes(mesh)
    if not mesh.is_watertight:
        open_edges, non_manifold = _edge_defects(mesh)
        raise MeshError(
            f"{label} is not closed after repair: {open_edges} open edges (used by one face) "
            f"and {non_manifold} non-manifold edges (used by more than two); expected a "
            "watertight surface (close the holes in a mesh editor)"
        )
    # A flat mesh has zero volume and its centre of mass divides by it; it is refused below.
    with np.errstate(invalid="ignore", divide="ignore"):
        trimesh.repair.fix_winding(mesh)
        trimesh.repair.fix_inversion(mesh)
        trimesh.repair.fix_normals(mesh)
        volume = float(mesh.volume)
    if not np.isfinite(volume) or volume <= 1e-12:
        raise MeshError(
            f"{label} encloses volume {volume:.3g} m^3; expected a positive volume "
            "(the surface is flat or folded onto itself)"
        )
    return mesh


def _edge_defects(mesh: trimesh.Trimesh) -> tuple[int, int]:
    """Numbers of distinct edges used by one face (open) and by more than two (non-manifold)."""
    _, counts = np.unique(mesh.edges_sorted, axis=0, return_counts=True)
    return int(np.sum(counts == 1)), int(np.sum(counts > 2))
