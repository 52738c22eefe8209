"""Report section of seed 002's learning protocol: v(p), the two sessions, the overall success.

:func:`power_grasp_sections` lays out a :class:`~grasplens.planning.session.SessionResult`: the
learned v(curvature) with the exploratory grasps (the layout of the paper's Fig. 4) and its
5-fold MSE beside the paper's, the low- and peak-curvature sessions' success rates beside the
paper's 60 % and 85 %, the overall success per object beside 84 %, and a lit MuJoCo picture
of one executed grasp (the hand closed on the object, :func:`grasp_picture`). The sentences are
worded from the numbers: when the peak session does not beat the low one, the section says so.
Not for running the session (:mod:`grasplens.planning.session`).
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np
import pandas as pd
from matplotlib.figure import Figure

from grasplens._numbers import UNDEFINED
from grasplens.figures import figure_to_png
from grasplens.report.html import Section, image_html, paragraph_html, table_html
from grasplens.report.papers import PAPERS

if TYPE_CHECKING:
    from grasplens.geometry.se3 import SE3
    from grasplens.planning.session import GraspRecord, SessionResult

__all__ = [
    "curve_figure",
    "executed_grasp_picture",
    "grasp_picture",
    "power_grasp_sections",
    "rates_table",
]

_PICTURE_SIZE = (640, 480)  # pixels: the hand's fingers and the object's edges are readable


def curve_figure(session: SessionResult) -> Figure:
    """The learned v(curvature) right after exploration, with the exploratory grasps (lifted 1,
    not 0) and where the two sessions' grasps fell."""
    fig = Figure(figsize=(6.0, 3.4))
    ax = fig.subplots()
    explored = [g for g in session.phase("explore") if g.outcome != "unreachable"]
    c = np.array([g.curvature for g in explored])
    y = np.array([float(g.lifted) for g in explored])
    jitter = np.random.default_rng(0).uniform(-0.03, 0.03, y.size)  # only for the eye
    ax.scatter(c, y + jitter, s=12, c="0.4", alpha=0.6, label="exploratory grasps (lift 1/0)")
    if session.curve_x.size:
        ax.plot(session.curve_x, session.curve_v, color="C0", lw=2, label="learned v(p)")
    for name, colour in (("low", "C3"), ("peak", "C2")):
        rows = [g for g in session.phase(name) if g.outcome != "unreachable"]
        if rows:
            ax.scatter(
                [g.curvature for g in rows],
                np.full(len(rows), -0.15),
                marker="|",
                s=80,
                color=colour,
                label=f"{name} session grasps",
            )
    ax.set_xlabel("curvature λ0 / (λ0 + λ1 + λ2)")
    ax.set_ylabel("v (grasp success)")
    ax.set_ylim(-0.25, 1.2)
    ax.legend(fontsize=7, loc="upper right")
    ax.set_title(f"v(p) after {len(explored)} exploratory grasps", fontsize=10)
    fig.tight_layout()
    return fig


def rates_table(session: SessionResult) -> pd.DataFrame:
    """The summary figures beside the paper's: columns measure, simulation, paper."""
    s = session.summary()
    paper = s["paper"]
    rows = [
        ("5-fold MSE of v (lift 0/1 targets)", s["kfold_mse"], paper["kfold_mse"]),
        ("5-fold MSE of the paper's measure", s["kfold_mse_measure"], paper["kfold_mse"]),
        ("success, low-v session", s["low_success"], paper["low_success"]),
        ("success, peak-v session", s["peak_success"], paper["peak_success"]),
        ("success, overall", s["overall_success"], paper["overall_success"]),
    ]
    return pd.DataFrame(rows, columns=["measure", "simulation", "paper"])


def _objects_table(session: SessionResult) -> pd.DataFrame:
    rows = []
    for obj in session.config.objects:
        mine = [g for g in session.phase("overall") if g.obj == obj]
        rows.append(
            (
                obj,
                f"table:{session.poses.get(obj, 0)}",
                len(mine),
                sum(g.lifted for g in mine),
                session.success("overall", obj),
            )
        )
    return pd.DataFrame(rows, columns=["object", "context", "grasps", "lifted", "success"])


