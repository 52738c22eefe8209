"""The names a person reads for the names trials are stored under: grippers, preshapes, contexts
and the id of one grasp, for figure titles, report headings and table headers.

The stored names (``parallel_jaw``, ``c0``, ``table:0``) stay what commands take and files hold;
what a picture or a report page shows is :func:`gripper_label`, :func:`preshape_label`,
:func:`context_label` and :func:`grasp_label`. A name without a label (a user's gripper, a
context file's name) is shown as it is, underscores as spaces. Not for parsing names (see
:class:`grasplens.learn.pipeline.GraspKey`).
"""

from __future__ import annotations

import re

__all__ = [
    "CONTEXT_KIND_LABELS",
    "GRIPPER_LABELS",
    "PRESHAPE_LABELS",
    "context_label",
    "grasp_label",
    "gripper_label",
    "hand_label",
    "preshape_label",
]

#: Built-in gripper -> what it is.
GRIPPER_LABELS: dict[str, str] = {
    "parallel_jaw": "parallel jaw",
    "sdh": "three-finger hand",
    "soft_hand": "soft hand",
}

#: (gripper, preshape) -> how the hand is shaped before it closes. The parallel jaw has one
#: preshape, which the context-transfer paper calls ``c0``: the jaw opened to its full width
#: (6.8 cm on the PG 70). The three-finger hand's are the paper's Fig. 5, whose names follow
#: the label; the soft hand has one, open.
PRESHAPE_LABELS: dict[tuple[str, str], str] = {
    ("parallel_jaw", "c0"): "fully open",
    ("sdh", "cpar"): "parallel (cpar)",
    ("sdh", "cparsmall"): "small parallel (cparsmall)",
    ("sdh", "cball"): "spherical (cball)",
    ("sdh", "ccyl"): "cylindrical (ccyl)",
    ("soft_hand", "open"): "open",
}

#: Built-in context kind (the name before ':') -> where the object is; ``{pose}`` the stable
#: pose index after ':'.
CONTEXT_KIND_LABELS: dict[str, str] = {
    "free_float": "free-floating",
    "table": "on a table, stable pose {pose}",
    "bin": "in a bin, stable pose {pose}",
    "shelf": "under a shelf, stable pose {pose}",
}

_CONTEXT = re.compile(r"([a-z_]+)(?::([0-9]+))?")


def _plain(name: str) -> str:
    return name.replace("_", " ")


def gripper_label(gripper: str) -> str:
    """``"parallel jaw"`` for ``parallel_jaw``; another gripper's name as it is."""
    return GRIPPER_LABELS.get(gripper, _plain(gripper))


def preshape_label(gripper: str, preshape: str) -> str:
    """``"fully open"`` for the parallel jaw's ``c0``; another preshape's name as it is."""
    return PRESHAPE_LABELS.get((gripper, preshape), _plain(preshape))


def context_label(context: str) -> str:
    """``"on a table, stable pose 0"`` for ``table:0``, ``"free-floating"`` for ``free_float``;
    another context (a context file's name) as it is."""
    match = _CONTEXT.fullmatch(context)
    if match is None or match.group(1) not in CONTEXT_KIND_LABELS:
        return context
    kind, pose = match.groups()
    template = CONTEXT_KIND_LABELS[kind]
    if ("{pose}" in template) != (pose is not None):  # 'table' or 'free_float:1': not built-in
        return context
    return template.format(pose=pose)


def hand_label(gripper: str, preshape: str) -> str:
    """The gripper and its preshape in one phrase: ``"parallel jaw, fully open"``."""
    return f"{gripper_label(gripper)}, {preshape_label(gripper, preshape)}"


def grasp_label(grasp_id: str) -> str:
    """A simulated grasp's id (``blob/soft_hand/open/table:0/14``) as a person reads it:
    ``"grasp 14 of blob, soft hand (open), on a table, stable pose 0"``. An id that is not a
    simulated grasp's (a row of a user's table, ``metrics.csv/3``) is returned as it is."""
    from grasplens.errors import LearnError
    from grasplens.learn.pipeline import GraspKey

    try:
        key = GraspKey.parse(grasp_id)
    except LearnError:
        return grasp_id
    return (
        f"grasp {key.hypothesis_id} of {key.object}, {gripper_label(key.gripper)} "
        f"({preshape_label(key.gripper, key.preshape)}), {context_label(key.context)}"
    )
