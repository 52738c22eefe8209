"""Figures of a grasp database: successful TCP positions per context (the context-transfer
paper's Fig. 7, :data:`~grasplens.report.papers.PAPERS` ``"seed001"``) and
success rates per context, as PNG bytes for the HTML report.

Every figure is a :class:`matplotlib.figure.Figure` on an Agg canvas, created without pyplot,
so nothing is registered in pyplot's global figure list: safe in notebooks, workers and threads,
and garbage-collected like any object. Not for interactive viewing (call ``plt.show`` on your
own figure for that) and not for reading databases (see :mod:`grasplens.database`).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import TypeAlias

import matplotlib
import numpy as np
import pandas as pd
import trimesh
from matplotlib.figure import Figure
from matplotlib.ticker import MaxNLocator
from mpl_toolkits.mplot3d.art3d import Poly3DCollection
from numpy.typing import ArrayLike

from grasplens._numbers import UNDEFINED
from grasplens.errors import ReportError
from grasplens.explain.labels import gripper_label, hand_label, preshape_label
from grasplens.figures import PNG_SIGNATURE, figure_to_png, new_figure, save_png
from grasplens.outcomes import COLLISION_OUTCOMES

# PNG_SIGNATURE, figure_to_png and save_png live in grasplens.figures; re-exported here.
__all__ = [
    "MAX_MESH_FACES",
    "PNG_SIGNATURE",
    "POSITION_COLUMNS",
    "MeshLike",
    "figure_to_png",
    "grasp_positions_figure",
    "mesh_arrays",
    "save_png",
    "success_rate_figure",
]

#: A mesh in the object frame: a trimesh, or ``(vertices (n, 3) float metres, faces (m, 3) int)``.
MeshLike: TypeAlias = trimesh.Trimesh | tuple[np.ndarray, np.ndarray]

#: At most this many faces of the object mesh are drawn; more make the PNG slow and no clearer.
MAX_MESH_FACES = 3000

#: TCP position columns of the trial table: metres, object frame.
POSITION_COLUMNS: tuple[str, ...] = ("pos_x", "pos_y", "pos_z")

_FIG7_COLUMNS = ("hypothesis_id", "object", "gripper", "preshape", "context", "outcome")
_SUMMARY_COLUMNS = ("object", "gripper", "preshape", "context", "success_rate", "success_rate_all")
# One view for every panel, so the panels compare at a glance.
_VIEW = {"elev": 22.0, "azim": -58.0}
_POINT_COLOR = "#1a9850"
_POINT_EDGE = "#0b4d27"
#: Marker area of a successful grasp, points^2 (about 5 px across at the report's resolution).
_POINT_AREA = 16.0
#: At most this many tick intervals per axis of a 3D panel, so the labels do not overlap.
_TICKS_PER_AXIS = 4
_MESH_COLOR = "#7f7f7f"


def mesh_arrays(mesh: MeshLike) -> tuple[np.ndarray, np.ndarray]:
    """Vertices ``(n, 3) float`` (metres, object frame) and faces ``(m, 3) int`` of ``mesh``.

    Raises
    ------
    ReportError
        ``mesh`` is neither a trimesh nor a ``(vertices, faces)`` pair of the right shapes, or a
        face indexes a vertex that does not exist.
    """
    vertices: ArrayLike
    faces: ArrayLike
    if isinstance(mesh, trimesh.Trimesh):
        vertices, faces = mesh.vertices, mesh.faces
    elif isinstance(mesh, (tuple, list)) and len(mesh) == 2:
        vertices, faces = mesh
    else:
        raise ReportError(
            f"mesh of type {type(mesh).__name__} is not supported; expected a trimesh.Trimesh "
            "or a (vertices (n, 3), faces (m, 3)) pair"
        )
    vertices = np.asarray(vertices, dtype=np.float64)
    faces = np.asarray(faces)
    if vertices.ndim != 2 or vertices.shape[1] != 3:
        raise ReportError(f"mesh vertices have shape {vertices.shape}; expected (n, 3)")
    if faces.ndim != 2 or faces.shape[1] != 3 or not np.issubdtype(faces.dtype, np.integer):
        raise ReportError(
            f"mesh faces have shape {faces.shape} and dtype {faces.dtype}; expected (m, 3) int"
        )
    if faces.size and (faces.min() < 0 or faces.max() >= len(vertices)):
        raise ReportError(
            f"mesh faces index vertices {faces.min()}..{faces.max()} but there are "
            f"{len(vertices)} vertices"
        )
    return vertices, faces.astype(np.int64)


def _limit_faces(faces: np.ndarray, max_faces: int) -> np.ndarray:
    """At most ``max_faces`` faces, evenly spaced through the face list (deterministic)."""
    if len(faces) <= max_faces:
        return faces
    keep = np.linspace(0, len(faces) - 1, max_faces).round().astype(np.int64)
    return faces[np.unique(keep)]


def _check_columns(df: pd.DataFrame, required: Sequence[str], what: str) -> None:
    missing = [c for c in required if c not in df.columns]
    if missing:
        raise ReportError(
            f"{what} lacks column(s) {missing}; pass grasplens.database.read(out) "
            f"(or a frame with at least {list(required)})"
        )


def _select_preshape(df: pd.DataFrame, preshape: str | None, where: str) -> str | None:
    present = sorted(df["preshape"].unique())
    if preshape is not None:
        if preshape not in present:
            raise ReportError(f"preshape {preshape!r} has no trials for {where}; found {present}")
        return preshape
    if len(present) > 1:
        raise ReportError(
            f"{where} has trials of several preshapes {present}; pass preshape= one of them"
        )
    return present[0] if present else None


def _cube_limits(points: np.ndarray) -> tuple[np.ndarray, float]:
    """Centre (3,) and half side of a cube holding ``points (n, 3)``, with a 5 % margin."""
    if len(points) == 0:
        return np.zeros(3), 0.05
    low, high = points.min(axis=0), points.max(axis=0)
    half = 0.5 * float((high - low).max()) * 1.05
    return 0.5 * (low + high), max(half, 1e-3)


def grasp_positions_figure(
    df: pd.DataFrame,
    *,
    object_name: str,
    gripper: str,
    preshape: str | None = None,
    contexts: Sequence[str] | None = None,
    mesh: MeshLike | None = None,
    max_points: int = 2000,
    max_faces: int = MAX_MESH_FACES,
    panel_size: float = 4.0,
) -> Figure:
    """The context-transfer paper's Fig. 7: the TCP positions of the successful grasps, one 3D
    panel per context.

    Every panel has the same view and the same axis limits (a cube holding the mesh and every
    point drawn, equal aspect), the object mesh drawn faintly, and a title with the context and
    ``"<n> successes / <n simulated> simulated (<rate> %)"`` over all trials of that context
    (simulated = not in collision, that paper's Table 2 rate without collisions).

    When more than ``max_points`` points would be drawn in some panel, every panel shows the
    same hypotheses: those with an id up to the ``max_points``-th smallest id that succeeded in
    any context, so the panels stay comparable and the choice is deterministic.

    Parameters
    ----------
    df : trials as from :func:`grasplens.database.read`; needs ``hypothesis_id``, ``object``,
        ``gripper``, ``preshape``, ``context``, ``outcome`` and ``pos_x/pos_y/pos_z`` (TCP
        position, metres, object frame). Other objects, grippers and preshapes are ignored.
    object_name, gripper : which trials to draw.
    preshape : required when the trials of this object and gripper hold several preshapes.
    contexts : panels, left to right; default every context in ``df``, sorted. A context
        without trials gets an empty panel.
    mesh : the object in its frame, a trimesh or ``(vertices (n, 3) m, faces (m, 3) int)``;
        at most ``max_faces`` of its faces are drawn.
    max_points : the most points drawn per panel.
    panel_size : inches per panel side.

    Returns
    -------
    A figure with one 3D axes per context; in each, the points are the single scatter
    collection with gid ``"successes"``.

    Raises
    ------
    ReportError
        Missing columns, no trials for ``object_name`` / ``gripper``, an unknown or ambiguous
        preshape, an empty ``contexts``, ``max_points < 1``, or a malformed mesh.
    """
    _check_columns(df, (*_FIG7_COLUMNS, *POSITION_COLUMNS), "the trials frame")
    if max_points < 1:
        raise ReportError(f"max_points={max_points!r}; expected a positive integer")
    where = f"object {object_name!r} with gripper {gripper!r}"
    trials = df[(df["object"] == object_name) & (df["gripper"] == gripper)]
    if trials.empty:
        pairs = sorted(set(zip(df["object"], df["gripper"], strict=True)))
        raise ReportError(f"no trials of {where}; the frame holds (object, gripper) {pairs}")
    preshape = _select_preshape(trials, preshape, where)
    trials = trials[trials["preshape"] == preshape]
    panels = sorted(trials["context"].unique()) if contexts is None else list(contexts)
    if not panels:
        raise ReportError("contexts is empty; expected at least one context name")

    success = trials[trials["outcome"] == "success"]
    positions = success[list(POSITION_COLUMNS)].to_numpy(dtype=np.float64)
    success = success[np.isfinite(positions).all(axis=1)]
    success = success[success["context"].isin(panels)]
    ids = np.unique(success["hypothesis_id"].to_numpy())
    per_panel = success.groupby("context")["hypothesis_id"].size()
    cutoff = None
    if len(per_panel) and per_panel.max() > max_points:
        cutoff = int(ids[max_points - 1])
        success = success[success["hypothesis_id"] <= cutoff]

    vertices: np.ndarray | None = None
    faces = np.zeros((0, 3), dtype=np.int64)  # none drawn without a mesh
    if mesh is not None:
        vertices, faces = mesh_arrays(mesh)
        faces = _limit_faces(faces, max_faces)
    drawn = [success[list(POSITION_COLUMNS)].to_numpy(dtype=np.float64)]
    if vertices is not None:
        drawn.append(vertices[np.unique(faces)] if faces.size else vertices)
    centre, half = _cube_limits(np.concatenate(drawn))

    fig = new_figure(panel_size * len(panels), panel_size + 0.9)
    hand = gripper_label(gripper) if preshape is None else hand_label(gripper, preshape)
    heading = f"{object_name} · {hand}"
    if cutoff is not None:
        heading += f"\nhypotheses with id ≤ {cutoff} shown (at most {max_points} points per panel)"
    fig.suptitle(f"Successful grasps (TCP positions): {heading}", fontsize=11)
    for i, context in enumerate(panels):
        # computed_zorder=False keeps the points above the mesh, whatever their depth.
        ax = fig.add_subplot(1, len(panels), i + 1, projection="3d", computed_zorder=False)
        in_context = trials[trials["context"] == context]
        n_sim = int((~in_context["outcome"].isin(COLLISION_OUTCOMES)).sum())
        n_success = int((in_context["outcome"] == "success").sum())
        rate = f"{100.0 * n_success / n_sim:.1f} %" if n_sim else "rate n/a"
        noun = "success" if n_success == 1 else "successes"
        title = f"{context}\n{n_success} {noun} / {n_sim} simulated ({rate})"
        if vertices is not None and faces.size:
            ax.add_collection3d(
                Poly3DCollection(
                    vertices[faces],
                    facecolors=_MESH_COLOR,
                    edgecolors="none",
                    alpha=0.1,
                    zorder=1,
                )
            )
        points = success.loc[success["context"] == context, list(POSITION_COLUMNS)]
        points = points.to_numpy(dtype=np.float64)
        if cutoff is not None:
            title += f"\n{len(points)} shown"
        ax.set_title(title, fontsize=9)
        ax.scatter(
            points[:, 0],
            points[:, 1],
            points[:, 2],
            s=_POINT_AREA,
            c=_POINT_COLOR,
            alpha=0.8,
            depthshade=False,
            edgecolors=_POINT_EDGE,
            linewidths=0.4,
            gid="successes",
            zorder=2,
        )
        if len(points) == 0:
            message = "no trials" if in_context.empty else "no successes"
            ax.text2D(0.5, 0.5, message, transform=ax.transAxes, ha="center", va="center")
        ax.set_xlim(centre[0] - half, centre[0] + half)
        ax.set_ylim(centre[1] - half, centre[1] + half)
        ax.set_zlim(centre[2] - half, centre[2] + half)
        ax.set_box_aspect((1.0, 1.0, 1.0))
        ax.view_init(**_VIEW)
        for set_label, axis in ((ax.set_xlabel, "x"), (ax.set_ylabel, "y"), (ax.set_zlabel, "z")):
            set_label(f"{axis} (m)", fontsize=8, labelpad=2)
        ax.tick_params(labelsize=7, pad=1)
        # Matplotlib's default 3D ticks (every 25 mm on a 20 cm object) run into each other.
        for axis in (ax.xaxis, ax.yaxis, ax.zaxis):
            axis.set_major_locator(MaxNLocator(nbins=_TICKS_PER_AXIS))
    fig.subplots_adjust(left=0.01, right=0.95, bottom=0.04, top=0.80, wspace=0.18)
    return fig


def _group_label(row: pd.Series, columns: Sequence[str]) -> str:
    """A bar group's tick label, one line per varying key, grippers and preshapes by label."""
    shown = {
        "gripper": lambda: gripper_label(str(row["gripper"])),
        "preshape": lambda: preshape_label(str(row["gripper"]), str(row["preshape"])),
    }
    return "\n".join(shown[c]() if c in shown else str(row[c]) for c in columns)


#: Tops a success-rate axis may have, percent: the smallest above the highest bar is used.
_RATE_AXIS_TOPS = (1.0, 2.0, 5.0, 10.0, 20.0, 50.0, 100.0)


def _rate_axis_top(percent: np.ndarray) -> float:
    """Top of a success-rate axis, percent: the smallest of :data:`_RATE_AXIS_TOPS` that
    leaves 15 % headroom above the highest bar (room for its label); 100 when all are NaN."""
    finite = percent[np.isfinite(percent)]
    highest = float(finite.max()) * 1.15 if finite.size else 100.0
    top = next((t for t in _RATE_AXIS_TOPS if t >= highest), 100.0)
    return top * 1.05 if top == 100.0 else top


def success_rate_figure(
    summary_df: pd.DataFrame, *, contexts: Sequence[str] | None = None
) -> Figure:
    """Grouped bars of the success rate per context: left without, right with colliding grasps.

    Each panel's axis ends at the smallest of 1, 2, 5, 10, 20, 50 or 100 % that holds its
    highest bar, so low rates (typically those with colliding grasps) stay readable.

    One group of bars per object, gripper and preshape (and ``database`` when the summary has
    that column; labelled by what varies), one bar per context in each group, labelled with its
    percentage; a NaN rate (nothing simulated) is labelled ``n/a``.

    Parameters
    ----------
    summary_df : as from :func:`grasplens.database.summary`; needs ``object``, ``gripper``,
        ``preshape``, ``context``, ``success_rate`` and ``success_rate_all`` (fractions).
    contexts : bar order; default every context in the summary, sorted.

    Raises
    ------
    ReportError
        Missing columns, or an empty summary.
    """
    _check_columns(summary_df, _SUMMARY_COLUMNS, "the summary frame")
    if summary_df.empty:
        raise ReportError("the summary is empty; there are no trials to plot")
    order = sorted(summary_df["context"].unique()) if contexts is None else list(contexts)
    group_columns = [c for c in ("database", "object", "gripper", "preshape") if c in summary_df]
    label_columns = [c for c in group_columns if c == "object" or summary_df[c].nunique() > 1]
    if summary_df.duplicated([*group_columns, "context"]).any():
        raise ReportError(
            f"the summary holds several rows per {[*group_columns, 'context']}; add a "
            "'database' column to tell the databases apart"
        )
    groups = summary_df[group_columns].drop_duplicates().sort_values(group_columns)
    groups = groups.reset_index(drop=True)
    indexed = summary_df.set_index([*group_columns, "context"])
    n_groups, n_bars = len(groups), len(order)
    width = 0.8 / n_bars
    fig = new_figure(max(6.0, 2.0 + 2 * n_groups * (0.6 + 0.35 * n_bars)), 4.2)
    # Each panel has its own axis: rates with colliding grasps are often a tenth of those
    # without, and on a shared 0-100 % axis their bars are too short to read.
    axes = fig.subplots(1, 2)
    colors = [f"C{i % 10}" for i in range(n_bars)]
    annotate = n_groups * n_bars <= 24
    for ax, column, title in (
        (axes[0], "success_rate", "without colliding grasps"),
        (axes[1], "success_rate_all", "with colliding grasps"),
    ):
        for j, context in enumerate(order):
            x = np.arange(n_groups) + (j - (n_bars - 1) / 2) * width
            rates = np.array(
                [
                    indexed[column].get((*g, context), np.nan)
                    for g in groups.itertuples(index=False, name=None)
                ],
                dtype=np.float64,
            )
            percent = 100.0 * rates
            bars = ax.bar(x, np.nan_to_num(percent), width * 0.92, color=colors[j], label=context)
            if annotate:
                labels = ["n/a" if np.isnan(p) else f"{p:.1f}" for p in percent]
                ax.bar_label(bars, labels=labels, fontsize=7, padding=1)
        ax.set_xticks(np.arange(n_groups))
        ax.set_xticklabels([_group_label(g, label_columns) for _, g in groups.iterrows()])
        ax.set_title(f"Success rate {title}", fontsize=10)
        ax.set_ylim(0, _rate_axis_top(100.0 * summary_df[column].to_numpy(dtype=np.float64)))
        ax.set_ylabel("success rate (%)")
        ax.grid(axis="y", alpha=0.3)
    axes[1].legend(title="context", fontsize=8, title_fontsize=8, loc="upper right")
    fig.tight_layout()
    return fig


def mcc_heatmap_figure(mcc_df: pd.DataFrame) -> Figure:
    """Heat-map of the context-transfer paper's Table 4: MCC per (object, target context) x
    (gripper, preshape).

    mcc_df : as from :func:`grasplens.analysis.mcc_table` (rows (object, target), columns
        (gripper, preshape)); NaN (undefined MCC) is drawn grey and labelled ``n/a``.
    The colour scale is fixed to [-1, 1] so that figures of different runs compare.
    """
    if mcc_df.empty:
        raise ReportError("the MCC table is empty; there are no pairs of contexts to show")
    values = mcc_df.to_numpy(dtype=float)
    rows = [" / ".join(map(str, r if isinstance(r, tuple) else (r,))) for r in mcc_df.index]
    cols = [
        hand_label(*map(str, c)) if isinstance(c, tuple) and len(c) == 2 else str(c)
        for c in mcc_df.columns
    ]
    fig = new_figure(3.5 + 1.3 * len(cols), 1.5 + 0.45 * len(rows))
    ax = fig.add_subplot(1, 1, 1)
    shown = np.ma.masked_invalid(values)
    cmap = matplotlib.colormaps["RdBu"].with_extremes(bad="#dddddd")
    image = ax.imshow(shown, cmap=cmap, vmin=-1.0, vmax=1.0, aspect="auto")
    for (i, j), v in np.ndenumerate(values):
        text = UNDEFINED if np.isnan(v) else f"{v:.2f}"
        colour = "white" if not np.isnan(v) and abs(v) > 0.6 else "black"
        ax.text(j, i, text, ha="center", va="center", color=colour, fontsize=9)
    ax.set_xticks(range(len(cols)), cols, rotation=30, ha="right", fontsize=8)
    ax.set_yticks(range(len(rows)), rows, fontsize=8)
    source = mcc_df.attrs.get("source")
    ax.set_title(f"MCC, transfer from {source}" if source else "MCC", fontsize=10)
    fig.colorbar(image, ax=ax, fraction=0.05, pad=0.03, label="MCC")
    fig.tight_layout()
    return fig
