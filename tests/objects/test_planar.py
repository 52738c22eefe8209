"""The planar shapes of seed 000: closed thin plates lying flat, convex parts covering them."""

from __future__ import annotations

import numpy as np
import pytest
import trimesh
from numpy.testing import assert_allclose
from shapely.geometry import Polygon
from shapely.ops import unary_union

from grasplens.errors import ConfigError
from grasplens.objects import BUILTIN_DESCRIPTIONS, describe, load_object, stable_poses
from grasplens.objects.builtin import (
    PLANAR_OBJECTS,
    PLANAR_THICKNESS,
    convex_pieces,
    planar_polygon,
)

#: Expected (x, y) extents, metres, with the tolerance they are designed to.
EXTENTS = {
    "triangle": (0.10, 0.07),
    "star": (0.114, 0.109),
    "blob": (0.105, 0.095),
    "zigzag": (0.102, 0.10),
}


@pytest.fixture(scope="module", params=PLANAR_OBJECTS)
def plate(request):
    return load_object(request.param)


def test_plates_are_closed_thin_solids_centred_on_their_bounding_box(plate):
    assert plate.mesh.is_watertight and plate.volume > 0
    assert_allclose(plate.mesh.bounds.mean(axis=0), 0.0, atol=1e-9)
    assert_allclose(plate.extents[:2], EXTENTS[plate.name], atol=2e-3)
    assert_allclose(plate.extents[2], PLANAR_THICKNESS)
    assert BUILTIN_DESCRIPTIONS[plate.name]
    assert describe(plate)["n_convex_parts"] == len(plate.parts)


def test_plates_rest_flat_first(plate):
    pose = stable_poses(plate)[0]
    assert_allclose(np.abs(pose.transform.rotation[:, 2]), [0, 0, 1], atol=1e-9)
    lowest = plate.mesh.vertices @ pose.transform.rotation.T + pose.transform.translation
    assert_allclose([lowest[:, 2].min(), lowest[:, 2].max()], [0.0, PLANAR_THICKNESS], atol=1e-9)


def test_collision_parts_are_convex_and_fill_the_plate(plate):
    assert all(p.kind == "mesh" for p in plate.parts)
    footprints = []
    for part in plate.parts:
        piece = trimesh.Trimesh(part.vertices, part.faces)
        assert piece.is_convex and piece.is_watertight
        assert_allclose(piece.extents[2], PLANAR_THICKNESS, atol=1e-9)
        xy = piece.vertices[:, :2] + np.array(part.pos)[:2]
        footprints.append(Polygon(xy).convex_hull)
    union = unary_union(footprints)
    outline = Polygon(plate.mesh.vertices[:, :2]).convex_hull  # only for its scale
    plate_area = plate.volume / PLANAR_THICKNESS
    assert_allclose(union.area, plate_area, rtol=1e-6)  # covered, and not beyond
    assert sum(f.area for f in footprints) == pytest.approx(plate_area, rel=1e-6)  # no overlap
    assert union.area <= outline.area + 1e-12


def test_convex_pieces_of_a_concave_polygon_are_few_and_exact():
    star = planar_polygon("star")
    pieces = convex_pieces(star)
    assert 2 <= len(pieces) <= 6
    assert all(p.convex_hull.area == pytest.approx(p.area, rel=1e-9) for p in pieces)
    assert unary_union(pieces).symmetric_difference(star).area < 1e-12


def test_unknown_planar_shape_lists_the_choices():
    with pytest.raises(ConfigError, match="expected one of triangle, star, blob, zigzag"):
        planar_polygon("square")


def test_planar_shapes_take_no_size():
    with pytest.raises(ConfigError, match="takes no size"):
        load_object("star:0.1")
