"""The picture of an explanation: query and alternative grasps side by side, the sentence as
caption and each grasp's metric values under its panel (seed 000, Figs. 4-5).

A panel shows an image, ``(H, W, 3) uint8`` from a renderer or a photo, or, failing that, a
drawing from annotations: the object contour, the grasp polygon through the contacts, the
contacts as dots and the centre of mass as a cross. Figures are Agg-backed
:class:`matplotlib.figure.Figure` objects made without pyplot. Not for choosing what to explain
(see :mod:`grasplens.explain.explanation`).
"""

from __future__ import annotations

import textwrap
from collections.abc import Mapping
from typing import TypeAlias

import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure
from matplotlib.patches import Polygon

from grasplens.errors import ExplainError
from grasplens.explain.explanation import Explanation
from grasplens.explain.templates import feature_phrase
from grasplens.figures import new_figure

__all__ = ["GraspDrawing", "explanation_figure"]

#: A fallback drawing: ``{"contour": (k, 2) float, "contacts": (m, 2) float, "com": (2,) float}``,
#: all in one image-plane frame (pixels or metres, as annotated).
GraspDrawing: TypeAlias = Mapping[str, np.ndarray]

_PREDICTION_WORDS = {1: "predicted success", 0: "predicted failure"}
_CONTOUR_COLOR = "#4d4d4d"
_POLYGON_COLOR = "#2166ac"
_CONTACT_COLOR = "#b2182b"


def _check_image(image: np.ndarray, which: str) -> np.ndarray:
    image = np.asarray(image)
    if image.ndim != 3 or image.shape[2] != 3 or image.dtype != np.uint8:
        raise ExplainError(
            f"{which}_image must be an (H, W, 3) uint8 array; got {image.shape} {image.dtype}"
        )
    return image


def _points(
    drawing: GraspDrawing, key: str, shape: tuple[int | None, ...], which: str
) -> np.ndarray:
    want = "(k, 2)" if len(shape) == 2 else "(2,)"
    try:
        raw = drawing[key]
    except KeyError:
        raise ExplainError(
            f"{which}_drawing has no {key!r}; expected keys 'contour', 'contacts', 'com'"
        ) from None
    try:
        value = np.asarray(raw, dtype=float)
    except (TypeError, ValueError) as exc:  # text or ragged points
        raise ExplainError(f"{which}_drawing[{key!r}] must be numeric {want}: {exc}") from exc
    ok = value.ndim == len(shape) and all(
        s is None or s == v for s, v in zip(shape, value.shape, strict=True)
    )
    if not ok or not np.isfinite(value).all():
        got = f"{value.shape}" if not ok else f"{value.shape} with NaN or inf"
        raise ExplainError(f"{which}_drawing[{key!r}] must be finite {want}; got {got}")
    return value


def _draw(ax: Axes, drawing: GraspDrawing, which: str) -> None:
    contour = _points(drawing, "contour", (None, 2), which)
    contacts = _points(drawing, "contacts", (None, 2), which)
    com = _points(drawing, "com", (2,), which)
    if len(contour) >= 3:
        ax.add_patch(Polygon(contour, closed=True, facecolor="#e0e0e0", edgecolor=_CONTOUR_COLOR))
    if len(contacts) >= 3:
        ax.add_patch(
            Polygon(contacts, closed=True, fill=False, edgecolor=_POLYGON_COLOR, linewidth=2)
        )
    elif len(contacts) == 2:
        ax.plot(contacts[:, 0], contacts[:, 1], color=_POLYGON_COLOR, linewidth=2)
    ax.scatter(contacts[:, 0], contacts[:, 1], color=_CONTACT_COLOR, s=40, zorder=3)
    ax.scatter([com[0]], [com[1]], marker="x", color="black", s=80, zorder=4)
    everything = np.vstack([contour.reshape(-1, 2), contacts.reshape(-1, 2), com[None]])
    lo, hi = everything.min(axis=0), everything.max(axis=0)
    pad = 0.08 * float(max(hi - lo)) or 1.0
    ax.set_xlim(lo[0] - pad, hi[0] + pad)
    ax.set_ylim(lo[1] - pad, hi[1] + pad)
    ax.set_aspect("equal")


def _values_label(values: Mapping[str, float], explained: str) -> str:
    lines = []
    for f, v in values.items():
        mark = " ◀" if f == explained else ""
        lines.append(f"{feature_phrase(f)} ({f}) = {v:.3f}{mark}")
    return "\n".join(lines)


def explanation_figure(
    explanation: Explanation,
    query_image: np.ndarray | None = None,
    alternative_image: np.ndarray | None = None,
    query_drawing: GraspDrawing | None = None,
    alternative_drawing: GraspDrawing | None = None,
) -> Figure:
    """Query (left) and alternative (right) grasp panels, metric values under each, the
    explanation sentence as caption. An image wins over a drawing; with neither the panel
    says "no image".

    Raises
    ------
    ExplainError
        An image is not ``(H, W, 3) uint8`` or a drawing lacks a key or has the wrong shapes.
    """
    fig = new_figure(10.0, 6.2)
    axes = fig.subplots(1, 2)
    panels = (
        (
            "query",
            explanation.query_id,
            explanation.prediction,
            query_image,
            query_drawing,
            explanation.query_values,
        ),
        (
            "alternative",
            explanation.alternative_id,
            explanation.alternative_prediction,
            alternative_image,
            alternative_drawing,
            explanation.alternative_values,
        ),
    )
    for ax, (which, grasp_id, prediction, image, drawing, values) in zip(axes, panels, strict=True):
        title = f"{which.capitalize()} grasp {grasp_id}: {_PREDICTION_WORDS[prediction]}"
        if which == "query" and explanation.probability is not None:
            title += f"\nP(success) = {explanation.probability:.2f}"
        ax.set_title(title, fontsize=10)
        if image is not None:
            ax.imshow(_check_image(image, which))
        elif drawing is not None:
            _draw(ax, drawing, which)
        else:
            ax.text(0.5, 0.5, "no image", ha="center", va="center", transform=ax.transAxes)
        ax.set_xticks([])
        ax.set_yticks([])
        ax.set_xlabel(_values_label(values, explanation.feature), fontsize=9)
    fig.text(
        0.5,
        0.02,
        textwrap.fill(explanation.sentence, 110),
        ha="center",
        va="bottom",
        fontsize=10,
        wrap=True,
    )
    fig.subplots_adjust(left=0.04, right=0.96, top=0.88, bottom=0.28, wspace=0.1)
    return fig
