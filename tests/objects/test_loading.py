"""Loading, repairing and refusing meshes; load_object on files."""

from __future__ import annotations

import inspect
import re

import numpy as np
import pytest
import trimesh
from numpy.testing import assert_allclose

from grasplens.errors import ConfigError, MeshError
from grasplens.objects import (
    MAX_FACES,
    SUPPORTED_EXTENSIONS,
    load_mesh,
    load_object,
    object_name,
)
from grasplens.objects.loading import repair_mesh

#: Extents (m) from shared/data/ycb/README.md, in no particular axis order.
YCB_EXTENTS = {
    "YcbCrackerBox": (0.072, 0.164, 0.213),
    "YcbMustardBottle": (0.096, 0.058, 0.192),
    "YcbTomatoSoupCan": (0.068, 0.068, 0.102),
}


def _write_obj(path, vertices, faces):
    lines = [f"v {float(x)!r} {float(y)!r} {float(z)!r}" for x, y, z in vertices]
    lines += ["f " + " ".join(str(i + 1) for i in face) for face in faces]
    path.write_text("\n".join(lines) + "\n")
    return path


def _box(extents=(0.1, 0.06, 0.04)):
    return trimesh.creation.box(extents=extents)


@pytest.mark.parametrize("name", sorted(YCB_EXTENTS))
def test_ycb_meshes_are_open_as_stored_and_closed_after_loading(ycb_path, name):
    path = ycb_path(name)
    stored = trimesh.load(path, force="mesh", process=True)
    assert not stored.is_watertight  # texture seams: the reason merging matters
    mesh = load_mesh(path)
    assert mesh.is_watertight and mesh.is_winding_consistent
    assert mesh.volume > 0
    assert_allclose(np.sort(mesh.extents), np.sort(YCB_EXTENTS[name]), atol=0.005)
    assert mesh.metadata["file_path"] == str(path)


@pytest.mark.parametrize("ext", [".stl", ".ply", ".glb"])
def test_other_formats_load_to_the_same_solid(tmp_path, ext):
    path = tmp_path / f"box{ext}"
    _box().export(path)
    mesh = load_mesh(path)
    assert mesh.is_watertight
    assert_allclose(mesh.volume, 0.1 * 0.06 * 0.04, rtol=1e-6)


def test_glb_scene_geometry_is_concatenated_with_transforms(tmp_path):
    scene = trimesh.Scene()
    scene.add_geometry(_box((0.1, 0.1, 0.1)), node_name="a")
    shift = trimesh.transformations.translation_matrix([0.2, 0.0, 0.0])
    scene.add_geometry(_box((0.1, 0.1, 0.1)), node_name="b", transform=shift)
    scene.export(tmp_path / "two.glb")
    mesh = load_mesh(tmp_path / "two.glb")
    assert_allclose(mesh.extents, (0.3, 0.1, 0.1), atol=1e-9)
    assert_allclose(mesh.volume, 2e-3, rtol=1e-6)


def test_seam_duplicates_are_merged_and_inside_out_meshes_flipped(tmp_path):
    box = _box()
    # Every face with its own three vertices (a "triangle soup"), wound inwards.
    soup = box.vertices[box.faces].reshape(-1, 3)
    faces = np.arange(len(soup)).reshape(-1, 3)[:, ::-1]
    mesh = load_mesh(_write_obj(tmp_path / "soup.obj", soup, faces))
    assert mesh.is_watertight
    assert len(mesh.vertices) == 8
    assert_allclose(mesh.volume, 0.1 * 0.06 * 0.04, rtol=1e-6)


def test_degenerate_and_duplicate_faces_are_dropped(tmp_path):
    box = _box()
    faces = np.vstack([box.faces, box.faces[:2], [[0, 0, 1]]])
    mesh = load_mesh(_write_obj(tmp_path / "dup.obj", box.vertices, faces))
    assert len(mesh.faces) == 12 and mesh.is_watertight


def test_missing_file_is_refused_with_its_path(tmp_path):
    path = tmp_path / "nowhere.obj"
    with pytest.raises(MeshError, match="nowhere.obj' does not exist"):
        load_mesh(path)


def test_unsupported_extension_lists_the_supported_ones(tmp_path):
    path = tmp_path / "thing.fbx"
    path.write_text("x")
    with pytest.raises(MeshError, match=r"thing\.fbx.*unsupported extension '\.fbx'") as info:
        load_mesh(path)
    assert all(ext in str(info.value) for ext in SUPPORTED_EXTENSIONS)


def test_unreadable_file_is_wrapped_with_its_path(tmp_path):
    path = tmp_path / "broken.glb"
    path.write_bytes(b"not a glb file at all" * 4)
    with pytest.raises(MeshError, match=r"broken\.glb' cannot be read as GLB"):
        load_mesh(path)


