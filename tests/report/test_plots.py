"""Figures: one Fig. 7 panel per context with exactly the successes, bars at the rates."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import trimesh
from mpl_toolkits.mplot3d.art3d import Poly3DCollection
from numpy.testing import assert_allclose

from grasplens.database import read, summary
from grasplens.report import (
    MAX_MESH_FACES,
    PNG_SIGNATURE,
    ReportError,
    figure_to_png,
    grasp_positions_figure,
    save_png,
    success_rate_figure,
)

from .conftest import CONTEXTS, COUNTS, GRIPPER, OBJECT, make_database, make_rows


@pytest.fixture(scope="module")
def trials(database: Path) -> pd.DataFrame:
    return read(database)


def _points(ax) -> np.ndarray:
    (scatter,) = [c for c in ax.collections if c.get_gid() == "successes"]
    return np.asarray(scatter.get_offsets())


def _texts(ax) -> list[str]:
    return [t.get_text() for t in ax.texts]


def test_one_panel_per_context_with_exactly_the_successes(trials: pd.DataFrame) -> None:
    fig = grasp_positions_figure(
        trials,
        object_name=OBJECT,
        gripper=GRIPPER,
        contexts=CONTEXTS,
        mesh=trimesh.creation.box((0.1, 0.08, 0.06)),
    )
    assert len(fig.axes) == len(CONTEXTS)
    for ax, context in zip(fig.axes, CONTEXTS, strict=True):
        n_success, n_simulated, _ = COUNTS[context]
        assert len(_points(ax)) == n_success
        assert ax.get_title().startswith(context)
        assert f"{n_success} successes / {n_simulated} simulated" in ax.get_title()
    assert "(66.7 %)" in fig.axes[0].get_title()
    assert "(25.0 %)" in fig.axes[1].get_title()


def test_points_are_the_tcp_positions_of_the_successes(trials: pd.DataFrame) -> None:
    fig = grasp_positions_figure(trials, object_name=OBJECT, gripper=GRIPPER, contexts=CONTEXTS)
    (scatter,) = [c for c in fig.axes[1].collections if c.get_gid() == "successes"]
    expected = trials[(trials["context"] == "table:0") & (trials["outcome"] == "success")]
    xs, ys, zs = scatter._offsets3d  # matplotlib's 3D data of a scatter
    assert_allclose(np.column_stack([xs, ys, zs]), expected[["pos_x", "pos_y", "pos_z"]], atol=0)


def test_context_without_successes_renders_an_empty_panel(trials: pd.DataFrame) -> None:
    fig = grasp_positions_figure(trials, object_name=OBJECT, gripper=GRIPPER, contexts=CONTEXTS)
    empty = fig.axes[2]
    assert len(_points(empty)) == 0
    assert "no successes" in _texts(empty)
    assert "0 successes / 10 simulated (0.0 %)" in empty.get_title()
    assert figure_to_png(fig).startswith(PNG_SIGNATURE)


def test_context_without_trials_says_so(trials: pd.DataFrame) -> None:
    fig = grasp_positions_figure(
        trials, object_name=OBJECT, gripper=GRIPPER, contexts=["free_float", "table:9"]
    )
    assert "no trials" in _texts(fig.axes[1])
    assert "rate n/a" in fig.axes[1].get_title()


def test_panels_share_view_and_limits_with_equal_aspect(trials: pd.DataFrame) -> None:
    fig = grasp_positions_figure(
        trials, object_name=OBJECT, gripper=GRIPPER, mesh=trimesh.creation.box((0.5, 0.1, 0.1))
    )
    first = fig.axes[0]
    for ax in fig.axes:
        assert (ax.elev, ax.azim) == (first.elev, first.azim)
        for getter in ("get_xlim", "get_ylim", "get_zlim"):
            assert_allclose(getattr(ax, getter)(), getattr(first, getter)(), atol=1e-12)
    # The limits are a cube holding the 0.5 m long mesh.
    sides = [np.diff(getattr(first, g)())[0] for g in ("get_xlim", "get_ylim", "get_zlim")]
    assert_allclose(sides, sides[0], rtol=1e-9)
    assert sides[0] >= 0.5


def test_subsample_is_the_same_hypotheses_in_every_context(trials: pd.DataFrame) -> None:
    # Successful ids over all contexts: 0..5, so max_points=3 keeps ids <= 2 everywhere.
    fig = grasp_positions_figure(
        trials, object_name=OBJECT, gripper=GRIPPER, contexts=CONTEXTS, max_points=3
    )
    assert [len(_points(ax)) for ax in fig.axes] == [3, 2, 0]
    # Titles still count every trial, not only the ones drawn.
    assert "6 successes / 9 simulated" in fig.axes[0].get_title()
    assert "id ≤ 2" in fig._suptitle.get_text()


def test_large_mesh_is_drawn_with_at_most_max_faces() -> None:
    sphere = trimesh.creation.icosphere(subdivisions=5, radius=0.05)  # 20480 faces
    assert len(sphere.faces) > MAX_MESH_FACES
    df = pd.DataFrame(make_rows())
    fig = grasp_positions_figure(
        df, object_name=OBJECT, gripper=GRIPPER, mesh=(sphere.vertices, sphere.faces)
    )
    figure_to_png(fig)  # 3D collections make their paths when drawn
    for ax in fig.axes:
        (poly,) = [c for c in ax.collections if isinstance(c, Poly3DCollection)]
        assert 0 < len(poly.get_paths()) <= MAX_MESH_FACES


def test_several_preshapes_need_one_chosen(tmp_path: Path) -> None:
    df = read(make_database(tmp_path / "db", preshapes=("pinch", "wide")))
    with pytest.raises(ReportError, match=r"several preshapes \['pinch', 'wide'\]"):
        grasp_positions_figure(df, object_name=OBJECT, gripper=GRIPPER)
    fig = grasp_positions_figure(df, object_name=OBJECT, gripper=GRIPPER, preshape="wide")
    assert len(_points(fig.axes[0])) == 6
    with pytest.raises(ReportError, match="preshape 'nope' has no trials"):
        grasp_positions_figure(df, object_name=OBJECT, gripper=GRIPPER, preshape="nope")


def test_unknown_object_names_what_the_frame_holds(trials: pd.DataFrame) -> None:
    with pytest.raises(ReportError, match=r"no trials of object 'mug'.*\('box', 'parallel_jaw'\)"):
        grasp_positions_figure(trials, object_name="mug", gripper=GRIPPER)


def test_missing_columns_are_named(trials: pd.DataFrame) -> None:
    with pytest.raises(ReportError, match=r"lacks column\(s\) \['pos_z'\]"):
        grasp_positions_figure(trials.drop(columns="pos_z"), object_name=OBJECT, gripper=GRIPPER)


def test_bad_arguments_are_refused(trials: pd.DataFrame) -> None:
    kwargs = {"object_name": OBJECT, "gripper": GRIPPER}
    with pytest.raises(ReportError, match="max_points=0"):
        grasp_positions_figure(trials, max_points=0, **kwargs)
    with pytest.raises(ReportError, match="contexts is empty"):
        grasp_positions_figure(trials, contexts=[], **kwargs)
    with pytest.raises(ReportError, match=r"vertices have shape \(4, 2\)"):
        grasp_positions_figure(trials, mesh=(np.zeros((4, 2)), np.zeros((1, 3), int)), **kwargs)
    with pytest.raises(ReportError, match=r"faces index vertices 0..7 but there are 4"):
        grasp_positions_figure(trials, mesh=(np.zeros((4, 3)), np.array([[0, 1, 7]])), **kwargs)
    with pytest.raises(ReportError, match="mesh of type str is not supported"):
        grasp_positions_figure(trials, mesh="box", **kwargs)
    with pytest.raises(
        ReportError, match=r"faces have shape \(1, 3\) and dtype float64; expected \(m, 3\) int"
    ):
        grasp_positions_figure(
            trials, mesh=(np.zeros((4, 3)), np.array([[0.0, 1.0, 2.0]])), **kwargs
        )


def test_success_rate_bars_are_the_rates(database: Path) -> None:
    fig = success_rate_figure(summary(database), contexts=CONTEXTS)
    without, with_collisions = fig.axes[:2]
    heights = [p.get_height() for p in without.patches]
    assert_allclose(heights, [100 * 6 / 9, 100 * 2 / 8, 0.0], atol=1e-9)
    heights = [p.get_height() for p in with_collisions.patches]
    assert_allclose(heights, [60.0, 20.0, 0.0], atol=1e-9)
    assert figure_to_png(fig).startswith(PNG_SIGNATURE)


def test_success_rate_figure_refuses_an_empty_summary(database: Path) -> None:
    with pytest.raises(ReportError, match="summary is empty"):
        success_rate_figure(summary(database).iloc[:0])


def test_figures_do_not_touch_pyplot_state(trials: pd.DataFrame, tmp_path: Path) -> None:
    import matplotlib.pyplot as plt

    before = plt.get_fignums()
    fig = grasp_positions_figure(trials, object_name=OBJECT, gripper=GRIPPER)
    path = save_png(fig, tmp_path / "fig7.png")
    assert plt.get_fignums() == before
    assert path.read_bytes().startswith(PNG_SIGNATURE)
    assert [p.name for p in tmp_path.iterdir()] == ["fig7.png"]  # no temp file left


def test_save_png_wraps_os_errors(database: Path, tmp_path: Path) -> None:
    fig = success_rate_figure(summary(database))
    with pytest.raises(ReportError, match="cannot write PNG"):
        save_png(fig, tmp_path / "missing" / "x.png")


def test_success_rate_figure_refuses_rows_it_cannot_tell_apart(database: Path) -> None:
    twice = pd.concat([summary(database), summary(database)])
    with pytest.raises(ReportError, match="add a 'database' column"):
        success_rate_figure(twice)
    fig = success_rate_figure(
        pd.concat([summary(database).assign(database="a"), summary(database).assign(database="b")])
    )
    assert len(fig.axes[0].patches) == 2 * len(CONTEXTS)
