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
shapely. This module reads a spec and centres what it builds; the mug's geometry is made in
:mod:`grasplens.objects.mug` and the planar shapes' in :mod:`grasplens.objects.planar` (their
public names are imported here too). Not for loading files (see
:mod:`grasplens.objects.loading`).
"""

from __future__ import annotations

import re
from collections.abc import Callable
from dataclasses import dataclass
from types import MappingProxyType

import numpy as np

from grasplens.errors import ConfigError
from grasplens.objects.loading import MAX_EXTENT_M, MIN_EXTENT_M
from grasplens.objects.model import CollisionPart
from grasplens.objects.mug import MUG, MugSize, mug_arrays, mug_mesh, mug_parts
from grasplens.objects.planar import (
    PLA_DENSITY,
    PLANAR_MASSES,
    PLANAR_OBJECTS,
    PLANAR_THICKNESS,
    convex_pieces,
    planar_plate,
    planar_polygon,
)
from grasplens.objects.primitives import box_surface, cylinder_surface, icosphere_surface
from grasplens.objects.surface import SurfaceMesh, centre_on_bounds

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


@dataclass(frozen=True, eq=False)
class BuiltinGeometry:
    """A built-in's surface and collision parts, object frame, metres."""

    name: str
    spec: str
    surface: SurfaceMesh
    parts: tuple[CollisionPart, ...]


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


def _mug(spec: str, size: tuple[float, ...]) -> BuiltinGeometry:
    mug = mug_arrays(MUG)  # a new surface each time: its trimesh mesh is the caller's own
    surface = SurfaceMesh(mug["vertices"], mug["faces"], mug["hull"])
    return BuiltinGeometry("mug", spec, surface, _moved(mug_parts(MUG), mug["shift"]))


def _planar(name: str) -> Callable[[str, tuple[float, ...]], BuiltinGeometry]:
    def build(spec: str, size: tuple[float, ...]) -> BuiltinGeometry:
        mesh, parts = planar_plate(name)
        shift = centre_on_bounds(mesh)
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
