"""The planar built-ins: thin plates cut to the outlines of four shapes, as printed for a paper.

The "Soft-gripper visual metrics" paper grasps a right triangle, a star and two irregular
polygons printed flat; here they are outlines (``_OUTLINES``, metres) extruded to a
:data:`PLANAR_THICKNESS` plate lying in the xy plane. They collide through the outline's
convex pieces (:func:`convex_pieces`), each extruded into a convex mesh part, because no
MuJoCo primitive fits a triangle or a star point. Needs trimesh and shapely. Not for turning a
spec into an object (:func:`grasplens.objects.builtin.builtin_geometry`, which centres them).
"""

from __future__ import annotations

from types import MappingProxyType
from typing import TYPE_CHECKING

import numpy as np

from grasplens.errors import ConfigError
from grasplens.objects.model import CollisionPart

if TYPE_CHECKING:
    import trimesh
    from shapely.geometry import Polygon

__all__ = [
    "PLANAR_MASSES",
    "PLANAR_OBJECTS",
    "PLANAR_THICKNESS",
    "PLA_DENSITY",
    "convex_pieces",
    "planar_plate",
    "planar_polygon",
]


#: Thickness of the 3D-printed planar shapes, metres. Seed 000 gives neither the size, thickness
#: nor mass of its four printed shapes (III); 12 mm is a plate that three fingertips can meet.
PLANAR_THICKNESS = 0.012
#: Density of solid PLA, kg/m^3 (the usual printing filament; vendors' datasheets give 1.24
#: g/cm^3). A shape printed solid weighs this x volume: the heaviest the paper's shapes can be.
PLA_DENSITY = 1240.0
#: Mass of each planar shape at the default density of 500 kg/m^3 (``load_object``), kg: about a
#: 40 % effective fill of PLA, which is what an FDM print with a slicer's default 20 % infill
#: plus solid walls and skins comes to on a 12 mm plate (a reasoned estimate: the paper states
#: no infill). Solid PLA would weigh 2.48 x these; none of the two changes seed 000's finding in
#: simulation (see README, Limits).
PLANAR_MASSES = MappingProxyType(
    {"triangle": 0.0210, "star": 0.0265, "blob": 0.0357, "zigzag": 0.0330}
)


def _star_outline(points: int, outer: float, inner: float) -> list[tuple[float, float]]:
    angles = np.pi / 2 + np.pi * np.arange(2 * points) / points
    radii = np.where(np.arange(2 * points) % 2 == 0, outer, inner)
    return [
        (float(r * np.cos(a)), float(r * np.sin(a))) for r, a in zip(radii, angles, strict=True)
    ]


#: Outlines (x, y in metres, counter-clockwise) of the planar shapes. "blob" and "zigzag" are
#: chosen so three fingers meet them in very different polygons: a concave heptagon with one
#: deep bay, and a bent bar (boomerang) whose arms are narrower than its elbow.
_OUTLINES: dict[str, list[tuple[float, float]]] = {
    "triangle": [(0.0, 0.0), (0.10, 0.0), (0.0, 0.07)],
    "star": _star_outline(5, 0.06, 0.025),
    "blob": [
        (0.0, 0.0),
        (0.055, -0.01),
        (0.10, 0.02),
        (0.085, 0.065),
        (0.05, 0.035),  # the bay
        (0.03, 0.085),
        (-0.005, 0.055),
    ],
    "zigzag": [
        (0.0, 0.0),
        (0.10, 0.0),
        (0.10, 0.028),
        (0.038, 0.035),
        (0.045, 0.095),
        (0.015, 0.10),
        (-0.002, 0.03),
    ],
}


def planar_polygon(name: str) -> Polygon:
    """The outline of planar built-in ``name`` as a shapely Polygon (m, not yet centred)."""
    from shapely.geometry import Polygon

    if name not in _OUTLINES:
        raise ConfigError(f"{name!r} is not a planar shape; expected one of {', '.join(_OUTLINES)}")
    return Polygon(_OUTLINES[name])


def convex_pieces(polygon: Polygon) -> list[Polygon]:
    """Split a simple polygon into a few convex polygons (shapely Polygons covering it).

    A constrained Delaunay triangulation, then greedy merging of neighbours whose union stays
    convex (Hertel-Mehlhorn style): not minimal, but a handful of pieces for these outlines.
    """
    import shapely

    pieces = [t for t in shapely.constrained_delaunay_triangles(polygon).geoms if t.area > 0]
    merged = True
    while merged:
        merged = False
        for i in range(len(pieces)):
            for j in range(i + 1, len(pieces)):
                shared = pieces[i].intersection(pieces[j])
                if shared.length <= 1e-9:  # not neighbours across an edge
                    continue
                union = pieces[i].union(pieces[j])
                if union.geom_type == "Polygon" and union.convex_hull.area - union.area < 1e-12:
                    pieces[i] = shapely.simplify(union, 0.0)
                    del pieces[j]
                    merged = True
                    break
            if merged:
                break
    return pieces


def planar_plate(name: str) -> tuple[trimesh.Trimesh, list[CollisionPart]]:
    """Planar shape ``name`` as a plate from z = 0 to :data:`PLANAR_THICKNESS`: its extruded
    mesh and its collision parts, one convex mesh part per piece of :func:`convex_pieces`
    (metres, not yet centred)."""
    import trimesh

    polygon = planar_polygon(name)
    mesh = trimesh.creation.extrude_polygon(polygon, PLANAR_THICKNESS)
    parts = [_prism_part(p, PLANAR_THICKNESS) for p in convex_pieces(polygon)]
    return mesh, parts


def _prism_part(piece: Polygon, thickness: float) -> CollisionPart:
    """A convex polygon extruded from z = 0 to ``thickness`` as a convex mesh part."""
    xy = np.asarray(piece.exterior.coords)[:-1]
    import trimesh

    corners = np.concatenate([np.column_stack([xy, np.full(len(xy), z)]) for z in (0, thickness)])
    prism = trimesh.convex.convex_hull(corners)
    return CollisionPart("mesh", vertices=prism.vertices, faces=prism.faces)


#: Names of the planar shapes (thin plates; convex mesh collision parts).
PLANAR_OBJECTS: tuple[str, ...] = tuple(_OUTLINES)
