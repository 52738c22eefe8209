"""The picture of an explanation: query and alternative grasps side by side, the sentence as
caption and each grasp's metric values under its panel (seed 000, Figs. 4-5).

A panel shows an image, ``(H, W, 3) uint8`` from a renderer or a photo, or, failing that, a
drawing from annotations: the object contour, the grasp polygon through the contacts, the
contacts as dots and the centre of mass as a cross. A legend under the panels says what the
dots and the cross are. Each panel's title names the grasp as a person reads it ("grasp 14 of
blob, soft hand (open), on a table, stable pose 0": :func:`grasplens.explain.labels.
grasp_label`) and its prediction; the query's also gives the model's P(success) and on which
side of 0.5 it lies, so the number never reads as contradicting the label. Figures are Agg-backed
:class:`matplotlib.figure.Figure` objects made without pyplot, laid out by matplotlib's
constrained layout (no blank bands). Not for choosing what to explain (see
:mod:`grasplens.explain.explanation`).
"""

from __future__ import annotations

import textwrap
from collections.abc import Mapping
from typing import TypeAlias

import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.patches import Polygon

from grasplens.errors import ExplainError
from grasplens.explain.explanation import Explanation
from grasplens.explain.labels import grasp_label
from grasplens.explain.templates import feature_phrase
from grasplens.figures import new_figure

__all__ = ["GraspDrawing", "explanation_figure", "probability_text"]

#: A fallback drawing: ``{"contour": (k, 2) float, "contacts": (m, 2) float, "com": (2,) float}``,
#: all in one image-plane frame (pixels or metres, as annotated).
GraspDrawing: TypeAlias = Mapping[str, np.ndarray]

_PREDICTION_WORDS = {1: "predicted success", 0: "predicted failure"}
_CONTOUR_COLOR = "#4d4d4d"
_POLYGON_COLOR = "#2166ac"
_CONTACT_COLOR = "#b2182b"
_TITLE_WIDTH = 44  # characters of a panel title's line (a 10 pt title fills the panel's width)
_SENTENCE_WIDTH = 110  # characters of a caption line across both panels
#: The renderer's marks (grasplens.sim.render): a dot per finger contact, coloured by finger
#: (the first finger red), and a white cross at the centre of mass.
_RENDER_CONTACT_COLOR = (0.90, 0.10, 0.10)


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
    # A square window around everything: the panel is square, as the renderer's bottom views.
    half = 0.54 * float(max(hi - lo)) or 1.0
    centre = (lo + hi) / 2.0
    ax.set_xlim(centre[0] - half, centre[0] + half)
    ax.set_ylim(centre[1] - half, centre[1] + half)
    ax.set_aspect("equal")


def _wrap_id(text: str, width: int = _TITLE_WIDTH) -> list[str]:
    """``text`` in lines of at most ``width`` characters, broken after ``/`` where possible
    (grasp keys are ``object/gripper/preshape/context/id``)."""
    lines, line = [], ""
    for part in text.replace("/", "/\0").split("\0"):
        while len(part) > width:  # a single part longer than a line: cut it
            if line:
                lines.append(line)
                line = ""
            lines.append(part[:width])
            part = part[width:]
        if len(line) + len(part) > width:
            lines.append(line)
            line = ""
        line += part
    return [*lines, line] if line else lines


def _title_lines(which: str, grasp_id: str) -> list[str]:
    """The panel title's lines naming the grasp: its label wrapped at words, or, for an id that
    is not a simulated grasp's (a row of a user's table), the id wrapped after ``/``."""
    label = grasp_label(grasp_id)
    if label == grasp_id:
        return _wrap_id(f"{which.capitalize()} grasp {grasp_id}")
    return textwrap.wrap(f"{which.capitalize()}: {label}", _TITLE_WIDTH)


