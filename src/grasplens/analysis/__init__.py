"""Analyses of a grasp database: transfer between contexts (seed 001), result tables, metric AUCs.

:mod:`~grasplens.analysis.transfer` counts the confusion matrices and their MCC,
:mod:`~grasplens.analysis.tables` lays them out and renders seed 001's Tables 2-4,
:mod:`~grasplens.analysis.metrics` scores analytic metrics against simulated outcomes,
:mod:`~grasplens.analysis.robustness` gives the neighbourhood robustness per parent and context.

Every name is imported from its module on first use (``_EXPORTS``; see
:mod:`grasplens`), so importing the package loads none of them.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

if TYPE_CHECKING:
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

#: Where each lazily imported name of ``__all__`` is defined.
_EXPORTS: dict[str, str] = {
    "DEFAULT_METRICS": "grasplens.analysis.metrics",
    "GROUP_COLUMNS": "grasplens.analysis.transfer",
    "SIM_FAILURE_POLICIES": "grasplens.analysis.transfer",
    "TABLE_KINDS": "grasplens.analysis.tables",
    "TRANSFER_TABLES": "grasplens.analysis.tables",
    "AnalysisError": "grasplens.errors",
    "Confusion": "grasplens.analysis.transfer",
    "auc": "grasplens.analysis.metrics",
    "cross_context_auc": "grasplens.analysis.metrics",
    "confusion": "grasplens.analysis.transfer",
    "confusion_table": "grasplens.analysis.tables",
    "mcc": "grasplens.analysis.transfer",
    "mcc_table": "grasplens.analysis.tables",
    "neighbourhood_robustness": "grasplens.analysis.robustness",
    "metric_auc": "grasplens.analysis.metrics",
    "precision": "grasplens.analysis.transfer",
    "precision_table": "grasplens.analysis.tables",
    "success_table": "grasplens.analysis.tables",
    "robustness_per_context": "grasplens.analysis.robustness",
    "robustness_transfer": "grasplens.analysis.robustness",
    "to_csv": "grasplens.analysis.tables",
    "to_json_dict": "grasplens.analysis.tables",
    "to_markdown": "grasplens.analysis.tables",
    "to_text": "grasplens.analysis.tables",
    "transfer_table": "grasplens.analysis.transfer",
    "transfer_tables": "grasplens.analysis.tables",
}

if not TYPE_CHECKING:  # type checkers see the imports above, not a catch-all __getattr__

    def __getattr__(name: str) -> object:
        from grasplens import _lazy_attribute

        return _lazy_attribute(__name__, _EXPORTS, name)

    def __dir__() -> list[str]:
        return sorted({*globals(), *__all__})
