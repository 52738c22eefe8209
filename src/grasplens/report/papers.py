"""The four papers the project implements, by short name: one place for what users read.

A report heading, a help text or a line of output names a paper by :attr:`Paper.short`
(``"Context transfer of grasp databases"``), by its full title where it is introduced, and a
command line by its :attr:`Paper.slug` (``grasplens reproduce context-transfer``); never by the
file name ``seed 001`` of the project's notes, which a reader confuses with a random seed and
which a user does not have. The keys (``"seed001"``) are internal: code looks papers up by them,
and :func:`find_paper` still accepts them so that old command lines keep working. This module
imports nothing heavy (the CLI's help texts read it). Not for the papers' numbers (see
:mod:`grasplens.analysis.paper_seed001`).
"""

from __future__ import annotations

from dataclasses import dataclass

__all__ = ["PAPERS", "Paper", "find_paper"]


@dataclass(frozen=True)
class Paper:
    """One source paper.

    short : the name a user reads, a few words, capitalised as a heading.
    title : the paper's full title.
    slug : the short name as a command line spells it (lower case, hyphens).
    """

    short: str
    title: str
    slug: str

    def ref(self, where: str = "") -> str:
        """``"[<short>]"`` or ``"[<short>, <where>]"``, e.g. ``ref("Table 2")``."""
        return f"[{self.short}, {where}]" if where else f"[{self.short}]"


#: Internal key (the name of the project's notes) -> paper.
PAPERS: dict[str, Paper] = {
    "seed000": Paper(
        "Soft-gripper visual metrics",
        "Explainable Grasping with Soft Grippers using Visual Quality Metrics",
        "soft-gripper-metrics",
    ),
    "seed001": Paper(
        "Context transfer of grasp databases",
        "Context transferability of simulated grasp databases",
        "context-transfer",
    ),
    "seed002": Paper(
        "Power grasp on incomplete point clouds",
        "A Comprehensive Method for Power Grasp on Incomplete Point Clouds",
        "power-grasp",
    ),
    "seed003": Paper(
        "Neural-network success prediction",
        "Object Grasping Prediction Model of a Flexible Robotic Arm Based on a Feedforward "
        "Neural Network",
        "success-prediction",
    ),
}


def find_paper(name: str) -> tuple[str, bool] | None:
    """The key of the paper ``name`` stands for and whether ``name`` is an old internal key.

    ``name`` : a slug (``context-transfer``), a short name in any case (``"Context transfer of
    grasp databases"``) or an internal key (``seed001``, the old spelling; the flag is then
    True so the caller can say the new one). None when no paper has that name.
    """
    text = " ".join(name.split()).casefold()
    for key, paper in PAPERS.items():
        if text in (paper.slug, paper.short.casefold()):
            return key, False
    if text in PAPERS:
        return text, True
    return None
