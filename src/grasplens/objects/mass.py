"""Mass, centre of mass and inertia of a closed mesh of uniform density.

The mass is either given (kg) or density x volume; the centre of mass and the inertia tensor come
from the mesh, scaled to that mass. Not for meshes that are not closed (see
:mod:`grasplens.objects.loading`, which refuses them) nor for non-uniform density.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import trimesh

from grasplens.errors import ConfigError, MeshError

__all__ = ["DEFAULT_DENSITY", "MassProperties", "mass_properties"]

#: Default density, kg/m^3: between cardboard-and-air packaging and solid wood or plastic.
DEFAULT_DENSITY = 500.0


@dataclass(frozen=True, eq=False)
class MassProperties:
    """Rigid-body properties of a uniform solid.

    mass : kg. volume : m^3. com : (3,) float, metres, mesh frame.
    inertia : (3, 3) float, kg m^2, about ``com``, mesh-frame axes.
    """

    mass: float
    volume: float
    com: np.ndarray
    inertia: np.ndarray


def _check_positive(name: str, value: float, unit: str) -> float:
    try:
        number = float(value)
    except (TypeError, ValueError) as exc:
        raise ConfigError(f"{name} {value!r} is not a number; expected a positive {unit}") from exc
    if not np.isfinite(number) or number <= 0.0:
        raise ConfigError(f"{name} {value!r} is invalid; expected a finite value > 0 {unit}")
    return number


def mass_properties(
    mesh: trimesh.Trimesh, *, mass: float | None = None, density: float = DEFAULT_DENSITY
) -> MassProperties:
    """Mass properties of ``mesh`` as a uniform solid.

    Parameters
    ----------
    mesh : closed, outward-wound mesh, metres.
    mass : kg, > 0. When given it wins over ``density``.
    density : kg/m^3, > 0, used when ``mass`` is None.

    Raises
    ------
    ConfigError
        ``mass`` or ``density`` is not a finite positive number.
    MeshError
        The mesh encloses no positive volume.
    """
    if mass is not None:
        mass = _check_positive("mass", mass, "kg")
    density = _check_positive("density", density, "kg/m^3")
    unit = trimesh.triangles.mass_properties(mesh.triangles, density=1.0)
    volume = float(unit.volume)
    if not np.isfinite(volume) or volume <= 0.0:
        raise MeshError(f"mesh volume {volume:.3g} m^3 is not positive; cannot derive a mass")
    total = mass if mass is not None else density * volume
    # Unit density gives inertia per kg/m^3; scaling by the actual density keeps the COM.
    scale = total / volume
    return MassProperties(
        mass=float(total),
        volume=volume,
        com=np.asarray(unit.center_mass, dtype=float),
        inertia=np.asarray(unit.inertia, dtype=float) * scale,
    )
