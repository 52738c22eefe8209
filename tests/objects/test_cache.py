"""The objects' on-disk cache: stable file names (old caches stay valid), one folder."""

from __future__ import annotations

import hashlib
import json

import numpy as np
import pytest
import trimesh

from grasplens.objects import load_object, stable_poses
from grasplens.objects.cache import CACHE_ENV_VAR, cache_file, write_cache
from grasplens.objects.decomposition import convex_decomposition


def test_a_cache_file_is_named_by_kind_and_the_sha256_of_its_sorted_json_key(tmp_path):
    key = {"mesh": "ab" * 32, "format": 1, "method": "coacd"}
    digest = hashlib.sha256(json.dumps(key, sort_keys=True).encode()).hexdigest()
    # The names written before the cache had its own module: changing them would orphan caches.
    assert cache_file("coacd", key, ".npz", tmp_path) == tmp_path / f"coacd-{digest[:32]}.npz"
    reordered = dict(reversed(list(key.items())))
    assert cache_file("coacd", reordered, ".npz", tmp_path) == cache_file(
        "coacd", key, ".npz", tmp_path
    )
    assert cache_file("coacd", {**key, "format": 2}, ".npz", tmp_path) != cache_file(
        "coacd", key, ".npz", tmp_path
    )


def test_write_cache_creates_the_folder_and_leaves_no_temp_file(tmp_path):
    file = tmp_path / "a" / "b" / "stable-poses-x.json"
    write_cache(file, lambda handle: handle.write(b"[]"))
    assert file.read_bytes() == b"[]"
    assert [p.name for p in file.parent.iterdir()] == [file.name]


def test_a_failed_cache_write_keeps_the_old_file(tmp_path):
    file = tmp_path / "coacd-x.npz"
    file.write_bytes(b"old")

    def fails(handle):
        handle.write(b"half")
        raise OSError("disk full")

    with pytest.raises(OSError, match="disk full"):
        write_cache(file, fails)
    assert file.read_bytes() == b"old"
    assert [p.name for p in tmp_path.iterdir()] == [file.name]


def test_decompositions_and_stable_poses_share_the_environment_folder(tmp_path, monkeypatch):
    monkeypatch.setenv(CACHE_ENV_VAR, str(tmp_path))
    mesh = trimesh.creation.box((0.05, 0.04, 0.03))
    mesh.vertices += np.array([0.011, 0.0, 0.0])  # a mesh no other test has cached
    convex_decomposition(mesh, method="vhacd", max_parts=2)
    obj = load_object("box:0.031x0.047x0.052")
    stable_poses(obj)
    names = sorted(p.name for p in tmp_path.iterdir())
    assert [n.split("-")[0] for n in names] == ["stable", "vhacd"]
    assert not any(n.startswith(".") for n in names)
