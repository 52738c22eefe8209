"""Grasp quality metrics computed from a grasp's contacts (not from simulated outcomes).

:mod:`grasplens.quality.analytic`: grasp matrix, its singular values and isotropy, the grasp
wrench space volume and the Ferrari-Canny epsilon. :mod:`grasplens.quality.visual`: seed 000's
Q1 (regularity), Q2 (centroid to centre of mass) and Q3 (area) of the grasp polygon seen by a
camera, built on :mod:`~grasplens.quality.polygon` (the grasp polygon's geometry) and
:mod:`~grasplens.quality.finger_centroids` (one point per finger).
:mod:`grasplens.quality.annotations`: the same from annotated real images, with the file's
schema and limits in :mod:`~grasplens.quality.annotation_schema`, its reading in
:mod:`~grasplens.quality.annotation_file` and masks in :mod:`~grasplens.quality.masks`.

Every name is imported from its module on first use (``_EXPORTS``; see
:mod:`grasplens`), so importing the package loads none of them.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

# Also the name of a submodule: bound now, since importing that submodule (which the package's
# own modules do) would set the attribute to the module instead. Each is defined in the
# submodule of its name (annotations and visual re-export them).
from grasplens.quality.annotation_schema import annotation_schema
from grasplens.quality.finger_centroids import finger_centroids

if TYPE_CHECKING:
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
        load_annotations,
        write_metrics_table,
    )
    from grasplens.quality.visual import (
        VISUAL_COLUMNS,
        VisualQuality,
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

#: Where each lazily imported name of ``__all__`` is defined.
_EXPORTS: dict[str, str] = {
    "ANNOTATION_COLUMNS": "grasplens.quality.annotations",
    "VISUAL_COLUMNS": "grasplens.quality.visual",
    "AnnotationEntry": "grasplens.quality.annotations",
    "AnnotationProblem": "grasplens.quality.annotations",
    "VisualQuality": "grasplens.quality.visual",
    "annotation_metrics": "grasplens.quality.annotations",
    "grasp_polygon": "grasplens.quality.visual",
    "load_annotations": "grasplens.quality.annotations",
    "q1_regularity": "grasplens.quality.visual",
    "q2_centroid_distance": "grasplens.quality.visual",
    "q3_area": "grasplens.quality.visual",
    "visual_metrics": "grasplens.quality.visual",
    "visual_quality": "grasplens.quality.visual",
    "write_metrics_table": "grasplens.quality.annotations",
    "DEFAULT_FRICTION": "grasplens.quality.analytic",
    "DEFAULT_N_EDGES": "grasplens.quality.analytic",
    "METRIC_COLUMNS": "grasplens.quality.analytic",
    "AnalyticQuality": "grasplens.quality.analytic",
    "QualityError": "grasplens.quality.analytic",
    "analytic_quality": "grasplens.quality.analytic",
    "cone_wrenches": "grasplens.quality.analytic",
    "contact_frames": "grasplens.quality.analytic",
    "grasp_matrix": "grasplens.quality.analytic",
    "gws_metrics": "grasplens.quality.analytic",
    "quality_table": "grasplens.quality.analytic",
}

if not TYPE_CHECKING:  # type checkers see the imports above, not a catch-all __getattr__

    def __getattr__(name: str) -> object:
        from grasplens import _lazy_attribute

        return _lazy_attribute(__name__, _EXPORTS, name)

    def __dir__() -> list[str]:
        return sorted({*globals(), *__all__})
