"""Grasp quality metrics computed from a grasp's contacts (not from simulated outcomes).

:mod:`grasplens.quality.analytic`: grasp matrix, its singular values and isotropy, the grasp
wrench space volume and the Ferrari-Canny epsilon. :mod:`grasplens.quality.visual`: seed 000's
Q1 (regularity), Q2 (centroid to centre of mass) and Q3 (area) of the grasp polygon seen by a
camera, built on :mod:`~grasplens.quality.polygon` (the grasp polygon's geometry) and
:mod:`~grasplens.quality.finger_centroids` (one point per finger).
:mod:`grasplens.quality.annotations`: the same from annotated real images, with the file's
schema and limits in :mod:`~grasplens.quality.annotation_schema`, its reading in
:mod:`~grasplens.quality.annotation_file` and masks in :mod:`~grasplens.quality.masks`.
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
from grasplens.quality.annotations import (
    ANNOTATION_COLUMNS,
    AnnotationEntry,
    AnnotationProblem,
    annotation_metrics,
    annotation_schema,
    load_annotations,
    write_metrics_table,
)
from grasplens.quality.visual import (
    VISUAL_COLUMNS,
    VisualQuality,
    finger_centroids,
    grasp_polygon,
    q1_regularity,
    q2_centroid_distance,
    q3_area,
    visual_metrics,
    visual_quality,
)

__all__ = [
    "ANNOTATION_COLUMNS",
    "VISUAL_COLUMNS",
    "AnnotationEntry",
    "AnnotationProblem",
    "VisualQuality",
    "annotation_metrics",
    "annotation_schema",
    "finger_centroids",
    "grasp_polygon",
    "load_annotations",
    "q1_regularity",
    "q2_centroid_distance",
    "q3_area",
    "visual_metrics",
    "visual_quality",
    "write_metrics_table",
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