def _held(record: GraspRecord) -> str:
    """``"overall session, lifted"``: where a pictured grasp comes from and how it ended."""
    return f"{record.phase} session, {'lifted' if record.lifted else 'not lifted'}"


def _percent(value: float) -> str:
    return UNDEFINED if not np.isfinite(value) else f"{100 * value:.0f} %"


def _sentences(session: SessionResult) -> str:
    s = session.summary()
    low, peak = s["low_success"], s["peak_success"]
    n = len(session.phase("low"))
    if not (np.isfinite(low) and np.isfinite(peak)):
        verdict = "The two test sessions were not run (0 grasps)."
    elif peak > low:
        verdict = (
            f"Grasps at the learned peaks of v held more often than grasps at its lows "
            f"({_percent(peak)} vs {_percent(low)} over {n} grasps each; the paper: 85 % vs 60 %)."
        )
    else:
        verdict = (
            f"In this simulation the grasps at the learned peaks of v did not hold more often "
            f"than those at its lows ({_percent(peak)} vs {_percent(low)} over {n} grasps each; "
            "the paper: 85 % vs 60 %)."
        )
    return (
        f"{verdict} The learning target is the lift test (1 held, 0 not), so the 5-fold MSE of v "
        f"({s['kfold_mse']:.3f}) is that of a success probability and is not on the scale of the "
        "paper's 0.0028, whose target was its finger-deviation measure; the MSE of an LS-SVM of "
        f"that measure (rad per region point) is {s['kfold_mse_measure']:.2g}. Overall success "
        f"over the objects: {_percent(s['overall_success'])} (the paper: 84 %)."
    )


def grasp_picture(session: SessionResult, record: GraspRecord | None = None) -> bytes | None:
    """PNG of the hand closed on the object at one executed grasp (the first lifted overall
    grasp by default), rendered by MuJoCo offscreen at :data:`_PICTURE_SIZE`: a brighter
    headlight than MuJoCo's default, the camera aimed at the middle of the hand and the object
    from the side, far enough back that both fill the frame. None when no grasp was executed or
    no OpenGL context can be made (set ``MUJOCO_GL=egl`` on a machine without a display)."""
    from grasplens.geometry.se3 import SE3

    record = record or _pictured(session)
    if record is None:
        return None
    x, y, z = record.tcp_pos
    w, i, j, k = record.tcp_quat
    return executed_grasp_picture(record.obj, SE3(pos=(x, y, z), quat=(w, i, j, k)),
                                  np.asarray(record.normal, dtype=float))  # fmt: skip


def executed_grasp_picture(
    spec: str, pose_world_tcp: SE3, normal_world: np.ndarray
) -> bytes | None:
    """PNG of the three-finger hand in its power preshape closed on the built-in object ``spec``
    standing on the table, at ``pose_world_tcp`` (world frame, metres), seen across
    ``normal_world`` ((3,) the palm's approach normal); None without OpenGL. What
    :func:`grasp_picture` draws, for a grasp of a plan rather than of a session."""
    from grasplens.grippers import SDH2
    from grasplens.planning.execution import POWER_PRESHAPE
    from grasplens.planning.session import standing_context
    from grasplens.sim.scene import build_scene
    from grasplens.sim.trial import close_grasp

    obj, context, _ = standing_context(spec)
    scene = build_scene(obj, SDH2, context)
    close_grasp(scene, scene.pose_world_obj.inverse() @ pose_world_tcp, POWER_PRESHAPE)
    rgb = _render_grasp(scene, np.asarray(normal_world, dtype=float))
    if rgb is None:
        return None
    fig = Figure(figsize=(_PICTURE_SIZE[0] / 100, _PICTURE_SIZE[1] / 100))
    ax = fig.add_axes((0, 0, 1, 1))
    ax.imshow(rgb)
    ax.set_axis_off()
    return figure_to_png(fig)


def _pictured(session: SessionResult) -> GraspRecord | None:
    """The grasp :func:`grasp_picture` shows by default: the first lifted overall grasp, else
    the first executed one; None when none was executed."""
    executed = [g for g in session.grasps if g.tcp_pos]
    lifted = [g for g in executed if g.lifted and g.phase == "overall"]
    chosen = lifted or executed
    return chosen[0] if chosen else None


