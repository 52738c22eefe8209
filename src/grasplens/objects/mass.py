"""Mass, centre of mass and inertia of a closed mesh of uniform density.

The mass is either given (kg) or density x volume; the centre of mass and the inertia tensor come
from the mesh, scaled to that mass: the surface integrals of ``trimesh.triangles.mass_properties``
(Eberly, "Polyhedral mass properties"), computed here in numpy with trimesh's operations, so the
values are trimesh's, bit for bit, and a built-in needs no trimesh. Not for meshes that are not
closed (see :mod:`grasplens.objects.loading`, which refuses them) nor for non-uniform density.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from grasplens.errors import ConfigError, MeshError

if TYPE_CHECKING:
    import trimesh

    from grasplens.objects.surface import SurfaceMesh

__all__ = [
    "DEFAULT_DENSITY",
    "DENSITY_RANGE",
    "MASS_RANGE",
    "MassProperties",
    "check_density",
    "check_mass",
    "mass_properties",
]

#: Default density, kg/m^3: between cardboard-and-air packaging and solid wood or plastic.
DEFAULT_DENSITY = 500.0
#: kg/m^3: the densities an object may have, from the lightest solids (silica aerogels, about
#: 1 kg/m^3) to osmium, the densest element (22,590 kg/m^3). A value outside is a slip of units
#: (g/cm^3 for kg/m^3) or of a digit; far below, MuJoCo refuses the inertia it gives.
DENSITY_RANGE: tuple[float, float] = (1.0, 22_600.0)
#: kg: the masses an object may have, 1 mg (a grain of sand) to 10 t (more than any gripper
#: lifts; a 2 m mesh of density 500 kg/m^3 is 4 t). Below it MuJoCo's inertia checks fail.
MASS_RANGE: tuple[float, float] = (1e-6, 1e4)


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


def _check_positive(name: str, value: object, unit: str) -> float:
    try:
        number = float(value)  # type: ignore[arg-type]  # refused below if it is no number
    except (TypeError, ValueError) as exc:
        raise ConfigError(f"{name} {value!r} is not a number; expected a positive {unit}") from exc
    if not np.isfinite(number) or number <= 0.0:
        raise ConfigError(f"{name} {value!r} is invalid; expected a finite value > 0 {unit}")
    return number


def check_density(value: object) -> float:
    """``value`` as a float if it is a density within :data:`DENSITY_RANGE`; ConfigError
    naming the value and the range otherwise."""
    low, high = DENSITY_RANGE
    number = _check_positive("density", value, "kg/m^3")
    if not low <= number <= high:
        raise ConfigError(
            f"density {value!r} kg/m^3 is outside {low:g} .. {high:,.0f} kg/m^3; expected a "
            "density between the lightest solids (aerogels, about 1 kg/m^3) and osmium, the "
            "densest element (22,590 kg/m^3)"
        )
    return number


def check_mass(value: object, what: str = "mass") -> float:
    """``value`` as a float if it is a mass (kg) within :data:`MASS_RANGE`; ConfigError naming
    ``what``, the value and the range otherwise."""
    low, high = MASS_RANGE
    number = _check_positive(what, value, "kg")
    if not low <= number <= high:
        raise ConfigError(
            f"{what} {value!r} kg is outside {low:g} .. {high:,.0f} kg; expected an object "
            "mass from 1 mg to 10 t"
        )
    return number


_DIVISORS = np.array([6, 24, 24, 24, 60, 60, 60, 120, 120, 120], dtype=np.float64)


def unit_density_properties(triangles: np.ndarray) -> tuple[float, np.ndarray, np.ndarray]:
    """Volume (m^3), centre of mass (3,) and inertia (3, 3) about it (kg m^2 at 1 kg/m^3) of
    the solid closed by ``triangles`` (m, 3, 3) float, metres, outward wound.

    The steps, and so the rounding, of ``trimesh.triangles.mass_properties(triangles,
    density=1.0)``: the triangles are moved by the centre of a sample of them first (no
    cancellation far from the origin), then the ten surface integrals are summed.
    """
    triangles = np.asarray(triangles, dtype=np.float64)
    sample = triangles[:: len(triangles) // 10 + 1].reshape((-1, 3))
    offset = (sample.min(axis=0) + sample.max(axis=0)) / 2.0
    t = triangles - offset
    vectors = t[:, 1:, :] - t[:, :2, :]
    crosses = np.cross(vectors[:, 0], vectors[:, 1])
    f1 = t[:, 0, :] + t[:, 1, :] + t[:, 2, :]
    squares = t[:, 0, :] ** 2 + t[:, 1, :] ** 2
    f2 = squares + t[:, 0, :] * t[:, 1, :] + t[:, 2, :] * f1
    f3 = (t[:, 0, :] + t[:, 1, :]) * squares + t[:, 2, :] * f2
    g0 = f2 + (t[:, 0, :] + f1) * t[:, 0, :]
    g1 = f2 + (t[:, 1, :] + f1) * t[:, 1, :]
    g2 = f2 + (t[:, 2, :] + f1) * t[:, 2, :]
    integral = np.zeros((10, len(f1)))
    integral[0] = crosses[:, 0] * f1[:, 0]
    integral[1:4] = (crosses * f2).T
    integral[4:7] = (crosses * f3).T
    for i in range(3):
        j = np.mod(i + 1, 3)
        integral[i + 7] = crosses[:, i] * (
            (t[:, 0, j] * g0[:, i]) + (t[:, 1, j] * g1[:, i]) + (t[:, 2, j] * g2[:, i])
        )
    integrated = integral.sum(axis=1) / _DIVISORS
    volume = integrated[0]
    com = integrated[1:4] / volume
    inertia = np.zeros((3, 3))
    inertia[0, 0] = integrated[5] + integrated[6] - (volume * (com[[1, 2]] ** 2).sum())
    inertia[1, 1] = integrated[4] + integrated[6] - (volume * (com[[0, 2]] ** 2).sum())
    inertia[2, 2] = integrated[4] + integrated[5] - (volume * (com[[0, 1]] ** 2).sum())
    inertia[0, 1] = -(integrated[7] - (volume * np.prod(com[[0, 1]])))
    inertia[1, 2] = -(integrated[8] - (volume * np.prod(com[[1, 2]])))
    inertia[0, 2] = -(integrated[9] - (volume * np.prod(com[[0, 2]])))
    inertia[2, 0] = inertia[0, 2]
    inertia[2, 1] = inertia[1, 2]
    inertia[1, 0] = inertia[0, 1]
    return float(volume), com + offset, inertia


def mass_properties(
    mesh: SurfaceMesh | trimesh.Trimesh,
    *,
    mass: float | None = None,
    density: float = DEFAULT_DENSITY,
) -> MassProperties:
    """Mass properties of ``mesh`` as a uniform solid.

    Parameters
    ----------
    mesh : closed, outward-wound mesh, metres (its ``triangles``, (m, 3, 3)).
    mass : kg, > 0. When given it wins over ``density``.
    density : kg/m^3, > 0, used when ``mass`` is None.

    Raises
    ------
    ConfigError
        ``mass`` or ``density`` is not a finite positive number, or outside
        :data:`MASS_RANGE` or :data:`DENSITY_RANGE`; the mass density x volume gives is
        outside :data:`MASS_RANGE`.
    MeshError
        The mesh encloses no positive volume.
    """
    if mass is not None:
        mass = check_mass(mass)
    density = check_density(density)
    volume, com, inertia = 0.0, np.zeros(3), np.zeros((3, 3))
    if len(mesh.triangles):
        with np.errstate(divide="ignore", invalid="ignore"):  # flat: volume 0, refused below
            volume, com, inertia = unit_density_properties(mesh.triangles)
    if not np.isfinite(volume) or volume <= 0.0:
        raise MeshError(f"mesh volume {volume:.3g} m^3 is not positive; cannot derive a mass")
    total = mass if mass is not None else density * volume
    if mass is None:
        check_mass(total, f"mass density {density:g} kg/m^3 x volume {volume:.4g} m^3 =")
    # Unit density gives inertia per kg/m^3; scaling by the actual density keeps the COM.
    scale = total / volume
    return MassProperties(
        mass=float(total),
        volume=volume,
        com=com,
        inertia=inertia * scale,
    )
