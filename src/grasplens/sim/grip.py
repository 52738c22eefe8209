"""The rule that tells a grip (the object caught between the fingers) from a hooked or caged hold.

Seed 001 (§5.4) counts a grasp as successful if the object "gets caught between the fingers"
and stays there during the lift. A hand can also carry an object without catching it: a finger
hooked under a mug's rim or through its handle, an object wedged against one finger, or
enclosed by fingers that do not press on it. Those holds survive the lift in simulation as in
reality, yet they are not what the paper counts. This module measures, from the contacts after
closing, how hard the fingers squeeze the object against each other, and the squeeze a grip
needs. It works on the arrays a trial stores, so a stored row can be judged again with another
threshold. It does not run any simulation (see :mod:`grasplens.sim.trial`).

The squeeze: R_i is finger i's resultant normal force (the sum of f n over its contacts, n from
the finger into the object). The part of the fingers' pushes that cancels across fingers is
``sum_i |R_i| - |sum_i R_i|``; half of it is the squeeze S (N). Two fingers pressing F against
each other give S = F; three at 120° give 1.5 F; one finger, however many contacts it has
(a hook, or a finger wedged in a gap), gives 0, and so does a push the table answers.

A grip is a squeeze of at least ``max(MIN_SQUEEZE, m g / (2 mu))``: 0.5 N, and at least enough
that friction alone (two opposing contacts, coefficient ``mu``) could carry the object's weight
at g = 9.81 m/s², whatever the context's gravity, so one hypothesis is judged alike in every
context.
"""

from __future__ import annotations

import math

import numpy as np

__all__ = ["MIN_SQUEEZE", "STANDARD_GRAVITY", "grip_squeeze", "is_grip", "squeeze"]

#: N: the smallest squeeze counted as a grip, whatever the object weighs (the hooked holds that
#: seed 001's cells showed pressed 0.1-0.3 N; grips by the soft hand, the weakest, 1 N and up).
MIN_SQUEEZE = 0.5
#: m/s²: the weight a grip must be able to carry is taken at this gravity in every context.
STANDARD_GRAVITY = 9.81


def squeeze(
    contact_normal: np.ndarray, contact_force: np.ndarray, contact_finger: np.ndarray
) -> float:
    """How hard the fingers press the object against each other (N).

    contact_normal : (c, 3) float, unit normals from the finger into the object, any one frame.
    contact_force : (c,) float, N, normal forces. contact_finger : (c,) int, finger indices.
    Returns ``(sum_i |R_i| - |sum_i R_i|) / 2`` over fingers i, R_i the sum of force x normal
    over finger i's contacts; 0.0 without contacts.
    """
    normal = np.asarray(contact_normal, dtype=float).reshape(-1, 3)
    force = np.asarray(contact_force, dtype=float).reshape(-1)
    finger = np.asarray(contact_finger).reshape(-1)
    if len(force) == 0:
        return 0.0
    fingers, index = np.unique(finger, return_inverse=True)
    resultant = np.zeros((len(fingers), 3))
    np.add.at(resultant, index, force[:, None] * normal)
    cancelled = np.linalg.norm(resultant, axis=1).sum() - np.linalg.norm(resultant.sum(axis=0))
    return max(float(cancelled) / 2, 0.0)


def grip_squeeze(mass: float, friction: float) -> float:
    """The squeeze a grip needs (N): ``max(MIN_SQUEEZE, mass g / (2 friction))``.

    mass : kg. friction : sliding friction coefficient of the finger-object contacts (the
    object's, see :mod:`grasplens.sim.scene`). Without friction no squeeze can carry a weight:
    infinity.
    """
    if friction <= 0:
        return math.inf
    return max(MIN_SQUEEZE, mass * STANDARD_GRAVITY / (2 * friction))


def is_grip(
    contact_normal: np.ndarray,
    contact_force: np.ndarray,
    contact_finger: np.ndarray,
    mass: float,
    friction: float,
) -> bool:
    """True if the contacts squeeze the object as a grip does (see the module docstring).

    The arrays are a trial's contacts after closing (``contact_normal``, ``contact_force``,
    ``contact_finger`` of a database row); mass in kg, friction the contacts' coefficient.
    """
    return squeeze(contact_normal, contact_force, contact_finger) >= grip_squeeze(mass, friction)
