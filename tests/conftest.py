"""Suite-wide setup: fixed property-test examples, the convex-decomposition cache kept out of
the user's home folder, the ``needs_gl`` mark (skipped, with the reason, where MuJoCo cannot
make an offscreen OpenGL context) and the ``torch`` fixture (skipped, saying how to install it,
where PyTorch is not: ``make setup`` leaves the extras out, ``make setup-all`` adds them).

Property tests draw the same examples on every run (CI included) and have no per-example time
limit, so a slow or busy machine cannot fail them. ``HYPOTHESIS_PROFILE=explore`` draws new
examples each run, and more of them, to hunt for failures locally.
"""

from __future__ import annotations

import functools
import os

import pytest
from hypothesis import settings

# Offscreen rendering without a display; MuJoCo reads this when it is first imported.
os.environ.setdefault("MUJOCO_GL", "egl")

settings.register_profile("fixed", derandomize=True, deadline=None, database=None)
settings.register_profile("explore", deadline=None, max_examples=500)
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "fixed"))


@pytest.fixture(autouse=True, scope="session")
def _private_cache(tmp_path_factory):
    # Worker processes inherit the environment, so they use the same private cache.
    mp = pytest.MonkeyPatch()
    mp.setenv("GRASPLENS_CACHE_DIR", str(tmp_path_factory.mktemp("convex-cache")))
    yield
    mp.undo()


@pytest.fixture(scope="session")
def torch():
    """PyTorch, for the tests of the neural-network predictor; they skip without it."""
    return pytest.importorskip(
        "torch", reason="needs PyTorch (the nn extra): make setup-all, or pip install -e '.[nn]'"
    )


@functools.cache
def gl_available() -> bool:
    """Whether MuJoCo can make an offscreen OpenGL context here (one tiny renderer)."""
    import mujoco

    try:
        mujoco.Renderer(mujoco.MjModel.from_xml_string("<mujoco/>"), 8, 8).close()
    except Exception:
        return False
    return True


def pytest_configure(config):
    config.addinivalue_line(
        "markers", "needs_gl: renders with MuJoCo; skipped where no OpenGL context can be made"
    )


def pytest_collection_modifyitems(config, items):
    marked = [item for item in items if item.get_closest_marker("needs_gl")]
    if marked and not gl_available():
        skip = pytest.mark.skip(reason="no OpenGL context (set MUJOCO_GL=egl)")
        for item in marked:
            item.add_marker(skip)
