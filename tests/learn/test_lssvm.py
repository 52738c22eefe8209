"""LS-SVM regression of seed 002: batch fit, online updates, leave-one-out, k-fold, files."""

from __future__ import annotations

import json

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from numpy.testing import assert_allclose
from sklearn.base import clone
from sklearn.exceptions import NotFittedError
from sklearn.utils.estimator_checks import parametrize_with_checks

from grasplens.errors import LearnError
from grasplens.learn import LSSVMRegressor
from grasplens.learn.lssvm import FORMAT, rbf_kernel

GAMMA, SIGMA = 50.0, 0.03


def two_peaks(c: np.ndarray) -> np.ndarray:
    """A curvature-to-success curve shaped like seed 002's Fig. 4: low at both ends, two peaks."""
    return (
        0.2 + 0.6 * np.exp(-(((c - 0.08) / 0.025) ** 2)) + 0.7 * np.exp(-(((c - 0.22) / 0.03) ** 2))
    )


@pytest.fixture(scope="module")
def sample() -> tuple[np.ndarray, np.ndarray]:
    rng = np.random.default_rng(7)
    c = rng.uniform(0.0, 1.0 / 3.0, 100)
    return c, two_peaks(c) + rng.normal(0.0, 0.03, c.size)


def dual_matrix(X: np.ndarray, gamma: float, sigma: float) -> np.ndarray:
    """The (n+1) system [[0, 1ᵀ], [1, K + I/γ]], built independently of the module."""
    n = X.shape[0]
    A = np.zeros((n + 1, n + 1))
    A[0, 1:] = A[1:, 0] = 1.0
    sq = ((X[:, None, :] - X[None, :, :]) ** 2).sum(-1)
    A[1:, 1:] = np.exp(-sq / (2 * sigma**2)) + np.eye(n) / gamma
    return A


# ---------------------------------------------------------------- the solution


def test_fit_satisfies_the_dual_system(sample):
    c, y = sample
    model = LSSVMRegressor(gamma=GAMMA, sigma=SIGMA).fit(c, y)
    A = dual_matrix(c.reshape(-1, 1), GAMMA, SIGMA)
    residual = A @ np.r_[model.intercept_, model.alpha_] - np.r_[0.0, y]
    assert np.abs(residual).max() < 1e-9
    assert abs(model.alpha_.sum()) < 1e-9  # the first row: 1ᵀα = 0
    # ... and predicting the training points gives y - α/γ (the other rows)
    assert_allclose(model.predict(c), y - model.alpha_ / GAMMA, atol=1e-9)


def test_rbf_kernel_is_the_documented_formula():
    a, b = np.array([[0.0, 0.0]]), np.array([[0.3, 0.4]])
    assert_allclose(rbf_kernel(a, b, 0.5), [[np.exp(-0.25 / 0.5)]], rtol=1e-15)


def test_updates_equal_a_batch_fit(sample):
    c, y = sample
    model = LSSVMRegressor(gamma=GAMMA, sigma=SIGMA).fit(c[:10], y[:10])
    for ci, yi in zip(c[10:], y[10:], strict=True):
        assert model.update(ci, yi) is model
    batch = LSSVMRegressor(gamma=GAMMA, sigma=SIGMA).fit(c, y)
    assert_allclose(model.alpha_, batch.alpha_, rtol=0, atol=1e-8)
    assert abs(model.intercept_ - batch.intercept_) < 1e-8
    grid = np.linspace(0, 1 / 3, 200)
    assert_allclose(model.predict(grid), batch.predict(grid), rtol=0, atol=1e-8)
    assert_allclose(model.loo_mse(), batch.loo_mse(), rtol=1e-8)


def test_updates_from_nothing_equal_a_batch_fit_in_two_dimensions():
    rng = np.random.default_rng(3)
    X, y = rng.normal(size=(40, 2)), rng.normal(size=40)
    model = LSSVMRegressor(gamma=5.0, sigma=0.8)
    for xi, yi in zip(X, y, strict=True):
        model.update(xi, yi)
    batch = LSSVMRegressor(gamma=5.0, sigma=0.8).fit(X, y)
    assert_allclose(model.alpha_, batch.alpha_, rtol=0, atol=1e-8)
    assert abs(model.intercept_ - batch.intercept_) < 1e-8
    assert model.n_features_in_ == 2 and model.X_fit_.shape == (40, 2)


