"""Figures and the self-contained HTML report of grasp databases.

:func:`write_simulation_report` turns one or several simulation output folders into one HTML
file that opens offline (seed 001 Table 2 success rates, Fig. 7 grasp positions per context);
the building blocks (:class:`Section`, :func:`render_report`, the figure functions) let later
analyses add their own sections. Not for computing statistics; those come from
:mod:`grasplens.database` and the analysis packages.
"""

from grasplens.errors import ReportError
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
    "MAX_MESH_FACES",
    "PNG_SIGNATURE",
    "MeshLike",
    "ReportError",
    "Section",
    "escape",
    "figure_to_png",
    "grasp_positions_figure",
    "image_html",
    "load_meshes",
    "mcc_heatmap_figure",
    "mesh_arrays",
    "paragraph_html",
    "render_report",
    "save_png",
    "simulation_meta",
    "simulation_sections",
    "success_rate_figure",
    "success_table",
    "table_html",
    "transfer_sections",
    "visual_sections",
    "write_report",
    "write_simulation_report",
]
