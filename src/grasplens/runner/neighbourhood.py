"""Neighbourhood runs: which hypotheses a run perturbs, how many times and how much.

A :class:`Neighbourhood` is a value of a :class:`~grasplens.runner.config.RunConfig`
(``RunConfig.with_neighbourhood``): the run simulates perturbed neighbours of its parent
hypotheses instead of its own ids. Not for drawing the neighbours
(:class:`grasplens.sim.sampler.NeighbourhoodSampler`) nor for the robustness they measure
(``grasplens robustness``).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from grasplens._numbers import is_finite_number
from grasplens.errors import ConfigError
from grasplens.sim.sampler import NeighbourhoodSampler

__all__ = ["MAX_NEIGHBOURS", "MAX_ROTATION", "MAX_TRANSLATION", "Neighbourhood"]

#: The most neighbours per parent of a neighbourhood run, and the largest noise of a neighbour's
#: pose (standard deviation per axis): 10 cm and pi rad, beyond which a "neighbour" is another
#: grasp altogether.
MAX_NEIGHBOURS = 10_000
MAX_TRANSLATION = 0.1  # m
MAX_ROTATION = float(np.pi)  # rad


@dataclass(frozen=True)
class Neighbourhood:
    """Which hypotheses to perturb, how many times and how much (SI units: m, rad).

    See :class:`grasplens.sim.sampler.NeighbourhoodSampler`.
    """

    parents: tuple[int, ...]
    k: int = 10
    translation: float = 0.005
    rotation: float = 0.05

    def __post_init__(self) -> None:
        if not self.parents:
            raise ConfigError("a neighbourhood run needs at least one parent hypothesis id")
        if any(int(p) != p or p < 0 for p in self.parents):
            raise ConfigError(f"parent ids {list(self.parents)}; expected non-negative integers")
        if len(set(self.parents)) != len(self.parents):
            raise ConfigError(f"parent ids {list(self.parents)} repeat an id; give each once")
        if int(self.k) != self.k or not 1 <= self.k <= MAX_NEIGHBOURS:
            raise ConfigError(
                f"k={self.k!r} neighbours; expected an integer from 1 to {MAX_NEIGHBOURS:,}"
            )
        for name, high, unit in (("translation", MAX_TRANSLATION, "m"),
                                 ("rotation", MAX_ROTATION, "rad")):  # fmt: skip
            value = getattr(self, name)
            if not (is_finite_number(value) and 0 <= value <= high):
                raise ConfigError(
                    f"{name} noise {value!r} {unit}; expected a standard deviation from 0 to "
                    f"{high:.4g} {unit} (a neighbour further away is another grasp)"
                )

    def sampler(self) -> NeighbourhoodSampler:
        return NeighbourhoodSampler(k=self.k, translation=self.translation, rotation=self.rotation)
