"""The objects a user names as seed 001's: ``--object NAME=SPEC`` and ``--mass NAME=KG`` parsed.

:func:`parse_object` and :func:`parse_mass` turn one option each into an :class:`ObjectSpec` or a
``(name, kg)`` pair, checking that the name is one of the paper's objects
(:data:`grasplens.analysis.paper_seed001.OBJECTS`) and the mass is a positive number, with
one-line :class:`~grasplens.errors.ConfigError` messages that name the option. Not for loading
the objects or checking the set as a whole (:func:`grasplens.reproduce.reproduce_seed001` does
both).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

from grasplens.analysis import paper_seed001 as paper
from grasplens.errors import ConfigError

__all__ = ["ObjectSpec", "parse_mass", "parse_object"]


@dataclass(frozen=True)
class ObjectSpec:
    """One object of the reproduction.

    name : the paper's name it stands for (``corny``, ``cup`` or ``tomato``).
    spec : a built-in (``mug``, ``box:0.07x0.19x0.28``) or a mesh path (made absolute).
    mass : kg; None: the density guess of :func:`grasplens.objects.load_object`.
    """

    name: str
    spec: str
    mass: float | None = None


def parse_object(text: str) -> ObjectSpec:
    """``NAME=SPEC`` of ``--object`` as an :class:`ObjectSpec` (a mesh path made absolute).

    Raises
    ------
    ConfigError
        No ``=``, an empty side, or a name that is not one of the paper's objects.
    """
    name, sep, spec = text.partition("=")
    name, spec = name.strip(), spec.strip()
    choices = ", ".join(paper.OBJECTS)
    if not sep or not name or not spec:
        raise ConfigError(
            f"--object {text!r}; expected NAME=SPEC with NAME one of {choices}, e.g. cup=mug or "
            "tomato=path/to/can.obj"
        )
    if name not in paper.OBJECTS:
        raise ConfigError(
            f"--object {text!r}: {name!r} is not an object of the paper's experiment; "
            f"expected one of {choices}"
        )
    path = Path(spec).expanduser()
    if path.suffix and path.exists():
        spec = str(path.resolve())
    return ObjectSpec(name, spec)


def parse_mass(text: str) -> tuple[str, float]:
    """``NAME=KG`` of ``--mass``.

    Raises
    ------
    ConfigError
        Not of that form, or the mass is not a positive number.
    """
    name, sep, value = text.partition("=")
    name = name.strip()
    try:
        kg = float(value)
    except ValueError:
        kg = math.nan
    if not sep or not name or not (math.isfinite(kg) and kg > 0):
        raise ConfigError(
            f"--mass {text!r}; expected NAME=KG with a positive mass in kg, e.g. corny=0.411"
        )
    return name, kg
