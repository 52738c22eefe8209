"""Convex decomposition of a closed mesh into collision pieces, cached on disk.

MuJoCo collides meshes through their convex hulls, so a concave object needs several convex
pieces. :func:`convex_decomposition` runs CoACD (``"coacd"``, default), V-HACD (``"vhacd"``,
through ``vhacdx``) or a single convex hull (``"hull"``), and keeps the result in a ``.npz``
cache keyed by the mesh's geometry, the method, its parameters and the library version, so a
mesh is decomposed once per machine. Not for repairing meshes (see
:mod:`grasplens.objects.loading`) nor for built-in objects, whose collision geometry is made of
MuJoCo primitives (see :mod:`grasplens.objects.builtin`).
"""

from __future__ import annotations

import importlib.metadata
import warnings
from collections.abc import Callable
from os import PathLike
from pathlib import Path
from typing import TYPE_CHECKING, Any, TypeAlias

import numpy as np

from grasplens.errors import ConfigError, MeshError
from grasplens.objects.cache import CACHE_ENV_VAR, cache_directory, cache_file, write_cache
from grasplens.objects.model import mesh_hash

if TYPE_CHECKING:
    import trimesh

__all__ = [
    "CACHE_ENV_VAR",  # re-exported from grasplens.objects.cache, its home
    "COACD_SETTINGS",
    "DECOMPOSITION_METHODS",
    "VHACD_SETTINGS",
    "cache_directory",  # re-exported from grasplens.objects.cache, its home
    "convex_decomposition",
]

#: CoACD settings besides ``threshold`` and ``max_parts``. CoACD's defaults take about a minute
#: on a 16k-face YCB mesh; with preprocessing (manifold remeshing) off — loaded meshes are
#: already closed — and a smaller tree search, the tomato soup can takes a few seconds with a
#: hull volume within ~6 % of the mesh's.
COACD_SETTINGS: dict[str, Any] = {
    "preprocess_mode": "off",
    "resolution": 1000,
    "mcts_nodes": 10,
    "mcts_iterations": 50,
    "mcts_max_depth": 2,
    "decimate": True,
    "max_ch_vertex": 64,
    "seed": 0,
}

#: V-HACD settings besides ``max_parts`` and ``threshold`` (tolerated volume error).
VHACD_SETTINGS: dict[str, Any] = {
    "resolution": 100_000,
    "maxNumVerticesPerCH": 64,
    "asyncACD": False,
    # The default flood fill leaves closed YCB cans hollow (pieces hold ~60 % of the volume).
    "fillMode": "raycast",
}

# Bumped when the cache layout or the post-processing of pieces changes.
_CACHE_FORMAT = 1

Part: TypeAlias = tuple[np.ndarray, np.ndarray]


def _version(package: str) -> str:
    try:
        return importlib.metadata.version(package)
    except importlib.metadata.PackageNotFoundError:
        return "unknown"


def _run_coacd(mesh: trimesh.Trimesh, threshold: float, max_parts: int) -> list[Part]:
    import coacd

    coacd.set_log_level("error")
    pieces = coacd.run_coacd(
        coacd.Mesh(np.asarray(mesh.vertices, float), np.asarray(mesh.faces, np.int32)),
        threshold=threshold,
        max_convex_hull=max_parts,
        **COACD_SETTINGS,
    )
    return [(np.asarray(v, float), np.asarray(f, np.int64)) for v, f in pieces]


def _run_vhacd(mesh: trimesh.Trimesh, threshold: float, max_parts: int) -> list[Part]:
    import vhacdx

    pieces = vhacdx.compute_vhacd(
        np.asarray(mesh.vertices, np.float64),
        np.asarray(mesh.faces, np.uint32),
        maxConvexHulls=max_parts,
        minimumVolumePercentErrorAllowed=100.0 * threshold,
        **VHACD_SETTINGS,
    )
    return [(np.asarray(v, float), np.asarray(f, np.int64)) for v, f in pieces]


def _run_hull(mesh: trimesh.Trimesh, threshold: float, max_parts: int) -> list[Part]:
    hull = mesh.convex_hull
    return [(np.asarray(hull.vertices, float), np.asarray(hull.faces, np.int64))]


#: method name → (runner, package whose version enters the cache key).
_METHODS: dict[str, tuple[Callable[[trimesh.Trimesh, float, int], list[Part]], str]] = {
    "coacd": (_run_coacd, "coacd"),
    "vhacd": (_run_vhacd, "vhacdx"),
    "hull": (_run_hull, "trimesh"),
}
#: Names accepted by ``convex_decomposition(method=...)``.
DECOMPOSITION_METHODS: tuple[str, ...] = tuple(_METHODS)


def _convex_pieces(pieces: list[Part]) -> list[Part]:
    """Each piece as its own convex hull; flat or tiny pieces (MuJoCo rejects them) dropped."""
    import trimesh

    out = []
    for vertices, _faces in pieces:
        if len(vertices) < 4:
            continue
        # Slivers have zero volume and trimesh divides by it while orienting their hull.
        with np.errstate(invalid="ignore", divide="ignore"):
            try:
                hull = trimesh.convex.convex_hull(vertices)
            except Exception:  # qhull refuses coplanar point sets: not a usable piece
                continue
            volume = float(hull.volume)
        if np.isfinite(volume) and volume > 1e-12:
            out.append((np.asarray(hull.vertices, float), np.asarray(hull.faces, np.int64)))
    return out


