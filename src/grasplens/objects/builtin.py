"""Built-in objects generated in code: box, cylinder, sphere, a mug and thin planar shapes.

Each solid built-in (``BUILTIN_OBJECTS``) is a watertight mesh plus collision geometry made of
MuJoCo primitives (boxes, cylinders, spheres, capsules), which collide much faster than convex
meshes. The planar shapes of seed 000 (``PLANAR_OBJECTS``: a right triangle, a star and two
irregular polygons) are polygons extruded to a 12 mm plate lying in the xy plane; they collide
through the polygon's convex pieces, each extruded into a convex mesh part, because no
primitive fits a triangle or a star point. Specs are a name
(``"mug"``) or a name with sizes in metres (``"box:0.12x0.12x0.12"`` full extents,
``"cylinder:0.03x0.10"`` radius x height, ``"sphere:0.035"`` radius). The origin of every
built-in is the centre of its axis-aligned bounding box (for the box, cylinder and sphere this
is also the centre of mass); cylinders and the mug stand along +z, the mug's handle points +x.
The box, cylinder and sphere are built in numpy (:mod:`grasplens.objects.primitives`: trimesh's
meshes, bit for bit) and the mug is read from the objects' cache once trimesh has built it on
this machine, so a run on them does not import trimesh; the planar shapes need trimesh and
shapely. Not for loading files (see :mod:`grasplens.objects.loading`).
"""

from __future__ import annotations

import dataclasses
import functools
import io
import re
from collections.abc import Callable
from dataclasses import dataclass
from types import MappingProxyType
from typing import TYPE_CHECKING

import numpy as np

from grasplens.errors import ConfigError, MeshError
from grasplens.geometry.se3 import matrix_to_quat
from grasplens.objects.cache import cache_file, write_cache
from grasplens.objects.loading import MAX_EXTENT_M, MIN_EXTENT_M
from grasplens.objects.model import CollisionPart
from grasplens.objects.primitives import box_surface, cylinder_surface, icosphere_surface
from grasplens.objects.surface import SurfaceMesh

if TYPE_CHECKING:
    import trimesh
    from shapely.geometry import Polygon

__all__ = [
    "BUILTIN_DESCRIPTIONS",
    "BUILTIN_OBJECTS",
    "BuiltinGeometry",
    "MUG",
    "PLANAR_OBJECTS",
    "PLANAR_MASSES",
    "PLANAR_THICKNESS",
    "PLA_DENSITY",
    "convex_pieces",
    "planar_polygon",
    "MugSize",
    "builtin_geometry",
    "is_builtin_spec",
    "mug_mesh",
    "mug_parts",
]

#: Default full extents of the box, metres: 5 cm across its thinnest side fits a 6.8 cm jaw.
BOX_EXTENTS = (0.05, 0.15, 0.20)
#: Default cylinder (a soup can): radius, height in metres.
CYLINDER_SIZE = (0.03, 0.12)  # fits the 6.8 cm parallel jaw with 8 mm to spare
#: Default sphere (a tomato): radius in metres.
SPHERE_RADIUS = 0.03  # a small tomato; graspable by the 6.8 cm jaw


@dataclass(frozen=True)
class MugSize:
    """Dimensions of the built-in mug, metres.

    The handle is a half torus in the xz plane on the +x side: ``handle_radius`` is the radius
    of its centre line, ``handle_tube`` the radius of its cross-section.
    """

    radius: float = 0.04
    height: float = 0.095
    wall: float = 0.005
    bottom: float = 0.006
    handle_radius: float = 0.028
    handle_tube: float = 0.006


MUG = MugSize()


@dataclass(frozen=True, eq=False)
class BuiltinGeometry:
    """A built-in's surface and collision parts, object frame, metres."""

    name: str
    spec: str
    surface: SurfaceMesh
    parts: tuple[CollisionPart, ...]


