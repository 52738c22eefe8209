"""Models by name: each has predict_proba, the SVC is scaled, unknown names fail clearly."""

from __future__ import annotations

import numpy as np
import pytest
from sklearn.pipeline import Pipeline

from grasplens.errors import LearnError
from grasplens.learn.models import MODELS, make_model


@pytest.mark.parametrize("name", sorted(MODELS))
def test_every_model_fits_and_gives_probabilities(name):
    rng = np.random.default_rng(0)
    X = rng.random((40, 2))
    y = (X.sum(axis=1) > 1.0).astype(int)
    model = make_model(name, random_state=0).fit(X, y)
    proba = model.predict_proba(X)
    assert proba.shape == (40, 2)
    np.testing.assert_allclose(proba.sum(axis=1), 1.0, atol=1e-9)


def test_svc_is_scaled_and_seeded():
    model = make_model("svc", random_state=7)
    assert isinstance(model, Pipeline) and model.steps[0][0] == "scale"
    assert model.get_params()["svc__estimator__random_state"] == 7


def test_unknown_model_lists_the_names():
    with pytest.raises(LearnError, match=r"unknown model 'knn'.*'dt'.*'rf'.*'svc'.*'threshold'"):
        make_model("knn")
