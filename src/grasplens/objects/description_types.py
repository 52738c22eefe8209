"""The values an object file reader returns: :class:`ObjectDescription` and :class:`FileInertial`.

What a URDF or MJCF object file says about its object — the mesh file and where it sits in the
object frame, the declared name, the mass properties the file states — as frozen values, shared by
:mod:`~grasplens.objects.urdf_reader` and :mod:`~grasplens.objects.mjcf_reader` and returned by
:func:`~grasplens.objects.description.read_description`. Not for reading files (see those modules)
nor for turning the stated mass into mass properties
(:func:`~grasplens.objects.description.description_mass`).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

__all__ = ["FileInertial", "ObjectDescription"]


@dataclass(frozen=True, eq=False)
class FileInertial:
    """Mass properties an object file states.

    mass : kg. com : (3,) float, metres, object frame.
    inertia : (3, 3) float, kg m^2, about ``com``, object-frame axes.
    element : where the file states them (for messages), e.g. ``"link 'base' <inertial>"``.
    """

    mass: float
    com: np.ndarray
    inertia: np.ndarray
    element: str


@dataclass(frozen=True, eq=False)
class ObjectDescription:
    """What an object file says about its object (see :func:`read_description`).

    path : the object file, absolute. format : ``"urdf"`` or ``"mjcf"``.
    declared_name : the URDF robot name or the MJCF model name; None when absent.
    mesh_path : the mesh file of the geometry, absolute.
    mesh_element : where the file names it, e.g. ``"link 'base' <visual>"``.
    transform : (4, 4) float, mesh file coordinates (metres) to the object frame: the scale,
        then the element's origin.
    inertial : the file's inertial, or None.
    geom_mass : kg, MJCF only: the mesh geom's mass when the body has no inertial.
    geom_density : kg/m^3, MJCF only: the mesh geom's density when the body has no inertial
        and the geom gives no mass.
    """

    path: Path
    format: str
    declared_name: str | None
    mesh_path: Path
    mesh_element: str
    transform: np.ndarray
    inertial: FileInertial | None = None
    geom_mass: float | None = None
    geom_density: float | None = None

    @property
    def states_mass(self) -> bool:
        """Whether the file gives the object's mass (an inertial, a geom mass or density)."""
        return any(v is not None for v in (self.inertial, self.geom_mass, self.geom_density))