def _quat_z_to(direction: np.ndarray) -> tuple[float, float, float, float]:
    """wxyz quaternion rotating +z onto ``direction`` (3,)."""
    z = np.asarray(direction, float) / np.linalg.norm(direction)
    helper = np.array([1.0, 0.0, 0.0]) if abs(z[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    x = np.cross(helper, z)
    x /= np.linalg.norm(x)
    rot = np.column_stack([x, np.cross(z, x), z])
    w, qx, qy, qz = (float(v) for v in matrix_to_quat(rot))
    return w, qx, qy, qz


def _centring(mesh: trimesh.Trimesh) -> np.ndarray:
    """(3,) float: the shift that moves the mesh's bounding-box centre to the origin; the mesh
    is moved by it."""
    shift = -mesh.bounds.mean(axis=0)
    mesh.apply_translation(shift)
    return np.asarray(shift, dtype=float)


def _moved(parts: list[CollisionPart], shift: np.ndarray) -> tuple[CollisionPart, ...]:
    return tuple(
        CollisionPart(p.kind, p.size, tuple(np.add(p.pos, shift)), p.quat, p.vertices, p.faces)
        for p in parts
    )


def _primitive(name: str, spec: str, surface: SurfaceMesh, part: CollisionPart) -> BuiltinGeometry:
    """A primitive, centred as the other built-ins are. Its mesh is built symmetric about the
    origin, so the centring shift is (-)0 and trimesh would not move the mesh (it skips
    translations under 1e-8 m); the part is moved by the shift all the same, as before."""
    if not len(surface.faces):
        raise ConfigError(
            f"object spec {spec!r} is too small to mesh (faces under 1e-8 m^2); expected sizes "
            "of a millimetre or more"
        )
    shift = -surface.bounds.mean(axis=0)
    assert np.abs(shift).max() < 1e-8, f"primitive {spec!r} is not built centred: {shift}"
    return BuiltinGeometry(name, spec, surface, _moved([part], shift))


def _box(spec: str, extents: tuple[float, ...]) -> BuiltinGeometry:
    part = CollisionPart("box", tuple(e / 2 for e in extents))
    return _primitive("box", spec, box_surface(extents), part)


def _cylinder(spec: str, size: tuple[float, ...]) -> BuiltinGeometry:
    radius, height = size
    part = CollisionPart("cylinder", (radius, height / 2))
    return _primitive("cylinder", spec, cylinder_surface(radius, height, sections=64), part)


def _sphere(spec: str, size: tuple[float, ...]) -> BuiltinGeometry:
    (radius,) = size
    part = CollisionPart("sphere", (radius,))
    return _primitive("sphere", spec, icosphere_surface(subdivisions=3, radius=radius), part)


def mug_mesh(size: MugSize = MUG) -> trimesh.Trimesh:
    """Watertight mug mesh (cup axis = z through the origin, z from -height/2 to +height/2)."""
    return _mug_mesh(size).copy()  # a copy: the caller may change it


@functools.lru_cache(maxsize=4)
def _mug_mesh(size: MugSize) -> trimesh.Trimesh:
    """The mug's mesh, built once per process (two booleans: about 10 ms, every run)."""
    import trimesh

    outer = trimesh.creation.cylinder(radius=size.radius, height=size.height, sections=64)
    cavity_height = size.height - size.bottom + 0.01  # pokes out of the rim: clean boolean
    cavity = trimesh.creation.cylinder(
        radius=size.radius - size.wall, height=cavity_height, sections=64
    )
    cavity.apply_translation((0.0, 0.0, -size.height / 2 + size.bottom + cavity_height / 2))
    handle = trimesh.creation.torus(
        size.handle_radius, size.handle_tube, major_sections=48, minor_sections=16
    )
    handle.apply_transform(trimesh.transformations.rotation_matrix(np.pi / 2, (1, 0, 0)))
    handle.apply_translation((size.radius, 0.0, 0.0))
    try:
        body = trimesh.boolean.union([outer, handle], engine="manifold")
        mesh = trimesh.boolean.difference([body, cavity], engine="manifold")
    except Exception as exc:  # manifold3d missing or failing: say which
        raise MeshError(
            f"cannot build a mug of {size} with manifold3d: {exc}; expected positive sizes "
            "with wall < radius"
        ) from exc
    return mesh


def mug_parts(size: MugSize = MUG, *, n_wall: int = 18, n_handle: int = 5) -> list[CollisionPart]:
    """Primitives approximating :func:`mug_mesh`: wall boxes, a bottom cylinder, handle capsules."""
    parts = []
    wall_height = size.height - size.bottom
    mid_radius = size.radius - size.wall / 2
    # Slightly wider than the polygon side so neighbouring boxes overlap and leave no gap.
    half_chord = mid_radius * np.tan(np.pi / n_wall) * 1.05
    z_wall = -size.height / 2 + size.bottom + wall_height / 2
    for angle in 2 * np.pi * np.arange(n_wall) / n_wall:
        half = np.array([np.cos(angle / 2), 0.0, 0.0, np.sin(angle / 2)])
        parts.append(
            CollisionPart(
                "box",
                (size.wall / 2, half_chord, wall_height / 2),
                (mid_radius * np.cos(angle), mid_radius * np.sin(angle), z_wall),
                tuple(half),
            )
        )
    parts.append(
        CollisionPart(
            "cylinder",
            (size.radius, size.bottom / 2),
            (0.0, 0.0, -size.height / 2 + size.bottom / 2),
        )
    )
    # The handle's outer half-circle, from the bottom joint (-90 deg) to the top one (+90 deg).
    angles = np.linspace(-np.pi / 2, np.pi / 2, n_handle + 1)
    points = np.stack(
        [
            size.radius + size.handle_radius * np.cos(angles),
            np.zeros_like(angles),
            size.handle_radius * np.sin(angles),
        ],
        axis=1,
    )
    for a, b in zip(points[:-1], points[1:], strict=True):
        parts.append(
            CollisionPart(
                "capsule",
                (size.handle_tube, float(np.linalg.norm(b - a)) / 2),
                tuple((a + b) / 2),
                _quat_z_to(b - a),
            )
        )
    return parts


# Bumped when what the mug's cache file holds, or how it is made, changes.
_MUG_CACHE_FORMAT = 1


def _mug_cache_key(size: MugSize) -> dict[str, object]:
    from importlib.metadata import version

    # The libraries that build it: another version may mesh it differently.
    libraries = {name: version(name) for name in ("trimesh", "manifold3d")}
    return {"format": _MUG_CACHE_FORMAT, "size": dataclasses.asdict(size), **libraries}


@functools.lru_cache(maxsize=4)
def _mug_arrays(size: MugSize) -> dict[str, np.ndarray]:
    """The centred mug's vertices, faces and hull vertices, and the shift that centred it:
    from the objects' cache, else built by trimesh and stored there (np.savez keeps every bit).
    """
    file = cache_file("mug", _mug_cache_key(size), ".npz")
    names = ("vertices", "faces", "hull", "shift")
    try:
        with np.load(file) as stored:
            return {name: stored[name] for name in names}
    except (OSError, ValueError, KeyError):  # missing or damaged: build it again
        pass
    mesh = mug_mesh(size)
    shift = _centring(mesh)
    surface = SurfaceMesh.of(mesh)
    arrays = {"vertices": surface.vertices, "faces": surface.faces,
              "hull": surface.hull_vertices, "shift": shift}  # fmt: skip
    buffer = io.BytesIO()
    np.savez(buffer, vertices=arrays["vertices"], faces=arrays["faces"], hull=arrays["hull"],
             shift=shift)  # fmt: skip
    try:
        write_cache(file, lambda handle: handle.write(buffer.getvalue()))
    except OSError:  # a read-only cache folder only costs the next run the booleans
        pass
    return arrays


def _mug(spec: str, size: tuple[float, ...]) -> BuiltinGeometry:
    mug = _mug_arrays(MUG)  # a new surface each time: its trimesh mesh is the caller's own
    surface = SurfaceMesh(mug["vertices"], mug["faces"], mug["hull"])
    return BuiltinGeometry("mug", spec, surface, _moved(mug_parts(MUG), mug["shift"]))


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


def _prism_part(piece: Polygon, thickness: float) -> CollisionPart:
    """A convex polygon extruded from z = 0 to ``thickness`` as a convex mesh part."""
    xy = np.asarray(piece.exterior.coords)[:-1]
    import trimesh

    corners = np.concatenate([np.column_stack([xy, np.full(len(xy), z)]) for z in (0, thickness)])
    prism = trimesh.convex.convex_hull(corners)
    return CollisionPart("mesh", vertices=prism.vertices, faces=prism.faces)


def _planar(name: str) -> Callable[[str, tuple[float, ...]], BuiltinGeometry]:
    def build(spec: str, size: tuple[float, ...]) -> BuiltinGeometry:
        import trimesh

        polygon = planar_polygon(name)
        mesh = trimesh.creation.extrude_polygon(polygon, PLANAR_THICKNESS)
        parts = [_prism_part(p, PLANAR_THICKNESS) for p in convex_pieces(polygon)]
        shift = _centring(mesh)
        return BuiltinGeometry(name, spec, SurfaceMesh.of(mesh), _moved(parts, shift))

    return build


@dataclass(frozen=True)
class _Builder:
    build: Callable[[str, tuple[float, ...]], BuiltinGeometry]
    default: tuple[float, ...]
    syntax: str  # the size part of the spec, e.g. "<x>x<y>x<z>"
    description: str


_BUILDERS: dict[str, _Builder] = {
    "box": _Builder(
        _box, BOX_EXTENTS, "<x>x<y>x<z> (full extents, m)", "cereal-box-like box 5 x 15 x 20 cm"
    ),
    "cylinder": _Builder(
        _cylinder, CYLINDER_SIZE, "<radius>x<height> (m)", "can, radius 3 cm, height 12 cm"
    ),
    "sphere": _Builder(_sphere, (SPHERE_RADIUS,), "<radius> (m)", "tomato, radius 3 cm"),
    "mug": _Builder(
        _mug, (), "", "mug, radius 4 cm, height 9.5 cm, 5 mm wall, handle on +x (no size syntax)"
    ),
    "triangle": _Builder(
        _planar("triangle"),
        (),
        "",
        'flat right triangle, legs 10 x 7 cm, 12 mm thick, 21 g (the paper "Soft-gripper '
        'visual metrics")',
    ),
    "star": _Builder(
        _planar("star"),
        (),
        "",
        'flat five-pointed star, 12 cm across, 12 mm thick, 26.5 g (the paper "Soft-gripper '
        'visual metrics")',
    ),
    "blob": _Builder(
        _planar("blob"), (), "", "flat concave heptagon with a deep bay, ~10 cm, 12 mm thick, 36 g"
    ),
    "zigzag": _Builder(
        _planar("zigzag"), (), "", "flat bent bar (boomerang), ~10 x 10 cm, 12 mm thick, 33 g"
    ),
}

#: Names of the planar shapes of seed 000 (thin plates; convex mesh collision parts).
PLANAR_OBJECTS: tuple[str, ...] = tuple(_OUTLINES)
#: Names of the solid built-ins, which collide through primitives only.
BUILTIN_OBJECTS: tuple[str, ...] = tuple(k for k in _BUILDERS if k not in PLANAR_OBJECTS)
#: One-line description of every built-in, solid or planar (for ``grasplens objects list``).
BUILTIN_DESCRIPTIONS = MappingProxyType({k: b.description for k, b in _BUILDERS.items()})

_NUMBER = r"[0-9]*\.?[0-9]+(?:[eE][-+]?[0-9]+)?"


def is_builtin_spec(spec: str) -> bool:
    """Whether ``spec`` names a built-in (``"box"``, ``"box:..."``), valid or not."""
    return str(spec).split(":", 1)[0].strip().lower() in _BUILDERS


def _format(values: tuple[float, ...]) -> str:
    return "x".join(f"{v:g}" for v in values)


def builtin_geometry(spec: str) -> BuiltinGeometry:
    """Mesh and primitive parts of a built-in.

    Parameters
    ----------
    spec : ``"box"``, ``"cylinder"``, ``"sphere"``, ``"mug"``, a planar shape (``"triangle"``,
        ``"star"``, ``"blob"``, ``"zigzag"``) or, except for the mug and the planar shapes, a
        name with sizes in metres: ``"box:<x>x<y>x<z>"`` full extents,
        ``"cylinder:<radius>x<height>"``, ``"sphere:<radius>"``.

    Raises
    ------
    ConfigError
        Unknown name or a size that does not match the expected form or is not positive.
    """
    name, _, sizes = str(spec).strip().partition(":")
    key = name.strip().lower()
    if key not in _BUILDERS:
        raise ConfigError(
            f"object {spec!r} is not a built-in; expected one of {', '.join(_BUILDERS)}"
        )
    builder = _BUILDERS[key]
    if not sizes:
        values = builder.default
    else:
        n = len(builder.default)
        pattern = rf"\s*{_NUMBER}" + rf"\s*x\s*{_NUMBER}" * (n - 1) + r"\s*"
        if n == 0 or not re.fullmatch(pattern, sizes):
            expected = f"'{key}:{builder.syntax}'" if n else f"'{key}' (it takes no size)"
            example = f", e.g. '{key}:{_format(builder.default)}'" if n else ""
            raise ConfigError(f"object spec {spec!r} is not valid; expected {expected}{example}")
        values = tuple(float(v) for v in re.split(r"\s*x\s*", sizes.strip()))
        if not all(np.isfinite(v) and v > 0 for v in values):
            raise ConfigError(
                f"object spec {spec!r} has a size that is not positive; "
                f"expected '{key}:{builder.syntax}' with sizes > 0"
            )
        _check_sizes(spec, key, builder, values)
    canonical = f"{key}:{_format(values)}" if values else key
    geometry = builder.build(canonical, values)
    extent = float(np.max(np.ptp(np.asarray(geometry.surface.vertices), axis=0)))
    if extent > MAX_EXTENT_M:
        raise ConfigError(
            f"object spec {spec!r} is {extent:.4g} m across; expected at most "
            f"{MAX_EXTENT_M:g} m, as for mesh files ('{key}:{builder.syntax}')"
        )
    return geometry


#: m: the smallest size a built-in takes (half the smallest extent of a mesh file, so that a
#: radius of 0.5 mm is a 1 mm sphere).
MIN_BUILTIN_SIZE = MIN_EXTENT_M / 2


def _check_sizes(spec: str, key: str, builder: _Builder, values: tuple[float, ...]) -> None:
    """Refuse sizes outside MIN_BUILTIN_SIZE .. MAX_EXTENT_M (before anything is built: a
    size of 1e300 m overflows the mesh's arithmetic)."""
    for value in values:
        if not MIN_BUILTIN_SIZE <= value <= MAX_EXTENT_M:
            raise ConfigError(
                f"object spec {spec!r} has size {value:g} m; expected '{key}:{builder.syntax}' "
                f"with sizes from {MIN_BUILTIN_SIZE:g} to {MAX_EXTENT_M:g} m"
            )
