"""Suite-wide setup: fixed property-test examples, and the convex-decomposition cache kept out of
the user's home folder.

Property tests draw the same examples on every run (CI included) and have no per-example time
limit, so a slow or busy machine cannot fail them. ``HYPOTHESIS_PROFILE=explore`` draws new
examples each run, and more of them, to hunt for failures locally.
"""

from __future__ import annotations

import os

import pytest
from hypothesis import settings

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
