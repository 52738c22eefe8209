"""The view from below through a clear table (seed 000, III): what the camera under the table sees.

:func:`bottom_view` renders the scene's current state (typically right after a trial) with
MuJoCo's offscreen renderer from below the table looking up (+z), with the table hidden and
shadows and reflections off, and marks the finger-object contacts (a dot per contact, coloured
by finger) and the object's centre of mass (a cross), drawn just below the object's lowest
point (on the table or lifted) so the object never hides them. Seen from below, the picture is
the mirror image of a top view: world +x to the right, +y down. When no OpenGL context can be
made (no EGL/OSMesa, no display), it falls back to :func:`fallback_bottom_view`, a matplotlib
drawing of the same things: the object's footprint (its collision geoms projected on the
table), contacts and centre of mass, and warns once with a :class:`RenderFallbackWarning`.
The context's other elements are drawn translucent (a bin's walls, a shelf's board behind the
object); planes and the supports the object rests on are see-through, as the clear table.
Which path was used is returned with the image. Not for annotating real photographs (see
``grasplens.quality``).

``MUJOCO_GL`` defaults to ``egl`` here; MuJoCo reads it when it is first imported, so it takes
effect only when this module is imported before ``mujoco`` (otherwise set it in the shell).
Whether a context may be tried is decided before the first one is made
(:func:`gl_unavailable_reason`): a failed GLFW context (``MUJOCO_GL=glfw`` without a usable
display) leaves MuJoCo in a state where the next attempt aborts the whole process (SIGABRT), so
GLFW is refused without ``DISPLAY``/``WAYLAND_DISPLAY`` and otherwise tried first in a
subprocess, and after any failed context MuJoCo's renderer is not tried again in this process.
"""

from __future__ import annotations

import os

os.environ.setdefault("MUJOCO_GL", "egl")

import functools  # noqa: E402
import subprocess  # noqa: E402
import sys  # noqa: E402
import warnings  # noqa: E402
from typing import NamedTuple  # noqa: E402

import mujoco  # noqa: E402
import mujoco.gl_context  # noqa: E402
import numpy as np  # noqa: E402
from numpy.typing import ArrayLike  # noqa: E402

from grasplens.errors import GraspLensWarning  # noqa: E402
from grasplens.sim.scene import GeomRole, Scene  # noqa: E402

__all__ = [
    "FINGER_COLOURS",
    "BottomView",
    "RenderFallbackWarning",
    "bottom_view",
    "fallback_bottom_view",
    "gl_unavailable_reason",
    "render_bottom_view",
]

#: RGBA of the contact dots of fingers 0, 1, 2, ... (cycled); the centre of mass is white.
FINGER_COLOURS = (
    (0.90, 0.10, 0.10, 1.0),
    (0.10, 0.70, 0.10, 1.0),
    (0.10, 0.30, 0.95, 1.0),
    (0.95, 0.75, 0.05, 1.0),
)
_COM_COLOUR = (1.0, 1.0, 1.0, 1.0)
_MARK_GAP = 0.002  # m: markers this far below the object's lowest point, in front of it
_DOT_RADIUS = 0.004  # m
_CROSS_HALF = 0.012  # m, half-length of each bar of the centre-of-mass cross
_VIEW_MARGIN = 1.3  # field of view / footprint size
_ELEMENT_ALPHA = 0.35  # environment elements seen from below: translucent, the object shows
_ELEMENT_COLOUR = (0.55, 0.6, 0.65)  # the fallback's fill of an environment element
_SUPPORT_GAP = 1e-3  # m: an element whose top is this close below the object holds it up
_PROBE_TIMEOUT_S = 60.0  # s, the one-off check that a GLFW context can be made
# Run in a subprocess: makes one tiny offscreen context; on failure prints why (GLFW's own
# message, which names the display, is more telling than MuJoCo's) and exits 1.
_GLFW_PROBE = """
import warnings
with warnings.catch_warnings(record=True) as caught:
    warnings.simplefilter("always")
    try:
        import mujoco
        mujoco.Renderer(mujoco.MjModel.from_xml_string("<mujoco/>"), 8, 8).close()
    except Exception as exc:
        print(str(caught[0].message) if caught else f"{type(exc).__name__}: {exc}")
        raise SystemExit(1)
"""
# The GL state a failed context leaves is the process's, not a call's: once MuJoCo failed to
# make a context (mjr_makeContext), the next attempt can abort the process, so the first
# failure is kept here and no context is tried again.
_FAILED_CONTEXT: dict[str, str] = {}