@pytest.mark.parametrize("gamma", [1e8, 1e10])
@pytest.mark.parametrize("spacing", [1e-3, 1e-5, 1e-7])
def test_updates_stay_as_accurate_as_a_fit_when_h_is_ill_conditioned(gamma, spacing):
    # 30 points close together with a large gamma: cond(H) ~ 30·gamma. Bordering the explicit
    # inverse alone leaves dual residuals of 1 to 14 here; the update's check refits instead.
    X, y = spacing * np.arange(30.0), (np.arange(30) % 2).astype(float)
    model = LSSVMRegressor(gamma=gamma, sigma=1.0)
    for xi, yi in zip(X, y, strict=True):
        model.update(xi, yi)
    batch = LSSVMRegressor(gamma=gamma, sigma=1.0).fit(X, y)
    A = dual_matrix(X.reshape(-1, 1), gamma, 1.0)

    def residual(m: LSSVMRegressor) -> float:
        return float(np.abs(A @ np.r_[m.intercept_, m.alpha_] - np.r_[0.0, y]).max())

    assert residual(model) <= 10 * residual(batch) + 1e-12


# ---------------------------------------------------------------- validation


def test_loo_mse_equals_brute_force_refits(sample):
    c, y = sample[0][:40], sample[1][:40]
    model = LSSVMRegressor(gamma=GAMMA, sigma=SIGMA).fit(c, y)
    brute = np.array(
        [
            y[i] - clone(model).fit(np.delete(c, i), np.delete(y, i)).predict(c[i : i + 1])[0]
            for i in range(c.size)
        ]
    )
    assert_allclose(model.loo_residuals(), brute, rtol=1e-7, atol=1e-10)
    assert_allclose(model.loo_mse(), np.mean(brute**2), rtol=1e-7)


@settings(max_examples=25, deadline=None)
@given(
    n=st.integers(2, 12),
    gamma=st.floats(0.1, 100.0),
    sigma=st.floats(0.2, 3.0),
    seed=st.integers(0, 2**16),
)
def test_loo_closed_form_matches_refits_on_random_data(n, gamma, sigma, seed):
    rng = np.random.default_rng(seed)
    X, y = rng.normal(size=(n, 2)), rng.normal(size=n)
    model = LSSVMRegressor(gamma=gamma, sigma=sigma).fit(X, y)
    keep = np.ones(n, dtype=bool)
    brute = []
    for i in range(n):
        keep[i] = False
        brute.append(y[i] - clone(model).fit(X[keep], y[keep]).predict(X[i : i + 1])[0])
        keep[i] = True
    assert_allclose(model.loo_residuals(), brute, rtol=1e-6, atol=1e-9)


def test_two_peaked_curvature_curve_is_learned(sample):
    c, y = sample
    model = LSSVMRegressor(gamma=GAMMA, sigma=SIGMA).fit(c, y)
    grid = np.linspace(0.0, 1.0 / 3.0, 300)
    fitted = model.predict(grid)
    assert np.mean((fitted - two_peaks(grid)) ** 2) < 1e-3
    # The learned peaks sit where the true ones are, and the learned curve is low at both ends.
    low, high = grid < 0.15, grid >= 0.15
    assert abs(grid[low][np.argmax(fitted[low])] - 0.08) < 0.01
    assert abs(grid[high][np.argmax(fitted[high])] - 0.22) < 0.01
    assert fitted[0] < 0.35 and fitted[-1] < 0.35
    # noise variance is 9e-4: held-out errors are about the noise
    assert model.loo_mse() < 2e-3 and model.kfold_mse(c, y, k=5, seed=0) < 2e-3


