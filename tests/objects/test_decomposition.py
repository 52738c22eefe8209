"""Convex decomposition: convex pieces that cover the mesh, an on-disk cache that is reused."""

from __future__ import annotations

import importlib
import time

import numpy as np
import pytest
import trimesh
from numpy.testing import assert_allclose

from grasplens.errors import ConfigError, MeshError
from grasplens.objects import convex_decomposition, load_mesh, load_object

decomposition = importlib.import_module("grasplens.objects.decomposition")


@pytest.fixture(scope="module")
def l_shape():
    """A concave L: no single convex hull fits it (metres)."""
    a = trimesh.creation.box(extents=(0.10, 0.03, 0.03))
    b = trimesh.creation.box(extents=(0.03, 0.03, 0.10))
    b.apply_translation((-0.035, 0.0, 0.035))
    mesh = trimesh.boolean.union([a, b], engine="manifold")
    assert mesh.is_watertight
    return mesh


def _check_pieces(mesh, pieces, *, cover_atol, volume_rtol):
    for vertices, faces in pieces:
        piece = trimesh.Trimesh(vertices, faces)
        assert piece.is_convex and piece.volume > 0
    stacked = np.vstack([v for v, _ in pieces])
    assert_allclose(stacked.min(axis=0), mesh.bounds[0], atol=cover_atol)
    assert_allclose(stacked.max(axis=0), mesh.bounds[1], atol=cover_atol)
    total = sum(trimesh.Trimesh(v, f).volume for v, f in pieces)
    assert_allclose(total, mesh.volume, rtol=volume_rtol)


def test_concave_mesh_splits_into_convex_pieces_that_cover_it(l_shape, tmp_path):
    pieces = convex_decomposition(l_shape, cache_dir=tmp_path)
    assert 2 <= len(pieces) <= 16
    _check_pieces(l_shape, pieces, cover_atol=2e-3, volume_rtol=0.15)


def test_vhacd_pieces_are_convex_and_inside_the_bounds(l_shape, tmp_path):
    # V-HACD 4 over-decomposes low-poly solids (kmammou/v-hacd#157, #167): only the contract
    # that holds for any input is checked here; coacd is the default for that reason.
    pieces = convex_decomposition(l_shape, method="vhacd", cache_dir=tmp_path, max_parts=8)
    assert 1 <= len(pieces) <= 8
    for vertices, faces in pieces:
        assert trimesh.Trimesh(vertices, faces).is_convex
        assert np.all(vertices >= l_shape.bounds[0] - 2e-3)
        assert np.all(vertices <= l_shape.bounds[1] + 2e-3)


def test_hull_is_one_piece_and_never_cached(l_shape, tmp_path):
    pieces = convex_decomposition(l_shape, method="hull", cache_dir=tmp_path)
    assert len(pieces) == 1
    assert_allclose(trimesh.Trimesh(*pieces[0]).volume, l_shape.convex_hull.volume, rtol=1e-9)
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("name", ["YcbCrackerBox", "YcbMustardBottle"])
def test_ycb_meshes_decompose_with_the_defaults(ycb_path, name, tmp_path):
    mesh = load_mesh(ycb_path(name))
    pieces = convex_decomposition(mesh, cache_dir=tmp_path)
    assert 1 <= len(pieces) <= 16
    _check_pieces(mesh, pieces, cover_atol=5e-3, volume_rtol=0.15)


def test_second_call_reads_the_cache(l_shape, tmp_path, monkeypatch):
    first = convex_decomposition(l_shape, cache_dir=tmp_path)
    files = list(tmp_path.iterdir())
    assert len(files) == 1 and files[0].suffix == ".npz"  # no temporary file left behind

    def must_not_run(*args):
        raise AssertionError("recomputed instead of reading the cache")

    monkeypatch.setitem(decomposition._METHODS, "coacd", (must_not_run, "coacd"))
    again = convex_decomposition(l_shape, cache_dir=tmp_path)
    assert len(again) == len(first)
    for (v1, f1), (v2, f2) in zip(first, again, strict=True):
        np.testing.assert_array_equal(v1, v2)
        np.testing.assert_array_equal(f1, f2)


def test_cache_folder_comes_from_the_environment(l_shape, tmp_path, monkeypatch):
    monkeypatch.setenv("GRASPLENS_CACHE_DIR", str(tmp_path / "env"))
    convex_decomposition(l_shape)
    assert len(list((tmp_path / "env").glob("coacd-*.npz"))) == 1


