"""The "Outcome counts" table of a report, and the hands of any report table's columns by
label: how every trial of each object, gripper, preshape and context ended, in words a person
reads (no stored names such as ``failure_missed`` or ``c0``), narrow enough for a 1400 px page.

The counts come from :func:`grasplens.database.summary`; this module only lays them out. Not for
the success rates (see :func:`grasplens.report.simulation.success_table`).
"""

from __future__ import annotations

import pandas as pd

from grasplens.explain.labels import gripper_label, preshape_label

__all__ = ["OUTCOME_HEADERS", "OUTCOME_NOTE", "outcome_counts_table", "relabel_hands"]

#: Outcome -> the header of its count in the "Outcome counts" table (words that wrap, not the
#: stored names, so the table fits a 1400 px page), in the order of ``grasplens.outcomes``.
OUTCOME_HEADERS: dict[str, str] = {
    "success": "success",
    "caged": "caged (held, no grip)",
    "failure_missed": "missed",
    "failure_dropped": "dropped",
    "collision": "collided with the world",
    "object_collision": "collided with the object",
    "sim_failure": "simulation failure",
}
#: What each outcome of :data:`OUTCOME_HEADERS` means, under the table.
OUTCOME_NOTE = (
    "success: gripped and still held after the lift; caged: held through the lift without a "
    "grip (hooked, wedged); missed: no finger touches the object after closing; dropped: held, "
    "then lost in the lift; collided: the open gripper overlaps the world (table, box) or the "
    "object, so the grasp is not simulated; simulation failure: the physics diverged."
)


def relabel_hands(table: pd.DataFrame) -> pd.DataFrame:
    """``table`` with the gripper and preshape levels of its (gripper, preshape, ...) columns
    by label (:func:`grasplens.explain.labels.gripper_label`, ``preshape_label``): stacked
    headers in which a gripper's cell spans its preshapes, so a hand with four preshapes adds
    narrow columns, not four long headers."""
    shown = table.copy()
    shown.columns = pd.MultiIndex.from_tuples(
        [(gripper_label(g), preshape_label(g, p), *rest) for g, p, *rest in table.columns],
        names=table.columns.names,
    )
    return shown


def outcome_counts_table(summary_df: pd.DataFrame) -> pd.DataFrame:
    """The "Outcome counts" table of a summary (:func:`grasplens.database.summary`): one row
    per object, gripper, preshape and context, grippers and preshapes by label, then the trials
    and one count per outcome under a header of words (:data:`OUTCOME_HEADERS`). The success
    rates are left out: the success table above shows them."""
    frame = pd.DataFrame(
        {
            **({"database": summary_df["database"]} if "database" in summary_df else {}),
            "object": summary_df["object"],
            "gripper": [gripper_label(g) for g in summary_df["gripper"]],
            "preshape": [
                preshape_label(g, p)
                for g, p in zip(summary_df["gripper"], summary_df["preshape"], strict=True)
            ],
            "context": summary_df["context"],
            "trials": summary_df["n"],
            "simulated": summary_df["n_simulated"],
        }
    )
    for outcome, header in OUTCOME_HEADERS.items():
        column = f"n_outcome_{outcome}"
        if column in summary_df:
            frame[header] = summary_df[column]
    return frame.reset_index(drop=True)