def probability_text(probability: float, prediction: int) -> str:
    """``"P(success) = 0.43 < 0.5"``: the probability and its side of 0.5, with as many digits
    as needed (up to 4) for the rounded number to stay on its side. A probability on the other
    side of 0.5 from ``prediction`` (a model whose label is not P ≥ 0.5) says so."""
    above = probability >= 0.5
    for digits in (2, 3, 4):
        shown = f"{probability:.{digits}f}"
        if (float(shown) >= 0.5) == above:
            break
    else:  # within 5e-5 below 0.5: cut instead of rounding up to 0.5000
        shown = f"{np.floor(probability * 1e4) / 1e4:.4f}"
    relation = "≥" if above else "<"
    text = f"P(success) = {shown} {relation} 0.5"
    if above != bool(prediction):
        text += " (this model's label is not P ≥ 0.5)"
    return text


def _legend_handles(images: bool, drawings: bool) -> list[Line2D]:
    """What the marks on the panels are; the images' marks are the renderer's."""
    handles = []
    contact = _RENDER_CONTACT_COLOR if images else _CONTACT_COLOR
    label = "finger-object contact" + (" (one colour per finger)" if images else "")
    handles.append(Line2D([], [], color=contact, marker="o", linestyle="", label=label))
    if images:  # the renderer's cross is an upright white "+": a white plus outlined in black
        cross = Line2D([], [], marker="P", markerfacecolor="white", markeredgecolor="black")
    else:
        cross = Line2D([], [], marker="x", color="black", markeredgewidth=1.5)
    cross.set(linestyle="", markersize=9, label="centre of mass")
    handles.append(cross)
    if drawings:
        handles.append(Line2D([], [], color=_POLYGON_COLOR, linewidth=2, label="grasp polygon"))
    return handles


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
    *,
    sentence: bool = True,
) -> Figure:
    """Query (left) and alternative (right) grasp panels, metric values under each, a legend
    of the marks and the explanation sentence as caption. An image wins over a drawing; with
    neither the panel says "no image".

    sentence : False leaves the caption out, for a page that prints the sentence beside the
        picture (the report's HTML caption), so it is not read twice.

    Raises
    ------
    ExplainError
        An image is not ``(H, W, 3) uint8`` or a drawing lacks a key or has the wrong shapes.
    """
    # Square panels (as the bottom views); the row under them holds the legend and, with
    # ``sentence``, the caption. Heights in inches, so nothing is left blank.
    n_lines = len(textwrap.wrap(explanation.sentence, _SENTENCE_WIDTH)) if sentence else 0
    footer = 0.35 + 0.2 * n_lines
    fig = new_figure(9.0, 5.75 + footer)
    fig.set_layout_engine("constrained", h_pad=0.02, w_pad=0.04)
    grid = fig.add_gridspec(2, 2, height_ratios=[5.75, footer])
    axes = [fig.add_subplot(grid[0, 0]), fig.add_subplot(grid[0, 1])]  # row 1 stays empty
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
    shown = {"images": False, "drawings": False}
    for ax, (which, grasp_id, prediction, image, drawing, values) in zip(axes, panels, strict=True):
        lines = _title_lines(which, grasp_id)
        status = _PREDICTION_WORDS[prediction]
        if which == "query" and explanation.probability is not None:
            status += ", " + probability_text(explanation.probability, prediction)
        ax.set_title("\n".join([*lines, status]), fontsize=10)
        if image is not None:
            ax.imshow(_check_image(image, which))
            shown["images"] = True
        elif drawing is not None:
            _draw(ax, drawing, which)
            shown["drawings"] = True
        else:
            ax.text(0.5, 0.5, "no image", ha="center", va="center", transform=ax.transAxes)
        ax.set_box_aspect(1.0)
        ax.set_xticks([])
        ax.set_yticks([])
        ax.set_xlabel(_values_label(values, explanation.feature), fontsize=9)
    if shown["images"] or shown["drawings"]:
        fig.legend(
            handles=_legend_handles(shown["images"], shown["drawings"]),
            loc="upper center",
            bbox_to_anchor=(0.5, footer / (5.75 + footer)),
            ncols=3,
            fontsize=9,
            frameon=False,
            borderaxespad=0.0,
        )
    if sentence:
        text = textwrap.fill(explanation.sentence, _SENTENCE_WIDTH)
        fig.text(0.5, 0.01, text, ha="center", va="bottom", fontsize=10)
    return fig