class RenderFallbackWarning(GraspLensWarning):
    """A view from below was drawn with matplotlib: MuJoCo's OpenGL renderer cannot run here."""


class BottomView(NamedTuple):
    """An image from below and how it was made.

    image : (H, W, 3) uint8. backend : ``"mujoco"`` (offscreen OpenGL) or ``"matplotlib"``
    (the fallback). reason : why the fallback was used, None for ``"mujoco"``.
    """

    image: np.ndarray
    backend: str
    reason: str | None = None


def render_bottom_view(
    scene: Scene, *, width: int = 320, height: int = 320, marks: bool = True
) -> np.ndarray:
    """The current scene seen from below the table: (height, width, 3) uint8.

    Like :func:`bottom_view` without saying which backend drew it.
    """
    return bottom_view(scene, width=width, height=height, marks=marks).image


def bottom_view(
    scene: Scene, *, width: int = 320, height: int = 320, marks: bool = True
) -> BottomView:
    """Render the current state of ``scene`` from below; fall back to matplotlib without GL.

    marks : draw the finger-object contacts (dots) and the centre of mass (cross).

    The fallback is announced with a :class:`RenderFallbackWarning` naming the reason (under
    Python's default warning filter, each distinct reason once per process).
    """
    reason = gl_unavailable_reason()
    renderer = None
    if reason is None:
        try:
            renderer = mujoco.Renderer(scene.model, height=height, width=width)
        except mujoco.FatalError as exc:  # inside mjr_makeContext: the process's GL is unusable
            reason = _FAILED_CONTEXT.setdefault("reason", f"{type(exc).__name__}: {exc}")
        except Exception as exc:  # no GL context: EGL/OSMesa missing, bad size
            reason = f"{type(exc).__name__}: {exc}"
    if renderer is None:
        # Drawn before warning: the drawing's first call imports matplotlib and scipy, whose
        # imports reset the warning registries, and the next call would warn again.
        image = fallback_bottom_view(scene, width=width, height=height, marks=marks)
        warnings.warn(
            "the view from below is drawn with matplotlib instead of MuJoCo's OpenGL "
            f"renderer: {reason}",
            RenderFallbackWarning,
            stacklevel=1,  # one place: Python's default filter then shows each reason once
        )
        return BottomView(image, "matplotlib", reason)
    try:
        image = _render_gl(renderer, scene, marks)
    finally:
        renderer.close()
    return BottomView(image, "mujoco")


def gl_unavailable_reason() -> str | None:
    """Why MuJoCo's offscreen renderer must not be tried in this process, or None if it may be.

    Decided without making a GL context in this process: rendering switched off
    (``MUJOCO_GL=disable``); the GLFW backend on X11/Wayland systems without ``DISPLAY`` or
    ``WAYLAND_DISPLAY``; a GLFW context that cannot be made in a subprocess (checked once per
    process); or an earlier failed context in this process. EGL and OSMesa fail cleanly and are
    simply tried.
    """
    return _FAILED_CONTEXT.get("reason") or _backend_verdict()


