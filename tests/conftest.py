"""Suite-wide setup: keep the convex-decomposition cache out of the user's home folder."""

from __future__ import annotations

import pytest


@pytest.fixture(autouse=True, scope="session")
def _private_cache(tmp_path_factory):
    # Worker processes inherit the environment, so they use the same private cache.
    mp = pytest.MonkeyPatch()
    mp.setenv("GRASPLENS_CACHE_DIR", str(tmp_path_factory.mktemp("convex-cache")))
    yield
    mp.undo()
