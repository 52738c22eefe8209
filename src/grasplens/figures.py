"""One way to make a matplotlib figure everywhere in grasplens: on its own Agg canvas.

Never pyplot: a figure made here touches no global state, so it is safe in notebooks, in worker
processes and on machines without a display. Callers save it with ``fig.savefig`` or turn it
into PNG bytes (:func:`grasplens.report.plots.figure_to_png`).
"""

from __future__ import annotations

from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

__all__ = ["new_figure"]


def new_figure(width: float, height: float) -> Figure:
    """A figure of ``width`` x ``height`` inches at 100 dpi with an Agg canvas attached."""
    fig = Figure(figsize=(width, height), dpi=100)
    FigureCanvasAgg(fig)  # attaches itself as fig.canvas
    return fig