def _cache_key(digest: str, method: str, threshold: float, max_parts: int) -> dict[str, Any]:
    """Everything a decomposition depends on: it names the cache file."""
    settings = {"coacd": COACD_SETTINGS, "vhacd": VHACD_SETTINGS}.get(method, {})
    return {
        "format": _CACHE_FORMAT,
        "mesh": digest,
        "method": method,
        "threshold": threshold,
        "max_parts": max_parts,
        "settings": settings,
        "version": _version(_METHODS[method][1]),
    }


def _read_cache(file: Path) -> list[Part] | None:
    try:
        with np.load(file) as data:
            n = int(data["n_parts"])
            return [(data[f"vertices_{i}"], data[f"faces_{i}"]) for i in range(n)]
    except (OSError, KeyError, ValueError):
        # Missing or damaged (e.g. written by an older version): recompute.
        return None


def _write_cache(file: Path, pieces: list[Part]) -> None:
    # Any: numpy's stubs would match a str -> ndarray mapping against savez's allow_pickle.
    arrays: dict[str, Any] = {"n_parts": np.array(len(pieces))}
    for i, (vertices, faces) in enumerate(pieces):
        arrays[f"vertices_{i}"] = vertices
        arrays[f"faces_{i}"] = faces
    write_cache(file, lambda handle: np.savez(handle, **arrays))


def convex_decomposition(
    mesh: trimesh.Trimesh,
    *,
    method: str = "coacd",
    threshold: float = 0.08,
    max_parts: int = 16,
    cache_dir: str | PathLike[str] | None = None,
    name: str | None = None,
) -> list[tuple[np.ndarray, np.ndarray]]:
    """Split a closed mesh into convex pieces.

    Parameters
    ----------
    mesh : closed mesh, metres, object frame.
    method : ``"coacd"`` (default), ``"vhacd"`` or ``"hull"`` (one convex hull; never cached,
        computing it is faster than reading a file). V-HACD 4 is fast on dense organic meshes
        but over-decomposes low-poly solids into slivers that miss much of the volume
        (kmammou/v-hacd#157, #167); prefer coacd for boxes and machined parts.
    threshold : concavity tolerance for CoACD (fraction of the mesh size); for V-HACD the
        tolerated volume error as a fraction (0.08 → 8 %). Unused by ``"hull"``.
    max_parts : at most this many pieces.
    cache_dir : cache folder; default ``$GRASPLENS_CACHE_DIR`` or ``~/.cache/grasplens/convex``.
    name : how error messages name the mesh; default its file path or its hash.

    Returns
    -------
    list of (vertices, faces): vertices (n, 3) float, metres, object frame; faces (m, 3) int64.
    Each piece is a convex hull with positive volume.

    Raises
    ------
    ConfigError
        Unknown method, or threshold/max_parts out of range.
    MeshError
        The decomposition library failed or returned no usable piece.
    """
    if method not in _METHODS:
        raise ConfigError(
            f"decomposition method {method!r} is unknown; expected one of {DECOMPOSITION_METHODS}"
        )
    if not (np.isfinite(threshold) and 0.0 < threshold <= 1.0):
        raise ConfigError(f"decomposition threshold {threshold!r} is invalid; expected 0 < t <= 1")
    if int(max_parts) != max_parts or max_parts < 1:
        raise ConfigError(f"max_parts {max_parts!r} is invalid; expected an integer >= 1")
    threshold, max_parts = float(threshold), int(max_parts)
    digest = mesh_hash(mesh.vertices, mesh.faces)
    label = name or mesh.metadata.get("file_path") or f"mesh {digest[:12]}"

    file = None
    if method != "hull":
        key = _cache_key(digest, method, threshold, max_parts)
        file = cache_file(method, key, ".npz", cache_dir)
        cached = _read_cache(file)
        if cached is not None:
            return cached

    runner, package = _METHODS[method]
    try:
        pieces = _convex_pieces(runner(mesh, threshold, max_parts))
    except ImportError as exc:
        raise MeshError(
            f"decomposition method {method!r} needs the package {package!r}: pip install {package}"
        ) from exc
    except Exception as exc:  # native libraries raise anything; never leak it raw
        raise MeshError(
            f"convex decomposition of '{label}' with {method} failed: {type(exc).__name__}: {exc}"
        ) from exc
    if not pieces:
        raise MeshError(
            f"convex decomposition of '{label}' with {method} returned no piece with volume; "
            "expected at least one (try method='hull')"
        )
    if file is not None:
        try:
            _write_cache(file, pieces)
        except OSError as exc:
            # A read-only cache must not stop the work; it only makes the next call slower.
            warnings.warn(
                f"cannot write the decomposition cache '{file}' for '{label}': {exc}; "
                f"set {CACHE_ENV_VAR} or cache_dir to a writable folder",
                stacklevel=2,
            )
    return pieces