def test_file_without_faces_is_refused(tmp_path):
    path = tmp_path / "points.obj"
    path.write_text("v 0 0 0\nv 0.1 0 0\nv 0 0.1 0\n")
    with pytest.raises(MeshError, match=r"points\.obj' has 0 faces; expected a closed"):
        load_mesh(path)


def test_nan_vertices_are_refused(tmp_path):
    box = _box()
    vertices = box.vertices.copy()
    vertices[3, 1] = np.nan
    path = _write_obj(tmp_path / "nan.obj", vertices, box.faces)
    with pytest.raises(MeshError, match=r"nan\.obj' has 1 vertices with NaN or infinite.*index 3"):
        load_mesh(path)


def test_only_degenerate_faces_are_refused(tmp_path):
    path = _write_obj(tmp_path / "line.obj", [[0, 0, 0], [0.1, 0, 0], [0.2, 0, 0]], [[0, 1, 2]])
    with pytest.raises(MeshError, match=r"line\.obj' has only degenerate faces"):
        load_mesh(path)


def test_face_indices_out_of_range_are_refused():
    with pytest.raises(MeshError, match=r"mesh 'bad' has face indices outside 0\.\.2"):
        repair_mesh(np.eye(3) * 0.1, np.array([[0, 1, 5]]), label="mesh 'bad'")


def test_tiny_mesh_is_refused_with_its_extent(tmp_path):
    path = tmp_path / "tiny.stl"
    _box((5e-4, 4e-4, 3e-4)).export(path)
    with pytest.raises(MeshError, match=r"tiny\.stl' has largest extent 0\.0005; expected metres"):
        load_mesh(path)


def test_millimetre_mesh_is_refused_with_a_unit_hint(tmp_path):
    path = tmp_path / "mm.stl"
    _box((200.0, 100.0, 50.0)).export(path)
    with pytest.raises(MeshError, match=r"mm\.stl' has largest extent 200.*millimetres.*0\.2 m"):
        load_mesh(path)


def test_huge_mesh_without_unit_hint(tmp_path):
    path = tmp_path / "house.stl"
    _box((2e4, 1e4, 1e4)).export(path)
    with pytest.raises(MeshError, match=r"house\.stl' has largest extent 2e\+04") as info:
        load_mesh(path)
    assert "millimetres" not in str(info.value)


def test_open_mesh_is_refused_with_its_open_edge_count(tmp_path):
    cup = trimesh.creation.cylinder(radius=0.03, height=0.1, sections=16)
    top = cup.triangles_center[:, 2] > 0.0499
    path = _write_obj(tmp_path / "open.obj", cup.vertices, cup.faces[~top])
    with pytest.raises(MeshError, match=r"open\.obj' is not closed after repair: 16 open edges"):
        load_mesh(path)


def test_flat_closed_mesh_is_refused_for_zero_volume(tmp_path):
    # A tetrahedron squashed into a plane: closed, non-degenerate faces, no volume.
    vertices = [[0, 0, 0], [0.1, 0, 0], [0, 0.1, 0], [0.1, 0.1, 0]]
    faces = [[0, 1, 2], [0, 3, 1], [0, 2, 3], [1, 3, 2]]
    path = _write_obj(tmp_path / "flat.obj", vertices, faces)
    with pytest.raises(MeshError, match=r"flat\.obj' encloses volume 0 m\^3; expected a positive"):
        load_mesh(path)


def test_small_holes_are_filled(tmp_path):
    box = _box()
    path = _write_obj(tmp_path / "holed.obj", box.vertices, box.faces[1:])
    mesh = load_mesh(path)
    assert mesh.is_watertight
    assert_allclose(mesh.volume, 0.1 * 0.06 * 0.04, rtol=1e-6)


def test_load_object_on_a_ycb_file_uses_the_folder_name_and_convex_parts(ycb_path, tmp_path):
    path = ycb_path("YcbTomatoSoupCan")
    obj = load_object(path, decomposition="hull", cache_dir=tmp_path)
    assert obj.name == "YcbTomatoSoupCan"
    assert obj.source == str(path)
    assert [p.kind for p in obj.parts] == ["mesh"]
    assert_allclose(obj.mass, 500.0 * obj.volume, rtol=1e-9)
    # The file's frame is kept: the COM lies where the mesh puts it, not moved to the origin.
    assert_allclose(obj.com, obj.mesh.center_mass, atol=1e-9)


def test_object_name_is_the_stem_unless_generic(tmp_path):
    assert object_name(tmp_path / "banana.stl") == "banana"
    assert object_name(tmp_path / "Drill" / "model.obj") == "Drill"