def _render_grasp(scene: Any, normal: np.ndarray) -> np.ndarray | None:
    """(h, w, 3) uint8 of ``scene`` in its current state, the hand and the object in the middle
    (see :func:`grasp_picture`); None without OpenGL."""
    import mujoco

    from grasplens.sim import render
    from grasplens.sim.scene import GeomRole

    if render.gl_unavailable_reason() is not None:  # a GLFW context would end the process
        return None
    model, data = scene.model, scene.data
    mujoco.mj_forward(model, data)
    shown = np.isin(scene.geom_role, (GeomRole.OBJECT, GeomRole.GRIPPER))
    centres, radii = data.geom_xpos[shown], model.geom_rbound[shown]
    low = (centres - radii[:, None]).min(axis=0)
    high = (centres + radii[:, None]).max(axis=0)
    middle = (low + high) / 2
    reach = float(np.max(np.linalg.norm(centres - middle, axis=1) + radii))
    # Look across the approach direction (the palm's normal), not along it, a little from above.
    side = np.cross(normal, (0.0, 0.0, 1.0))
    side = side / np.linalg.norm(side) if np.linalg.norm(side) > 1e-6 else np.array([1.0, 0, 0])
    camera = mujoco.MjvCamera()
    camera.type = mujoco.mjtCamera.mjCAMERA_FREE
    camera.lookat[:] = middle
    camera.distance = 1.1 * reach / np.tan(np.radians(float(model.vis.global_.fovy)) / 2)
    camera.azimuth = float(np.degrees(np.arctan2(-side[1], -side[0])))
    camera.elevation = -30.0
    option = mujoco.MjvOption()
    option.geomgroup[:] = [1 if g in (0, 1, 2) else 0 for g in range(len(option.geomgroup))]
    width, height = _PICTURE_SIZE
    vis = model.vis
    vis.global_.offwidth = max(int(vis.global_.offwidth), width)
    vis.global_.offheight = max(int(vis.global_.offheight), height)
    # MuJoCo's default headlight (ambient 0.1, diffuse 0.4) leaves a scene without lights dark.
    vis.headlight.ambient[:] = (0.45, 0.45, 0.45)
    vis.headlight.diffuse[:] = (0.7, 0.7, 0.7)
    vis.headlight.specular[:] = (0.2, 0.2, 0.2)
    try:
        renderer = mujoco.Renderer(model, height, width)
    except Exception:  # no OpenGL (EGL/OSMesa missing, no display): the report goes without
        return None
    try:
        renderer.update_scene(data, camera, option)
        return np.asarray(renderer.render()).copy()
    finally:
        renderer.close()


def power_grasp_sections(session: SessionResult, *, picture: bool = True) -> list[Section]:
    """The report sections of a session (see the module). ``picture``: include the MuJoCo
    render of one executed grasp (skipped quietly without OpenGL)."""
    body = [
        paragraph_html(_sentences(session)),
        table_html(rates_table(session), float_format="{:.4g}", caption="Beside the paper"),
        image_html(
            figure_to_png(curve_figure(session)),
            "learned v(p)",
            "The learned map from curvature to grasp success (cf. the paper's Fig. 4).",
        ),
        table_html(
            _objects_table(session),
            float_format="{:.2f}",
            caption="Overall session: grasps at the highest-v candidates of each object",
        ),
    ]
    shown = _pictured(session)
    png = grasp_picture(session, shown) if picture and shown is not None else None
    if png is not None and shown is not None:
        body.append(
            image_html(
                png,
                "executed grasp",
                "One executed power grasp: the three-finger hand in its cylindrical preshape "
                f"(ccyl), closed on {shown.obj} on the table ({_held(shown)}), seen from the "
                "side.",
            )
        )
    config = session.config
    body.append(
        paragraph_html(
            f"Protocol: {config.exploratory} exploratory grasps, {config.session} per test session "
            f"on {config.test_object}, {config.overall} per object overall; seed {config.seed}; "
            f"{len(session.grasps)} grasps in {session.seconds:.1f} s."
        )
    )
    return [Section(f"Learning session: {PAPERS['seed002'].short}", "".join(body))]
