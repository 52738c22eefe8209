"""The view from below: an image of the requested size, a fallback without GL, no leaked context."""

from __future__ import annotations

import os
import subprocess
import sys
import textwrap

os.environ.setdefault("MUJOCO_GL", "egl")  # effective only if mujoco is not imported yet

import matplotlib.image
import mujoco  # noqa: E402
import numpy as np
import pytest

from grasplens.geometry.se3 import SE3
from grasplens.grippers.soft_hand import SOFT_HAND
from grasplens.objects import load_object
from grasplens.sim import build_scene, parse_context, render, run_trial
from grasplens.sim.render import (
    RenderFallbackWarning,
    bottom_view,
    fallback_bottom_view,
    render_bottom_view,
)


@pytest.fixture(scope="module")
def grasped():
    """A star held by the soft hand after a successful trial (the state a picture is taken of)."""
    obj = load_object("star")
    scene = build_scene(obj, SOFT_HAND, parse_context("table:0"))
    result = run_trial(scene, SE3((0.0, 0.0, -0.0024), (0.0, 1.0, 0.0, 0.0)), "open")
    assert result.outcome == "success"
    return scene


def _not_blank(image: np.ndarray) -> bool:
    return image.std() > 5 and len(np.unique(image.reshape(-1, 3), axis=0)) > 10


def test_fallback_draws_footprint_contacts_and_centre(grasped):
    image = fallback_bottom_view(grasped, width=200, height=160)
    assert image.shape == (160, 200, 3) and image.dtype == np.uint8
    assert _not_blank(image)
    for colour in render.FINGER_COLOURS[:3]:  # one dot colour per finger
        target = np.round(np.array(colour[:3]) * 255)
        assert (np.abs(image.astype(int) - target).max(axis=2) < 30).any()
    plain = fallback_bottom_view(grasped, width=200, height=160, marks=False)
    assert not np.array_equal(plain, image)


def test_without_gl_the_fallback_is_used(grasped, monkeypatch):
    def no_gl(*args, **kwargs):
        raise RuntimeError("no EGL display")

    monkeypatch.setattr(render.mujoco, "Renderer", no_gl)
    with pytest.warns(RenderFallbackWarning, match="drawn with matplotlib .*: .*no EGL display"):
        view = bottom_view(grasped, width=96, height=64)
    assert view.backend == "matplotlib" and "no EGL display" in view.reason
    assert view.image.shape == (64, 96, 3) and _not_blank(view.image)
    with pytest.warns(RenderFallbackWarning):
        assert render_bottom_view(grasped, width=96, height=64).shape == (64, 96, 3)


@pytest.mark.needs_gl
def test_rendered_view_has_the_size_and_closes_its_context(grasped, monkeypatch):
    closed = []
    real_close = mujoco.Renderer.close

    def counting_close(self):
        closed.append(1)  # no reference kept: the renderer must die here
        real_close(self)

    monkeypatch.setattr(mujoco.Renderer, "close", counting_close)
    table = mujoco.mj_name2id(grasped.model, mujoco.mjtObj.mjOBJ_GEOM, "table")
    rgba = grasped.model.geom_rgba[table].copy()
    view = bottom_view(grasped, width=160, height=120)
    assert view.backend == "mujoco" and view.reason is None
    assert view.image.shape == (120, 160, 3) and view.image.dtype == np.uint8
    assert _not_blank(view.image)
    assert closed  # closed by bottom_view (MuJoCo's __del__ may close it once more)
    n_closed = len(closed)
    np.testing.assert_array_equal(grasped.model.geom_rgba[table], rgba)  # table restored
    plain = bottom_view(grasped, width=160, height=120, marks=False).image
    assert not np.array_equal(plain, view.image)  # the marks are drawn
    assert len(closed) > n_closed


def test_renderer_is_closed_even_when_rendering_fails(grasped, monkeypatch):
    closed = []

    class Broken:
        def __init__(self, *args, **kwargs):
            pass

        def update_scene(self, *args, **kwargs):
            raise RuntimeError("render failed")

        def close(self):
            closed.append(True)

    monkeypatch.setattr(render.mujoco, "Renderer", Broken)
    table = mujoco.mj_name2id(grasped.model, mujoco.mjtObj.mjOBJ_GEOM, "table")
    rgba = grasped.model.geom_rgba[table].copy()
    with pytest.raises(RuntimeError, match="render failed"):
        bottom_view(grasped)
    assert closed == [True]
    np.testing.assert_array_equal(grasped.model.geom_rgba[table], rgba)


# Two pictures, as `grasplens explain` takes (query and alternative), then one PNG written: with
# GLFW and no usable display MuJoCo used to abort (SIGABRT) at the second renderer.
_EXPLAIN_LIKE = textwrap.dedent(
    """
    import sys
    import matplotlib.image
    import numpy as np
    from grasplens.grippers.soft_hand import SOFT_HAND
    from grasplens.objects import load_object
    from grasplens.sim import build_scene, parse_context, render
    if len(sys.argv) > 2:  # pretend the GLFW check passed: exercise the in-process failure
        render._glfw_probe_failure = lambda requested: None
    scene = build_scene(load_object("box"), SOFT_HAND, parse_context("table:0"))
    views = [render.bottom_view(scene, width=64, height=48) for _ in range(2)]
    print([v.backend for v in views])
    matplotlib.image.imsave(sys.argv[1], np.hstack([v.image for v in views]))
    """
)


def _run_without_usable_display(tmp_path, display: str | None, *args: str):
    env = {k: v for k, v in os.environ.items() if k not in ("DISPLAY", "WAYLAND_DISPLAY")}
    env["MUJOCO_GL"] = "glfw"
    if display is not None:
        env["DISPLAY"] = display
    png = tmp_path / "view.png"
    done = subprocess.run(
        [sys.executable, "-c", _EXPLAIN_LIKE, str(png), *args],
        env=env,
        capture_output=True,
        text=True,
        timeout=300,
    )
    return done, png


def _assert_fallback_pictures(done, png, reason: str):
    assert done.returncode == 0, done.stderr[-2000:]  # not -6 (SIGABRT)
    assert done.stdout.strip() == "['matplotlib', 'matplotlib']"
    image = matplotlib.image.imread(png)
    assert image.shape[:2] == (48, 128)
    assert done.stderr.count("RenderFallbackWarning") == 1  # one notice, not one per picture
    assert reason in done.stderr


def test_glfw_without_a_display_draws_the_fallback_instead_of_aborting(tmp_path):
    done, png = _run_without_usable_display(tmp_path, None)
    _assert_fallback_pictures(
        done, png, "MUJOCO_GL='glfw' selects GLFW, which needs a display, and neither DISPLAY"
    )
    assert "GLFWError" not in done.stderr  # GLFW was never started


def test_glfw_with_an_unreachable_display_is_checked_in_a_subprocess_first(tmp_path):
    done, png = _run_without_usable_display(tmp_path, ":4321")  # no X server there
    _assert_fallback_pictures(done, png, "GLFW, which cannot make a context here")
    assert "Failed to open display :4321" in done.stderr  # GLFW's reason, from the check
    assert "GLFWError" not in done.stderr  # the check's GLFW messages stay in its subprocess


def test_after_a_failed_context_mujoco_is_not_tried_again_in_the_process(tmp_path):
    done, png = _run_without_usable_display(tmp_path, ":4321", "skip-the-check")
    _assert_fallback_pictures(done, png, "FatalError")