def test_parameters_are_part_of_the_cache_key(l_shape, tmp_path):
    convex_decomposition(l_shape, cache_dir=tmp_path, max_parts=4)
    convex_decomposition(l_shape, cache_dir=tmp_path, max_parts=8)
    assert len(list(tmp_path.glob("*.npz"))) == 2


def test_damaged_cache_file_is_recomputed(l_shape, tmp_path):
    convex_decomposition(l_shape, cache_dir=tmp_path)
    (file,) = tmp_path.glob("*.npz")
    file.write_bytes(b"half a file")
    pieces = convex_decomposition(l_shape, cache_dir=tmp_path)
    assert pieces and np.load(file)["n_parts"] == len(pieces)


def test_unwritable_cache_warns_and_still_returns(l_shape, tmp_path):
    blocker = tmp_path / "file"
    blocker.write_text("not a folder")
    with pytest.warns(UserWarning, match="cannot write the decomposition cache"):
        pieces = convex_decomposition(l_shape, cache_dir=blocker / "sub")
    assert pieces


def test_load_object_uses_cached_mesh_parts(tmp_path):
    path = tmp_path / "l.stl"
    a = trimesh.creation.box(extents=(0.10, 0.03, 0.03))
    b = trimesh.creation.box(extents=(0.03, 0.03, 0.10))
    b.apply_translation((-0.035, 0.0, 0.035))
    trimesh.boolean.union([a, b], engine="manifold").export(path)
    start = time.perf_counter()
    obj = load_object(path, cache_dir=tmp_path / "cache")
    assert obj.name == "l" and len(obj.parts) >= 2
    assert all(p.kind == "mesh" and p.vertices.shape[1] == 3 for p in obj.parts)
    first = time.perf_counter() - start
    start = time.perf_counter()
    load_object(path, cache_dir=tmp_path / "cache")
    assert time.perf_counter() - start < max(first, 0.5)


def test_unknown_method_lists_the_methods(l_shape):
    with pytest.raises(
        ConfigError, match=r"method 'quickhull' is unknown.*'coacd', 'vhacd', 'hull'"
    ):
        convex_decomposition(l_shape, method="quickhull")


@pytest.mark.parametrize("threshold", [0.0, 1.5, float("nan")])
def test_bad_threshold_is_refused(l_shape, threshold):
    with pytest.raises(ConfigError, match=rf"threshold {threshold!r} is invalid"):
        convex_decomposition(l_shape, threshold=threshold)


@pytest.mark.parametrize("max_parts", [0, 2.5])
def test_bad_max_parts_is_refused(l_shape, max_parts):
    with pytest.raises(ConfigError, match=rf"max_parts {max_parts!r} is invalid"):
        convex_decomposition(l_shape, max_parts=max_parts)


def test_library_failure_is_wrapped_naming_the_mesh(l_shape, tmp_path, monkeypatch):
    def boom(*args):
        raise RuntimeError("native crash")

    monkeypatch.setitem(decomposition._METHODS, "coacd", (boom, "coacd"))
    with pytest.raises(MeshError, match=r"decomposition of 'my_l' with coacd failed: RuntimeError"):
        convex_decomposition(l_shape, cache_dir=tmp_path, name="my_l")


def test_missing_library_says_what_to_install(l_shape, tmp_path, monkeypatch):
    def missing(*args):
        raise ImportError("No module named 'vhacdx'")

    monkeypatch.setitem(decomposition._METHODS, "vhacd", (missing, "vhacdx"))
    with pytest.raises(MeshError, match=r"'vhacd' needs the package 'vhacdx': pip install vhacdx"):
        convex_decomposition(l_shape, method="vhacd", cache_dir=tmp_path)


def test_no_usable_piece_is_refused(l_shape, tmp_path, monkeypatch):
    def flat(*args):
        return [(np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [1, 1, 0]], float), np.zeros((0, 3)))]

    monkeypatch.setitem(decomposition._METHODS, "coacd", (flat, "coacd"))
    with pytest.raises(MeshError, match=r"'my_l' with coacd returned no piece with volume"):
        convex_decomposition(l_shape, cache_dir=tmp_path, name="my_l")