def test_kfold_mse_is_deterministic_for_a_seed_and_leaves_the_model_alone(sample):
    c, y = sample
    model = LSSVMRegressor(gamma=GAMMA, sigma=SIGMA).fit(c[:20], y[:20])
    alpha = model.alpha_.copy()
    first = model.kfold_mse(c, y, k=5, seed=11)
    assert model.kfold_mse(c, y, k=5, seed=11) == first
    assert model.kfold_mse(c, y, k=5, seed=12) != first
    assert_allclose(model.alpha_, alpha, rtol=0, atol=0)
    assert model.X_fit_.shape == (20, 1)
    # With k = n, k-fold is leave-one-out.
    small = LSSVMRegressor(gamma=GAMMA, sigma=SIGMA).fit(c[:15], y[:15])
    assert_allclose(small.kfold_mse(c[:15], y[:15], k=15, seed=0), small.loo_mse(), rtol=1e-8)


# ---------------------------------------------------------------- errors


@pytest.mark.parametrize("name", ["gamma", "sigma"])
@pytest.mark.parametrize("value", [0.0, -1.0, float("nan"), float("inf"), "wide"])
def test_nonpositive_hyperparameters_are_refused(name, value):
    with pytest.raises(LearnError, match=f"{name}=.*expected a finite number > 0"):
        LSSVMRegressor(**{name: value}).fit([0.1, 0.2], [0.0, 1.0])


@pytest.mark.parametrize("bad", [np.nan, np.inf])
def test_non_finite_inputs_are_refused(bad):
    model = LSSVMRegressor()
    with pytest.raises(LearnError, match=r"X has a non-finite value .* at index \(1, 0\)"):
        model.fit([0.1, bad, 0.3], [0.0, 1.0, 0.0])
    with pytest.raises(LearnError, match=r"y has a non-finite value .* at index \(2,\)"):
        model.fit([0.1, 0.2, 0.3], [0.0, 1.0, bad])
    model.fit([0.1, 0.2, 0.3], [0.0, 1.0, 0.0])
    with pytest.raises(LearnError, match="x has a non-finite value"):
        model.update(bad, 1.0)
    with pytest.raises(LearnError, match="y has a non-finite value"):
        model.update(0.4, bad)
    with pytest.raises(LearnError, match="X has a non-finite value"):
        model.predict([0.1, bad])


def test_predict_before_fit_is_refused():
    model = LSSVMRegressor()
    for call in (lambda: model.predict([0.1]), model.loo_mse, model.to_dict):
        with pytest.raises(LearnError, match="not fitted yet; call fit") as info:
            call()
        assert isinstance(info.value, NotFittedError)


def test_wrong_dimensions_are_refused():
    model = LSSVMRegressor().fit(np.zeros((3, 2)) + [[0], [1], [2]], [0.0, 1.0, 0.0])
    with pytest.raises(LearnError, match="X has 3 features, but LSSVMRegressor is expecting 2"):
        model.predict(np.zeros((4, 3)))
    with pytest.raises(LearnError, match=r"shape \(2,\) is read as 2 samples of one feature"):
        model.predict([0.1, 0.2])
    with pytest.raises(LearnError, match=r"update takes one sample; x has shape \(3,\)"):
        model.update([0.1, 0.2, 0.3], 1.0)
    with pytest.raises(LearnError, match=r"X has 3 dimensions \(shape \(2, 2, 1\)\)"):
        LSSVMRegressor().fit(np.zeros((2, 2, 1)), [0.0, 1.0])
    with pytest.raises(LearnError, match=r"y has shape \(2,\); expected \(3,\)"):
        LSSVMRegressor().fit([0.1, 0.2, 0.3], [0.0, 1.0])
    with pytest.raises(LearnError, match="not a rectangular array"):
        LSSVMRegressor().fit([[0.1, 0.2], [0.3]], [0.0, 1.0])
    with pytest.raises(LearnError, match="y cannot be read as numbers"):
        LSSVMRegressor().fit([0.1, 0.2], ["a", "b"])
    with pytest.raises(LearnError, match="update's x cannot be read as numbers"):
        LSSVMRegressor().update("wide", 1.0)
    with pytest.raises(LearnError, match="X is None"):
        LSSVMRegressor().fit(None, [1.0])


def test_loo_needs_two_samples():
    with pytest.raises(LearnError, match="at least 2 samples; the model has 1"):
        LSSVMRegressor().fit([0.1], [1.0]).loo_mse()


