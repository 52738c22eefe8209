"""Analyses of a grasp database: transfer between contexts (seed 001), result tables, metric AUCs.

:mod:`~grasplens.analysis.transfer` counts the confusion matrices and their MCC,
:mod:`~grasplens.analysis.tables` lays them out and renders seed 001's Tables 2-4,
:mod:`~grasplens.analysis.metrics` scores analytic metrics against simulated outcomes,
:mod:`~grasplens.analysis.robustness` gives the neighbourhood robustness per parent and context.
"""

from grasplens.analysis.metrics import DEFAULT_METRICS, auc, cross_context_auc, metric_auc
from grasplens.analysis.robustness import (
    neighbourhood_robustness,
    robustness_per_context,
    robustness_transfer,
)
from grasplens.analysis.tables import (
    TABLE_KINDS,
    TRANSFER_TABLES,
    confusion_table,
    mcc_table,
    precision_table,
    success_table,
    to_csv,
    to_json_dict,
    to_markdown,
    to_text,
    transfer_tables,
)
from grasplens.analysis.transfer import (
    GROUP_COLUMNS,
    SIM_FAILURE_POLICIES,
    Confusion,
    confusion,
    mcc,
    precision,
    transfer_table,
)
from grasplens.errors import AnalysisError

__all__ = [
    "DEFAULT_METRICS",
    "GROUP_COLUMNS",
    "SIM_FAILURE_POLICIES",
    "TABLE_KINDS",
    "TRANSFER_TABLES",
    "AnalysisError",
    "Confusion",
    "auc",
    "cross_context_auc",
    "confusion",
    "confusion_table",
    "mcc",
    "mcc_table",
    "neighbourhood_robustness",
    "metric_auc",
    "precision",
    "precision_table",
    "success_table",
    "robustness_per_context",
    "robustness_transfer",
    "to_csv",
    "to_json_dict",
    "to_markdown",
    "to_text",
    "transfer_table",
    "transfer_tables",
]
