"""Figures and the self-contained HTML report of grasp databases.

:func:`write_simulation_report` turns one or several simulation output folders into one HTML
file that opens offline (seed 001 Table 2 success rates, Fig. 7 grasp positions per context);
the building blocks (:class:`Section`, :func:`render_report`, the figure functions) let later
analyses add their own sections. Not for computing statistics; those come from
:mod:`grasplens.database` and the analysis packages.
"""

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