@pytest.mark.parametrize("k", [1, 11, 2.5, True])
def test_bad_fold_counts_are_refused(k):
    X, y = np.linspace(0, 1, 10), np.zeros(10)
    with pytest.raises(LearnError, match=rf"k={k!r} folds for 10 samples"):
        LSSVMRegressor().kfold_mse(X, y, k=k)


def test_an_unfactorable_system_names_gamma():
    with pytest.raises(LearnError, match="not numerically positive definite for gamma=1e"):
        LSSVMRegressor(gamma=1e300).fit([0.1, 0.1], [0.0, 1.0])


# ---------------------------------------------------------------- files


def test_to_dict_round_trips_through_json(sample):
    c, y = sample
    model = LSSVMRegressor(gamma=GAMMA, sigma=SIGMA).fit(c[:30], y[:30]).update(c[30], y[30])
    data = json.loads(json.dumps(model.to_dict()))
    assert data["format"] == FORMAT
    loaded = LSSVMRegressor.from_dict(data)
    assert loaded.get_params() == model.get_params()
    assert_allclose(loaded.predict(c), model.predict(c), rtol=0, atol=1e-10)
    loaded.update(c[31], y[31])  # a loaded model keeps learning
    assert loaded.X_fit_.shape == (32, 1)


def test_from_dict_refuses_bad_files(sample):
    c, y = sample
    good = LSSVMRegressor(gamma=GAMMA, sigma=SIGMA).fit(c[:10], y[:10]).to_dict()
    cases = [
        ({**good, "format": "pickle"}, "format 'pickle', expected"),
        ({k: v for k, v in good.items() if k != "alpha"}, r"lacks the keys \['alpha'\]"),
        ({**good, "y": good["y"][:-1]}, r"'y' has shape \(9,\); expected \(10,\)"),
        ({**good, "alpha": [good["alpha"]]}, r"'alpha' has shape \(1, 10\); expected 1 dim"),
        ({**good, "X": good["y"]}, r"'X' has shape \(10,\); expected 2 dimensions"),
        ({**good, "b": "zero"}, "'b' is not numeric"),
        ({**good, "b": good["b"] + 0.1}, "differ by 0.1 from the solution"),
        ({**good, "sigma": -1.0}, "sigma=-1.0 is invalid"),
    ]
    for data, message in cases:
        with pytest.raises(LearnError, match=message):
            LSSVMRegressor.from_dict(data)
    with pytest.raises(LearnError, match="format 'list'"):
        LSSVMRegressor.from_dict([])  # type: ignore[arg-type]


# ---------------------------------------------------------------- scikit-learn


@parametrize_with_checks(
    [LSSVMRegressor()],
    expected_failed_checks=lambda est: {
        "check_fit1d": "by design X of shape (n,) is n samples of one feature (curvature)",
        "check_dtype_object": "non-numeric X raises LearnError (a ValueError), not TypeError",
    },
)
def test_sklearn_estimator_contract(estimator, check):
    check(estimator)


def test_load_lssvm_refuses_more_samples_than_the_refit_can_hold_before_refitting(tmp_path):
    from grasplens.learn.lssvm import FORMAT, MAX_SAMPLES, load_lssvm

    n = MAX_SAMPLES + 1
    doc = {"format": FORMAT, "gamma": 1.0, "sigma": 1.0, "X": [[0.0]] * n, "y": [0.0] * n,
           "alpha": [0.0] * n, "b": 0.0}  # fmt: skip
    path = tmp_path / "lssvm.json"
    path.write_text(json.dumps(doc))
    with pytest.raises(LearnError, match=rf"'{path}': .* has 20,001 samples; expected at most"):
        load_lssvm(path)  # refused before the 20,001 x 20,001 system is built


def test_load_lssvm_refuses_a_file_beyond_its_size_limit_unread(tmp_path, monkeypatch):
    import grasplens.learn.lssvm as lssvm

    monkeypatch.setattr(lssvm, "MAX_LSSVM_JSON_BYTES", 10)
    path = tmp_path / "lssvm.json"
    path.write_text("[" * 20)
    with pytest.raises(LearnError, match=r"LS-SVM model '.*' is 20 bytes; expected at most 10"):
        lssvm.load_lssvm(path)
