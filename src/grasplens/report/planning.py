"""Pictures and the report section of one planned power grasp (seed 002, ``grasplens plan``).

:func:`plan_figure` draws the object's cloud in three orthographic views (from above, from the
arm's side, from the right), coloured by region (grey: no kept region), with the candidate
points numbered by rank, the chosen grasp point as a star with its normal, and the footprint box;
:func:`planning_sections` turns a :class:`~grasplens.planning.GraspPlan` into report sections
(the size, the regions, the ranked candidates, the chosen hand pose and joints, the stage
times) with that figure. Not for planning (:mod:`grasplens.planning.pipeline`).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd
from matplotlib.axes import Axes
from matplotlib.figure import Figure

from grasplens.figures import figure_to_png, new_figure, save_png
from grasplens.planning.pipeline import GraspPlan
from grasplens.report.html import Section, image_html, paragraph_html, table_html
from grasplens.report.papers import PAPERS

__all__ = ["PLAN_FIGURE", "plan_figure", "plan_summary", "planning_sections"]

#: File name of the figure :func:`planning_sections` writes into ``figures_dir``.
PLAN_FIGURE = "plan_views.png"

#: (horizontal axis, vertical axis, title) of each view, world axes 0 = x, 1 = y, 2 = z.
_VIEWS = (
    (0, 1, "from above (x, y)"),
    (1, 2, "from the arm's side (y, z)"),
    (0, 2, "from the right (x, z)"),
)
_TAB = (
    "#1f77b4", "#ff7f0e", "#2ca02c", "#d62728", "#9467bd",
    "#8c564b", "#e377c2", "#bcbd22", "#17becf", "#7f7f7f",
)  # fmt: skip


def _box_corners(plan: GraspPlan) -> np.ndarray:
    """(8, 3) m: the corners of the object's box."""
    box = plan.box
    half = np.asarray(box.size) / 2
    signs = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)])
    return box.center + (signs * half) @ box.axes


def _draw_view(ax: Axes, plan: GraspPlan, h: int, v: int, title: str) -> None:
    pts = plan.object_points
    kept = plan.kept if plan.kept is not None else np.full(len(pts), -1)
    # Draw far points first so the near surface is on top (depth along the hidden axis).
    # The views from above, from the arm (at -x) and from the right (-y): nearest is highest z,
    # lowest x, lowest y.
    depth_axis = ({0, 1, 2} - {h, v}).pop()
    order = np.argsort(pts[:, 2] if depth_axis == 2 else -pts[:, depth_axis])
    colours = np.array(
        [_TAB[k % len(_TAB)] if k >= 0 else "#c8c8c8" for k in kept[order]], dtype=object
    )
    ax.scatter(pts[order, h], pts[order, v], s=3, c=list(colours), linewidths=0)
    corners = _box_corners(plan)
    hull_order = [0, 1, 3, 2, 0, 4, 5, 7, 6, 4, 5, 1, 3, 7, 6, 2]
    ax.plot(corners[hull_order, h], corners[hull_order, v], color="0.35", lw=0.7, ls="--")
    if plan.candidates is not None and len(plan.candidates):
        c = plan.candidates.points
        ax.scatter(c[:, h], c[:, v], s=28, facecolors="white", edgecolors="black", zorder=3)
        for rank, p in enumerate(c):
            ax.annotate(str(rank), (p[h], p[v]), fontsize=7, xytext=(3, 3),
                        textcoords="offset points", zorder=4)  # fmt: skip
    if plan.chosen is not None:
        p, n = plan.chosen.point, plan.chosen.normal
        scale = 0.3 * max(plan.box.size)
        tip = p + scale * n
        ax.plot([p[h], tip[h]], [p[v], tip[v]], alpha=0.0)  # the arrow inside the limits
        ax.annotate(
            "", xy=(tip[h], tip[v]), xytext=(p[h], p[v]),
            arrowprops={"arrowstyle": "->", "color": "crimson", "lw": 1.5}, zorder=5,
        )  # fmt: skip
        ax.scatter([p[h]], [p[v]], marker="*", s=180, c="crimson", edgecolors="black", zorder=6)
    names = "xyz"
    ax.set_xlabel(f"{names[h]} (m)")
    ax.set_ylabel(f"{names[v]} (m)")
    ax.set_title(title, fontsize=10)
    ax.set_aspect("equal", adjustable="datalim")
    if (h, v) == (1, 2):  # seen from -x, +y is to the left
        ax.invert_xaxis()
    ax.grid(True, lw=0.3, alpha=0.5)
    ax.tick_params(labelsize=7)


def plan_figure(plan: GraspPlan) -> Figure:
    """Three orthographic views of the object cloud (world frame, m), coloured by kept region,
    with the numbered candidates (white circles, 0 = best score), the chosen point (red star)
    and its normal (red arrow), and the footprint box (dashed)."""
    fig = new_figure(13.0, 4.4)
    axes = fig.subplots(1, 3)
    for ax, (h, v, title) in zip(axes, _VIEWS, strict=True):
        _draw_view(ax, plan, h, v, title)
    size = " x ".join(f"{100 * s:.1f}" for s in plan.box.size)
    status = "chosen: red star" if plan.chosen is not None else (plan.reason or "not planned")
    fig.suptitle(f"{plan.task}: object {size} cm; candidates numbered by rank; {status}",
                 fontsize=10)  # fmt: skip
    fig.tight_layout()
    return fig


