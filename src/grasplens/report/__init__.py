"""Figures and the self-contained HTML report of grasp databases.

:func:`write_simulation_report` turns one or several simulation output folders into one HTML
file that opens offline (seed 001 Table 2 success rates, Fig. 7 grasp positions per context);
the building blocks (:class:`Section`, :func:`render_report`, the figure functions) let later
analyses add their own sections. Not for computing statistics; those come from
:mod:`grasplens.database` and the analysis packages.

Every name is imported from its module on first use (``_EXPORTS``; see
:mod:`grasplens`), so importing the package loads none of them.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from grasplens.errors import ReportError
    from grasplens.report.fnn import (
        FnnReportData,
        fnn_report_sections,
        fnn_sections,
        report_data,
        scores_table,
        settings_table,
        trend_sentences,
    )
    from grasplens.report.fnn_figures import (
        angle_heatmap_figure,
        force_curve_figure,
        partial_dependence,
        probability_histograms_figure,
        probability_scatter_figure,
        reliability_figure,
        training_curve_figure,
    )
    from grasplens.report.html import (
        Section,
        escape,
        image_html,
        paragraph_html,
        render_report,
        table_html,
        write_report,
    )
    from grasplens.report.plots import (
        MAX_MESH_FACES,
        PNG_SIGNATURE,
        MeshLike,
        figure_to_png,
        grasp_positions_figure,
        mcc_heatmap_figure,
        mesh_arrays,
        save_png,
        success_rate_figure,
    )
    from grasplens.report.simulation import (
        load_meshes,
        simulation_meta,
        simulation_sections,
        success_table,
        write_simulation_report,
    )
    from grasplens.report.transfer import transfer_sections
    from grasplens.report.visual import visual_sections

__all__ = [
    "FnnReportData",
    "MAX_MESH_FACES",
    "MeshLike",
    "PNG_SIGNATURE",
    "ReportError",
    "Section",
    "angle_heatmap_figure",
    "escape",
    "figure_to_png",
    "fnn_report_sections",
    "fnn_sections",
    "force_curve_figure",
    "grasp_positions_figure",
    "image_html",
    "load_meshes",
    "mcc_heatmap_figure",
    "mesh_arrays",
    "paragraph_html",
    "partial_dependence",
    "probability_histograms_figure",
    "probability_scatter_figure",
    "reliability_figure",
    "render_report",
    "report_data",
    "save_png",
    "scores_table",
    "settings_table",
    "simulation_meta",
    "simulation_sections",
    "success_rate_figure",
    "success_table",
    "table_html",
    "training_curve_figure",
    "transfer_sections",
    "trend_sentences",
    "visual_sections",
    "write_report",
    "write_simulation_report",
]

#: Where each lazily imported name of ``__all__`` is defined.
_EXPORTS: dict[str, str] = {
    "FnnReportData": "grasplens.report.fnn",
    "MAX_MESH_FACES": "grasplens.report.plots",
    "MeshLike": "grasplens.report.plots",
    "PNG_SIGNATURE": "grasplens.report.plots",
    "ReportError": "grasplens.errors",
    "Section": "grasplens.report.html",
    "angle_heatmap_figure": "grasplens.report.fnn_figures",
    "escape": "grasplens.report.html",
    "figure_to_png": "grasplens.report.plots",
    "fnn_report_sections": "grasplens.report.fnn",
    "fnn_sections": "grasplens.report.fnn",
    "force_curve_figure": "grasplens.report.fnn_figures",
    "grasp_positions_figure": "grasplens.report.plots",
    "image_html": "grasplens.report.html",
    "load_meshes": "grasplens.report.simulation",
    "mcc_heatmap_figure": "grasplens.report.plots",
    "mesh_arrays": "grasplens.report.plots",
    "paragraph_html": "grasplens.report.html",
    "partial_dependence": "grasplens.report.fnn_figures",
    "probability_histograms_figure": "grasplens.report.fnn_figures",
    "probability_scatter_figure": "grasplens.report.fnn_figures",
    "reliability_figure": "grasplens.report.fnn_figures",
    "render_report": "grasplens.report.html",
    "report_data": "grasplens.report.fnn",
    "save_png": "grasplens.report.plots",
    "scores_table": "grasplens.report.fnn",
    "settings_table": "grasplens.report.fnn",
    "simulation_meta": "grasplens.report.simulation",
    "simulation_sections": "grasplens.report.simulation",
    "success_rate_figure": "grasplens.report.plots",
    "success_table": "grasplens.report.simulation",
    "table_html": "grasplens.report.html",
    "training_curve_figure": "grasplens.report.fnn_figures",
    "transfer_sections": "grasplens.report.transfer",
    "trend_sentences": "grasplens.report.fnn",
    "visual_sections": "grasplens.report.visual",
    "write_report": "grasplens.report.html",
    "write_simulation_report": "grasplens.report.simulation",
}

if not TYPE_CHECKING:  # type checkers see the imports above, not a catch-all __getattr__

    def __getattr__(name: str) -> object:
        from grasplens import _lazy_attribute

        return _lazy_attribute(__name__, _EXPORTS, name)

    def __dir__() -> list[str]:
        return sorted({*globals(), *__all__})
