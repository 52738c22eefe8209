"""One way to make and save a matplotlib figure everywhere in grasplens: on its own Agg canvas.

Never pyplot: a figure made here touches no global state, so it is safe in notebooks, in worker
processes and on machines without a display. A figure becomes PNG bytes
(:func:`figure_to_png`, for the HTML report) or a PNG file written atomically
(:func:`save_png`, for the folders ``grasplens train`` and ``grasplens explain`` write). Not for
what a figure shows (see :mod:`grasplens.report.plots`, :mod:`grasplens.learn.plots`,
:mod:`grasplens.explain.images`).
"""

from __future__ import annotations

import io
import os
from pathlib import Path

from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from grasplens._files import write_atomic
from grasplens.errors import ReportError

__all__ = ["PNG_SIGNATURE", "figure_to_png", "new_figure", "save_png"]

#: The first eight bytes of every PNG file.
PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"


def new_figure(width: float, height: float) -> Figure:
    """A figure of ``width`` x ``height`` inches at 100 dpi with an Agg canvas attached."""
    fig = Figure(figsize=(width, height), dpi=100)
    FigureCanvasAgg(fig)  # attaches itself as fig.canvas
    return fig


def figure_to_png(fig: Figure, *, dpi: float = 100) -> bytes:
    """The figure rendered as PNG bytes (they start with :data:`PNG_SIGNATURE`)."""
    buffer = io.BytesIO()
    fig.savefig(buffer, format="png", dpi=dpi)
    return buffer.getvalue()


def save_png(fig: Figure, path: str | os.PathLike[str], *, dpi: float = 100) -> Path:
    """Write the figure as a PNG file atomically (see :func:`grasplens._files.write_atomic`);
    its path. The folder must exist.

    Raises
    ------
    ReportError
        The file cannot be written (the message names it and the reason).
    """
    path = Path(path)
    data = figure_to_png(fig, dpi=dpi)
    try:
        return write_atomic(path, data)
    except OSError as exc:
        raise ReportError(f"cannot write PNG {str(path)!r}: {exc}") from exc
