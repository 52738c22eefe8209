"""The built-ins' meshes and mass properties made in numpy (objects.primitives, objects.mass), so
that a run on a built-in needs no trimesh, are trimesh's bit for bit: what keeps stored results
unchanged."""

from __future__ import annotations

import numpy as np
import pytest

PRIMITIVE_SIZES = [
    ("box", (0.05, 0.15, 0.2)),
    ("box", (0.0031, 1.7, 0.012)),
    ("cylinder", (0.03, 0.12)),
    ("cylinder", (0.0043, 0.9)),
    ("sphere", (0.03,)),
    ("sphere", (0.0071,)),
]


def _primitive_pair(kind: str, size: tuple[float, ...]):
    import trimesh

    from grasplens.objects.primitives import box_surface, cylinder_surface, icosphere_surface

    if kind == "box":
        return trimesh.creation.box(extents=size), box_surface(size)
    if kind == "cylinder":
        radius, height = size
        made = trimesh.creation.cylinder(radius=radius, height=height, sections=64)
        return made, cylinder_surface(radius, height, sections=64)
    return trimesh.creation.icosphere(subdivisions=3, radius=size[0]), icosphere_surface(3, size[0])


def _same_bits(a, b) -> bool:
    a, b = np.asarray(a), np.asarray(b)
    return a.shape == b.shape and a.dtype == b.dtype and a.tobytes() == b.tobytes()


@pytest.mark.parametrize(("kind", "size"), PRIMITIVE_SIZES)
def test_a_primitive_s_numpy_mesh_is_trimesh_s_bit_for_bit(kind, size):
    made, surface = _primitive_pair(kind, size)
    assert _same_bits(made.vertices, surface.vertices)
    assert _same_bits(made.faces, surface.faces)
    assert _same_bits(made.area_faces, surface.area_faces)  # what the sampler draws faces by
    assert _same_bits(made.convex_hull.vertices, surface.hull_vertices)  # the outline (Q2)
    assert _same_bits(made.bounds, surface.bounds)


@pytest.mark.parametrize("spec", ["box", "cylinder:0.02x0.05", "sphere", "mug", "star"])
def test_mass_properties_without_trimesh_are_trimesh_s(spec, tmp_path, monkeypatch):
    import trimesh

    from grasplens.objects import load_object
    from grasplens.objects.mass import unit_density_properties

    monkeypatch.setenv("GRASPLENS_CACHE_DIR", str(tmp_path))
    mesh = load_object(spec).mesh
    expected = trimesh.triangles.mass_properties(mesh.triangles, density=1.0)
    volume, com, inertia = unit_density_properties(mesh.triangles)
    assert _same_bits(expected.volume, volume)
    assert _same_bits(expected.center_mass, com)
    assert _same_bits(expected.inertia, inertia)


def test_the_cached_mug_is_the_mug_trimesh_builds(tmp_path, monkeypatch):
    from grasplens.objects.library import load_object
    from grasplens.objects.mug import mug_arrays, mug_mesh

    monkeypatch.setenv("GRASPLENS_CACHE_DIR", str(tmp_path))
    mug_arrays.cache_clear()
    built = load_object("mug")  # built by trimesh and stored
    mug_arrays.cache_clear()
    cached = load_object("mug")  # read back from the cache
    mesh = mug_mesh()
    mesh.apply_translation(-mesh.bounds.mean(axis=0))
    for obj in (built, cached):
        assert _same_bits(obj.surface.vertices, mesh.vertices)
        assert _same_bits(obj.surface.faces, mesh.faces)
        assert _same_bits(obj.surface.hull_vertices, mesh.convex_hull.vertices)
    assert built.mesh_hash == cached.mesh_hash
    assert [p.pos for p in built.parts] == [p.pos for p in cached.parts]
