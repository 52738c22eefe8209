"""The four papers the project implements, by short name: one place for what reports call them.

A report heading or sentence names a paper by :attr:`Paper.short` (``"Context transfer of
grasp databases"``), and by its full title where it is introduced; never by the file name
``seed 001`` of the project's notes, which a reader confuses with a random seed. The keys
(``"seed001"``) stay the interface names (``grasplens reproduce seed001``). The CLI's help
texts, which must not import this package (it loads matplotlib), repeat the short names; a test
(tests/report/test_layout.py) checks that they match. Not for the papers' numbers (see
:mod:`grasplens.analysis.paper_seed001`).
"""

from __future__ import annotations

from dataclasses import dataclass

__all__ = ["PAPERS", "Paper"]


@dataclass(frozen=True)
class Paper:
    """One source paper.

    short : the name a report uses, a few words, capitalised as a heading.
    title : the paper's full title.
    """

    short: str
    title: str

    def ref(self, where: str = "") -> str:
        """``"[<short>]"`` or ``"[<short>, <where>]"``, e.g. ``ref("Table 2")``."""
        return f"[{self.short}, {where}]" if where else f"[{self.short}]"


#: Key (the name of the project's notes and of ``grasplens reproduce``'s experiment) -> paper.
PAPERS: dict[str, Paper] = {
    "seed000": Paper(
        "Soft-gripper visual metrics",
        "Explainable Grasping with Soft Grippers using Visual Quality Metrics",
    ),
    "seed001": Paper(
        "Context transfer of grasp databases",
        "Context transferability of simulated grasp databases",
    ),
    "seed002": Paper(
        "Power grasp on incomplete point clouds",
        "A Comprehensive Method for Power Grasp on Incomplete Point Clouds",
    ),
    "seed003": Paper(
        "Neural-network success prediction",
        "Object Grasping Prediction Model of a Flexible Robotic Arm Based on a Feedforward "
        "Neural Network",
    ),
}