def plan_summary(plan: GraspPlan) -> list[str]:
    """Short lines for a person: size, regions, top candidates, the chosen pose and joints."""
    box = plan.box
    size = " x ".join(f"{s:.3f}" for s in box.size)
    lines = [
        f"object: {size} m (length x width x height), yaw {box.yaw:.3f} rad, "
        f"{plan.object_points.shape[0]} of {plan.n_points} points"
    ]
    if plan.regions:
        kept = [r for r in plan.regions if r.kept]
        lines.append(
            f"regions: {len(plan.regions)} grown, {len(kept)} hold the palm: "
            + ", ".join(f"#{r.id} {r.n_points} pts curv {r.mean_curvature:.4f}" for r in kept)
        )
    if plan.candidates is not None and len(plan.candidates):
        c = plan.candidates
        for rank in range(min(3, len(c))):
            p = ", ".join(f"{x:.3f}" for x in c.points[rank])
            nrm = ", ".join(f"{x:.2f}" for x in c.normals[rank])
            lines.append(
                f"candidate {rank}: ({p}) normal ({nrm}) score {c.score[rank]:.3f} "
                f"region {c.region[rank]}"
            )
    if plan.chosen is not None:
        cfg = plan.chosen.configuration
        pos = ", ".join(f"{x:.3f}" for x in cfg.pose_world_tcp.pos)
        quat = ", ".join(f"{x:.3f}" for x in cfg.pose_world_tcp.quat)
        joints = ", ".join(f"{q:.3f}" for q in cfg.joints)
        lines.append(
            f"chosen: candidate {plan.chosen.candidate}, hand at ({pos}) quat ({quat}), "
            f"manipulability {cfg.manipulability:.4f}"
        )
        lines.append(f"joints (rad): {joints}")
    if plan.reason:
        lines.append(f"not planned: {plan.reason}")
    return lines


def _candidates_frame(plan: GraspPlan) -> pd.DataFrame:
    c = plan.candidates
    assert c is not None
    reach = [ch.reachable for ch in plan.choices] + [None] * (len(c) - len(plan.choices))
    manip = [None if ch.chosen is None else ch.chosen.manipulability for ch in plan.choices]
    manip += [None] * (len(c) - len(manip))
    return pd.DataFrame(
        {
            "rank": np.arange(len(c)),
            "x (m)": c.points[:, 0], "y (m)": c.points[:, 1], "z (m)": c.points[:, 2],
            "normal": [", ".join(f"{x:.2f}" for x in nrm) for nrm in c.normals],
            "curvature": c.curvature, "region": c.region, "task": c.task, "edge": c.edge,
            "v(p)": c.learned, "score": c.score, "reachable": reach, "manipulability": manip,
        }
    )  # fmt: skip


def planning_sections(plan: GraspPlan, figures_dir: str | Path | None = None) -> list[Section]:
    """The report section of one plan (with :func:`plan_figure`; also written as
    ``figures_dir / PLAN_FIGURE`` when ``figures_dir`` is given)."""
    fig = plan_figure(plan)
    png = figure_to_png(fig, dpi=100)
    if figures_dir is not None:
        folder = Path(figures_dir)
        folder.mkdir(parents=True, exist_ok=True)
        save_png(fig, folder / PLAN_FIGURE)
    parts = [
        paragraph_html(
            f"The pipeline of {PAPERS['seed002'].ref()} on one partial cloud: table plane "
            "(RANSAC), object cluster, "
            "minimum-area box by rotating calipers, normals and curvature by local PCA, region "
            "growing, candidates scored s = w1 t + w2 v, then for the best n the palm aligned "
            "with the normal, m rotations about it, IK and the highest manipulability. World "
            "(table) frame, metres, radians."
        ),
        "<pre>" + "\n".join(_escape_lines(plan_summary(plan))) + "</pre>",
        image_html(
            png,
            "the cloud by region with the candidates and the chosen grasp",
            "Object points coloured by kept region (grey: none), candidates numbered "
            "by rank, chosen point (star) and its normal (arrow), footprint box "
            "(dashed).",
        ),  # fmt: skip
    ]
    if plan.reason:
        parts.insert(1, paragraph_html(f"Not planned: {plan.reason}", note=True))
    if plan.regions:
        regions = pd.DataFrame(
            {
                "id": [r.id for r in plan.regions],
                "points": [r.n_points for r in plan.regions],
                "mean curvature": [r.mean_curvature for r in plan.regions],
                "length (m)": [r.extent[0] for r in plan.regions],
                "width (m)": [r.extent[1] for r in plan.regions],
                "holds the palm": ["yes" if r.kept else "no" for r in plan.regions],
            }
        )
        parts.append(table_html(regions, caption="Regions", float_format="{:.4f}"))
    if plan.candidates is not None and len(plan.candidates):
        parts.append(
            table_html(
                _candidates_frame(plan),
                caption="Candidates, best score first",
                float_format="{:.3f}",
            )  # fmt: skip
        )
    times = pd.DataFrame(
        {"stage": list(plan.timings), "ms": [1000 * t for t in plan.timings.values()]}
    )
    parts.append(table_html(times, caption="Time per stage", float_format="{:.1f}"))
    return [Section(f"Power grasp plan ({plan.task})", "".join(parts))]


def _escape_lines(lines: list[str]) -> list[str]:
    from grasplens.report.html import escape

    return [escape(line) for line in lines]
