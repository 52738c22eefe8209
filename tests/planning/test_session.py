"""The learning protocol: a tiny seeded session end to end, the online LS-SVM equal to a batch
fit, the same seed giving the same session, and the configuration's errors."""

from __future__ import annotations

import os
import time

os.environ.setdefault("MUJOCO_GL", "egl")

import numpy as np  # noqa: E402
import pytest  # noqa: E402

from grasplens.errors import ConfigError  # noqa: E402
from grasplens.learn.lssvm import LSSVMRegressor  # noqa: E402
from grasplens.planning.session import (  # noqa: E402
    PAPER,
    SessionConfig,
    run_session,
    standing_context,
)

TINY = dict(objects=("cylinder:0.03x0.20", "mug"), views=2, seed=3)


def _tiny(**overrides):
    return SessionConfig.scaled(1, **{**TINY, **overrides})


@pytest.fixture(scope="module")
def session():
    start = time.perf_counter()
    result = run_session(_tiny())
    return result, time.perf_counter() - start


def test_a_tiny_session_runs_every_phase_quickly(session):
    result, seconds = session
    assert seconds < 20
    phases = [g.phase for g in result.grasps]
    assert phases == ["explore"] * 5 + ["low", "peak"] + ["overall"] * 2
    summary = result.summary()
    assert summary["paper"] == PAPER
    assert set(summary["overall_per_object"]) == set(TINY["objects"])
    for g in result.grasps:
        assert g.outcome == "unreachable" or len(g.tcp_pos) == 3


def test_the_online_model_equals_a_batch_fit_on_the_executed_grasps(session):
    result, _ = session
    executed = [g for g in result.grasps if g.outcome != "unreachable"]
    x = np.array([[g.curvature] for g in executed])
    y = np.array([float(g.lifted) for g in executed])
    np.testing.assert_allclose(result.model.X_fit_, x, rtol=0, atol=0)
    batch = LSSVMRegressor(gamma=result.config.gamma, sigma=result.config.sigma).fit(x, y)
    grid = np.linspace(0.0, 0.1, 50).reshape(-1, 1)
    np.testing.assert_allclose(result.model.predict(grid), batch.predict(grid), atol=1e-8)
    np.testing.assert_allclose(result.model.alpha_, batch.alpha_, atol=1e-8)


def test_the_prediction_recorded_is_the_model_before_the_grasp(session):
    result, _ = session
    executed = [g for g in result.grasps if g.outcome != "unreachable"]
    assert np.isnan(executed[0].predicted)
    k = 3  # the 4th grasp was predicted by a model of the first three
    model = LSSVMRegressor(gamma=result.config.gamma, sigma=result.config.sigma).fit(
        [[g.curvature] for g in executed[:k]], [float(g.lifted) for g in executed[:k]]
    )
    assert executed[k].predicted == pytest.approx(
        float(model.predict([[executed[k].curvature]])[0]), abs=1e-9
    )


def test_the_same_seed_gives_the_same_session_and_another_seed_another(session):
    result, _ = session
    again = run_session(_tiny())
    a, b = result.to_dict(), again.to_dict()
    a.pop("seconds"), b.pop("seconds")
    assert a == b
    other = run_session(_tiny(seed=4, exploratory=2, session=0, overall=0))
    assert [g.curvature for g in other.grasps] != [g.curvature for g in result.grasps[:2]]


def test_session_json_is_plain_values(session):
    import json

    result, _ = session
    text = json.dumps(result.to_dict(), allow_nan=False)
    assert '"grasps"' in text and '"curve"' in text


def test_objects_stand_on_their_tallest_resting_pose():
    _, context, k = standing_context("mug")
    assert context.name == f"table:{k}"
    _, _, k_bottle = standing_context("cylinder:0.03x0.20")
    assert k_bottle == 0  # a tall cylinder stands in its most probable pose


def test_a_session_object_must_be_a_builtin():
    with pytest.raises(ConfigError, match="not a built-in"):
        standing_context("path/to/thing.obj")


@pytest.mark.parametrize(
    ("field", "value"),
    [("exploratory", 1), ("session", -1), ("views", 0), ("m", 0), ("max_tries", 0),
     ("share", 0.0), ("objects", ()), ("gamma", 0.0), ("sigma", float("nan")),
     ("sigma", -0.01), ("palm", (0.0, 0.03)), ("palm", (0.03,))],
)  # fmt: skip
def test_session_config_rejects_bad_values(field, value):
    with pytest.raises(ConfigError, match=field):
        SessionConfig(**{field: value})


@pytest.mark.parametrize("trials", [0, -1, True, 2.0])
def test_scaled_rejects_bad_trials(trials):
    with pytest.raises(ConfigError, match="trials"):
        SessionConfig.scaled(trials)


def test_scaled_twenty_is_the_papers_protocol():
    config = SessionConfig.scaled(20)
    assert (config.exploratory, config.session, config.overall) == (100, 20, 20)
    assert config == SessionConfig()


def test_a_view_without_a_palm_sized_region_is_an_error_naming_the_palm():
    from grasplens.errors import PlanningError

    with pytest.raises(PlanningError, match="palm"):
        run_session(_tiny(palm=(0.5, 0.5), exploratory=2, session=0, overall=0))


def test_session_config_rejects_an_object_that_is_not_a_builtin():
    with pytest.raises(ConfigError, match="'teapot' is not a built-in"):
        SessionConfig(test_object="teapot")


@pytest.mark.parametrize(
    ("field", "spec"), [("objects", ("box:abc",)), ("test_object", "cylinder:0.03"),
                        ("objects", ("sphere:-1",))],
)  # fmt: skip
def test_a_builtin_with_a_bad_size_is_refused_by_the_config_before_any_rendering(field, spec):
    with pytest.raises(ConfigError, match=r"session object: object spec '.*' (is not valid|has a)"):
        SessionConfig(**{field: spec})
