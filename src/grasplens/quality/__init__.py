"""Grasp quality metrics computed from a grasp's contacts (not from simulated outcomes).

:mod:`grasplens.quality.analytic`: grasp matrix, its singular values and isotropy, the grasp
wrench space volume and the Ferrari-Canny epsilon.
"""

from grasplens.quality.analytic import (
    DEFAULT_FRICTION,
    DEFAULT_N_EDGES,
    METRIC_COLUMNS,
    AnalyticQuality,
    QualityError,
    analytic_quality,
    cone_wrenches,
    contact_frames,
    grasp_matrix,
    gws_metrics,
    quality_table,
)

__all__ = [
    "DEFAULT_FRICTION",
    "DEFAULT_N_EDGES",
    "METRIC_COLUMNS",
    "AnalyticQuality",
    "QualityError",
    "analytic_quality",
    "cone_wrenches",
    "contact_frames",
    "grasp_matrix",
    "gws_metrics",
    "quality_table",
]