@functools.cache
def _backend_verdict() -> str | None:
    requested = os.environ.get("MUJOCO_GL", "")
    context = getattr(mujoco.gl_context, "GLContext", None)
    if context is None:
        return (
            f"MuJoCo's OpenGL rendering is switched off (MUJOCO_GL={requested!r}); "
            "set MUJOCO_GL=egl to render"
        )
    if context.__module__ != "mujoco.glfw":
        return None
    x11_or_wayland = sys.platform not in ("darwin", "win32")
    if x11_or_wayland and not (os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")):
        return (
            f"MUJOCO_GL={requested!r} selects GLFW, which needs a display, and neither DISPLAY "
            "nor WAYLAND_DISPLAY is set; set MUJOCO_GL=egl (or osmesa) to render without one"
        )
    return _glfw_probe_failure(requested)


def _glfw_probe_failure(requested: str) -> str | None:
    """None if a GLFW context can be made in a subprocess, else why not."""
    command = [sys.executable, "-c", _GLFW_PROBE]
    env = dict(os.environ, MUJOCO_GL="glfw")
    try:
        done = subprocess.run(
            command, env=env, capture_output=True, text=True, timeout=_PROBE_TIMEOUT_S
        )
    except subprocess.TimeoutExpired:
        why = f"making a test context took more than {_PROBE_TIMEOUT_S:g} s"
    except OSError as exc:
        why = f"the test subprocess could not start: {exc}"
    else:
        if done.returncode == 0:
            return None
        lines = done.stdout.strip().splitlines()
        if lines:
            why = lines[-1]
        elif done.returncode < 0:
            why = f"the test subprocess was killed by signal {-done.returncode}"
        else:
            why = f"the test subprocess ended with status {done.returncode}"
    return (
        f"MUJOCO_GL={requested!r} selects GLFW, which cannot make a context here ({why}); "
        "set MUJOCO_GL=egl (or osmesa) to render without a display"
    )


def _finger_contacts_world(scene: Scene) -> tuple[np.ndarray, np.ndarray]:
    """Finger-object contacts now: positions (c, 3) float, m, world frame; fingers (c,) int."""
    d = scene.data
    pos, finger = [], []
    for i in range(d.ncon):
        g1, g2 = d.contact.geom[i]
        f1, f2 = scene.geom_finger[g1], scene.geom_finger[g2]
        r1, r2 = scene.geom_role[g1], scene.geom_role[g2]
        if (f1 >= 0 and r2 == GeomRole.OBJECT) or (f2 >= 0 and r1 == GeomRole.OBJECT):
            pos.append(d.contact.pos[i].copy())
            finger.append(int(f1 if f1 >= 0 else f2))
    if not pos:
        return np.zeros((0, 3)), np.zeros(0, dtype=int)
    return np.array(pos), np.array(finger, dtype=int)


def _geom_points_world(scene: Scene, g: int) -> np.ndarray:
    """(k, 3) float, m, world frame: points outlining geom ``g`` (not a plane)."""
    m, d = scene.model, scene.data
    size = m.geom_size[g]
    kind = m.geom_type[g]
    if kind == mujoco.mjtGeom.mjGEOM_MESH:
        mesh = m.geom_dataid[g]
        start, count = m.mesh_vertadr[mesh], m.mesh_vertnum[mesh]
        local = m.mesh_vert[start : start + count].astype(float)
    elif kind == mujoco.mjtGeom.mjGEOM_BOX:
        local = np.array(np.meshgrid([-1, 1], [-1, 1], [-1, 1])).reshape(3, -1).T * size
    else:  # sphere, cylinder, capsule: rings about the geom's z axis
        radius = size[0]
        half = 0.0 if kind == mujoco.mjtGeom.mjGEOM_SPHERE else size[1]
        angle = np.linspace(0, 2 * np.pi, 32, endpoint=False)
        ring = np.column_stack([radius * np.cos(angle), radius * np.sin(angle)])
        local = np.concatenate(
            [np.column_stack([ring, np.full(len(ring), z)]) for z in (-half, half)]
        )
    return local @ d.geom_xmat[g].reshape(3, 3).T + d.geom_xpos[g]


def _object_points_world(scene: Scene) -> list[np.ndarray]:
    """Points outlining each collision geom of the object, world frame (list of (k, 3), m)."""
    objects = np.flatnonzero(scene.geom_role == GeomRole.OBJECT).tolist()
    return [_geom_points_world(scene, g) for g in objects]


def _drawn_elements(scene: Scene, object_bottom: float) -> tuple[list[int], list[int]]:
    """The environment geoms seen from below: (translucent ones, see-through ones).

    See-through: planes (the clear table, a bin's floor) and supports (elements whose top is
    at most _SUPPORT_GAP above ``object_bottom``, the object's lowest z in m); the others (walls,
    boards, obstacles) are drawn translucent.
    """
    drawn, clear = [], []
    for g in np.flatnonzero(scene.geom_role == GeomRole.ENVIRONMENT).tolist():
        if scene.model.geom_type[g] == mujoco.mjtGeom.mjGEOM_PLANE:
            clear.append(g)
        elif _geom_points_world(scene, g)[:, 2].max() <= object_bottom + _SUPPORT_GAP:
            clear.append(g)
        else:
            drawn.append(g)
    return drawn, clear


def _look_up_camera(scene: Scene) -> mujoco.MjvCamera:
    """A free camera under the object, looking straight up, framing its footprint."""
    points = np.concatenate(_object_points_world(scene))
    centre = (points.min(axis=0) + points.max(axis=0)) / 2
    span = float(np.max(points.max(axis=0)[:2] - points.min(axis=0)[:2]))
    fovy = float(scene.model.vis.global_.fovy)
    camera = mujoco.MjvCamera()
    camera.type = mujoco.mjtCamera.mjCAMERA_FREE
    camera.lookat[:] = [centre[0], centre[1], points[:, 2].min()]
    camera.distance = max(_VIEW_MARGIN * span, 0.05) / (2 * np.tan(np.deg2rad(fovy) / 2))
    camera.azimuth = 90.0
    camera.elevation = 89.9  # positive elevation looks up; exactly 90 leaves "up" undefined
    return camera


def _add_marker(
    scene: mujoco.MjvScene,
    kind: mujoco.mjtGeom,
    size: ArrayLike,
    pos: ArrayLike,
    mat: ArrayLike,
    rgba: ArrayLike,
) -> None:
    """A marker geom of ``kind`` at ``pos`` (3,) m with rotation ``mat`` (3, 3), ``size`` (3,)
    m and colour ``rgba`` (4,) (the type, size, pos, mat and rgba of mjv_initGeom)."""
    if scene.ngeom >= scene.maxgeom:
        return  # a full scene drops markers rather than failing the picture
    mujoco.mjv_initGeom(
        scene.geoms[scene.ngeom],
        kind,
        np.asarray(size, dtype=float),
        np.asarray(pos, dtype=float),
        np.asarray(mat, dtype=float).reshape(-1),
        np.asarray(rgba, dtype=np.float32),
    )
    scene.ngeom += 1


def _render_gl(renderer: mujoco.Renderer, scene: Scene, marks: bool) -> np.ndarray:
    m = scene.model
    bottom = np.concatenate(_object_points_world(scene))[:, 2].min()
    drawn, clear = _drawn_elements(scene, bottom)
    saved = {g: m.geom_rgba[g].copy() for g in drawn + clear}
    try:
        for g in clear:
            m.geom_rgba[g, 3] = 0.0  # the clear table (and any other support)
        for g in drawn:
            m.geom_rgba[g, 3] = _ELEMENT_ALPHA
        renderer.update_scene(scene.data, camera=_look_up_camera(scene))
    finally:
        for g, rgba in saved.items():
            m.geom_rgba[g] = rgba
    view = renderer.scene
    view.flags[mujoco.mjtRndFlag.mjRND_SHADOW] = 0
    view.flags[mujoco.mjtRndFlag.mjRND_REFLECTION] = 0
    if marks:
        contacts, fingers = _finger_contacts_world(scene)
        eye = np.eye(3)
        # Below the object wherever it is now (on the table or lifted), so nothing hides them.
        mark_z = np.concatenate(_object_points_world(scene))[:, 2].min() - _MARK_GAP
        for point, finger in zip(contacts, fingers, strict=True):
            _add_marker(
                view,
                mujoco.mjtGeom.mjGEOM_SPHERE,
                [_DOT_RADIUS, 0, 0],
                [point[0], point[1], mark_z],
                eye,
                FINGER_COLOURS[finger % len(FINGER_COLOURS)],
            )
        com = scene.data.xipos[scene.object_body]
        for bar in ([_CROSS_HALF, 0.0015, 0.0005], [0.0015, _CROSS_HALF, 0.0005]):
            _add_marker(
                view, mujoco.mjtGeom.mjGEOM_BOX, bar, [com[0], com[1], mark_z], eye, _COM_COLOUR
            )
    return renderer.render().copy()


def fallback_bottom_view(
    scene: Scene, *, width: int = 320, height: int = 320, marks: bool = True
) -> np.ndarray:
    """A matplotlib drawing of the view from below: (height, width, 3) uint8.

    The object's footprint (each collision geom's convex outline projected on the table),
    the finger-object contacts (dots coloured as :data:`FINGER_COLOURS`) and the centre of mass
    (a cross). Oriented as the rendered view: world +x to the right, +y down.
    """
    import matplotlib

    matplotlib.use("Agg", force=False)
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure
    from matplotlib.patches import Polygon
    from scipy.spatial import ConvexHull, QhullError

    dpi = 100
    figure = Figure(figsize=(width / dpi, height / dpi), dpi=dpi, facecolor="black")
    canvas = FigureCanvasAgg(figure)
    axes = figure.add_axes((0, 0, 1, 1))
    axes.set_facecolor("black")
    points = _object_points_world(scene)
    drawn, _ = _drawn_elements(scene, np.concatenate(points)[:, 2].min())
    outlines: list[tuple[np.ndarray, tuple[float, ...], float]] = [
        (_geom_points_world(scene, g), _ELEMENT_COLOUR, _ELEMENT_ALPHA) for g in drawn
    ]
    outlines += [(outline, (0.8, 0.55, 0.3), 1.0) for outline in points]  # the object on top
    for outline, colour, alpha in outlines:
        xy = outline[:, :2]
        try:
            xy = xy[ConvexHull(xy).vertices]
        except QhullError:  # a degenerate (flat-on-edge) geom: draw nothing for it
            continue
        axes.add_patch(Polygon(xy, closed=True, facecolor=colour, alpha=alpha, edgecolor="none"))
    everything = np.concatenate(points)[:, :2]
    centre = (everything.min(axis=0) + everything.max(axis=0)) / 2
    half = max(_VIEW_MARGIN * float(np.max(np.ptp(everything, axis=0))) / 2, 0.025)
    if marks:
        contacts, fingers = _finger_contacts_world(scene)
        for point, finger in zip(contacts, fingers, strict=True):
            colour = FINGER_COLOURS[finger % len(FINGER_COLOURS)]
            axes.plot(point[0], point[1], "o", color=colour, markersize=5)
        com = scene.data.xipos[scene.object_body]
        axes.plot(com[0], com[1], "+", color="white", markersize=12, markeredgewidth=2)
    axes.set_xlim(centre[0] - half, centre[0] + half)
    axes.set_ylim(centre[1] + half * height / width, centre[1] - half * height / width)  # +y down
    axes.set_aspect("equal", adjustable="datalim")
    axes.axis("off")
    canvas.draw()
    rgba = np.asarray(canvas.buffer_rgba())
    return np.ascontiguousarray(rgba[:height, :width, :3], dtype=np.uint8)