def test_load_object_with_a_missing_mesh_path_names_the_file(tmp_path):
    with pytest.raises(MeshError, match=r"gone\.stl' does not exist"):
        load_object(tmp_path / "gone.stl")


def test_load_object_refuses_an_unknown_decomposition(tmp_path):
    with pytest.raises(ConfigError, match=r"decomposition 'magic' is unknown.*coacd"):
        load_object("box", decomposition="magic")


def _icosphere_file(tmp_path):
    sphere = trimesh.creation.icosphere(subdivisions=2, radius=0.05)  # 320 faces
    return _write_obj(tmp_path / "ball.obj", sphere.vertices, sphere.faces), len(sphere.faces)


def test_a_mesh_at_the_face_limit_loads_and_one_face_more_is_refused(tmp_path):
    path, n_faces = _icosphere_file(tmp_path)
    assert len(load_mesh(path, max_faces=n_faces).faces) == n_faces
    with pytest.raises(
        MeshError,
        match=re.escape(
            f"ball.obj' has {n_faces} faces, more than the limit of {n_faces - 1}; simplify it "
            "(e.g. trimesh's simplify_quadric_decimation or MeshLab) or raise the limit with "
            "--max-faces N"
        ),
    ):
        load_mesh(path, max_faces=n_faces - 1)


def test_load_object_refuses_a_mesh_over_the_face_limit_before_decomposing_it(tmp_path):
    path, n_faces = _icosphere_file(tmp_path)
    cache = tmp_path / "cache"
    with pytest.raises(MeshError, match=rf"ball\.obj' has {n_faces} faces, more than the limit"):
        load_object(path, max_faces=100, decomposition="hull", cache_dir=cache)
    assert not cache.exists() or not any(cache.iterdir())  # no decomposition was cached
    obj = load_object(path, max_faces=n_faces, decomposition="hull", cache_dir=cache)
    assert len(obj.mesh.faces) == n_faces


def test_the_face_limit_is_checked_before_repair(tmp_path):
    # An open mesh over the limit is refused for its size, not for its holes.
    sphere = trimesh.creation.icosphere(subdivisions=2, radius=0.05)
    path = _write_obj(tmp_path / "open.obj", sphere.vertices, sphere.faces[:-40])
    with pytest.raises(MeshError, match=r"open\.obj' has 280 faces, more than the limit of 100"):
        load_mesh(path, max_faces=100)


def test_face_counts_in_the_message_have_thousands_separators(tmp_path):
    sphere = trimesh.creation.icosphere(subdivisions=5, radius=0.05)  # 20,480 faces
    path = _write_obj(tmp_path / "fine.obj", sphere.vertices, sphere.faces)
    with pytest.raises(MeshError, match=r"has 20,480 faces, more than the limit of 1,000;"):
        load_mesh(path, max_faces=1000)


def test_the_default_face_limit_is_200_000():
    assert MAX_FACES == 200_000
    for function in (load_mesh, load_object):
        assert inspect.signature(function).parameters["max_faces"].default == MAX_FACES


@pytest.mark.parametrize("bad", [0, -5, 1.5, True, "100", None])
def test_a_face_limit_that_is_not_a_positive_integer_is_refused(tmp_path, bad):
    path, _ = _icosphere_file(tmp_path)
    message = re.escape(f"max_faces {bad!r} is invalid; expected a positive integer")
    with pytest.raises(ConfigError, match=message):
        load_mesh(path, max_faces=bad)
    with pytest.raises(ConfigError, match=message):
        load_object("box", max_faces=bad)  # checked for built-ins too


def test_a_numpy_integer_face_limit_is_accepted(tmp_path):
    path, n_faces = _icosphere_file(tmp_path)
    assert len(load_mesh(path, max_faces=np.int64(n_faces)).faces) == n_faces


def test_a_directory_given_as_a_mesh_says_it_is_a_directory(tmp_path):
    folder = tmp_path / "meshes.obj"
    folder.mkdir()
    with pytest.raises(MeshError, match=r"meshes\.obj' is a directory, not a file; expected"):
        load_mesh(folder)


def test_a_directory_given_as_an_object_lists_the_files_it_holds(tmp_path):
    folder = tmp_path / "YcbThing"
    folder.mkdir()
    (folder / "textured.obj").write_text("v 0 0 0\n")
    (folder / "model.urdf").write_text("<robot/>")
    (folder / "notes.txt").write_text("")
    with pytest.raises(MeshError) as info:
        load_object(folder)
    message = str(info.value)
    assert message.startswith(f"object {str(folder)!r} is a directory, not a file; expected")
    assert message.endswith("; it holds model.urdf, textured.obj")
