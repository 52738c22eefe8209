"""Least-squares SVM regression with an RBF kernel, updated online one sample at a time (seed 002).

Seed 002 learns v(p), the map from a surface point's curvature to grasp success, with an LS-SVM
(Suykens & Vandewalle, Neural Processing Letters 9, 1999) and updates it after every executed
grasp. Training solves the dual system

    [[0, 1ᵀ], [1, H]] · [b; α] = [0; y],    H = K + I/γ,   K_ij = exp(-‖x_i - x_j‖² / (2σ²)),

by the standard reduction (H is symmetric positive definite, so it is factored by Cholesky):
η = H⁻¹1, ν = H⁻¹y, b = 1ᵀν / 1ᵀη, α = ν - b·η. The model keeps H⁻¹, so one new sample borders
H and its inverse is updated through the Schur complement in O(n²) instead of an O(n³) refit;
the same H⁻¹ gives the exact leave-one-out residuals in closed form (Cawley & Talbot). Not for
large n (memory and time grow as n² per update), not a classifier, no sparse approximation.
"""

from __future__ import annotations

import warnings
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
import scipy.linalg
import scipy.linalg.blas
from scipy.spatial.distance import cdist
from sklearn.base import BaseEstimator, RegressorMixin, clone
from sklearn.exceptions import DataConversionWarning, NotFittedError
from sklearn.utils.validation import validate_data

from grasplens.errors import LearnError
from grasplens.learn.limits import read_json_limited

if TYPE_CHECKING:
    from numpy.typing import ArrayLike

__all__ = [
    "FORMAT",
    "MAX_LSSVM_JSON_BYTES",
    "MAX_SAMPLES",
    "LSSVMNotFittedError",
    "LSSVMRegressor",
    "load_lssvm",
    "rbf_kernel",
]

#: ``to_dict()["format"]``; ``from_dict`` refuses any other value.
FORMAT = "grasplens.lssvm/1"
#: Most samples ``from_dict`` refits on: H and its inverse are n x n (20,000: 3.2 GB each).
MAX_SAMPLES = 20_000
#: Largest lssvm.json or session.json :func:`load_lssvm` reads: 32 MiB. A session of the most
#: grasps one may hold (20,000, about 1 kB each as written) is about 20 MB; the cap bounds what
#: parsing a file of bare numbers can build (one of 256 MiB: several GB of Python floats).
MAX_LSSVM_JSON_BYTES = 32 * 1024**2


class LSSVMNotFittedError(LearnError, NotFittedError):
    """``predict``, ``loo_mse`` or ``to_dict`` before ``fit``: a LearnError that is also
    scikit-learn's NotFittedError, so either ``except`` catches it."""


def rbf_kernel(A: np.ndarray, B: np.ndarray, sigma: float) -> np.ndarray:
    """RBF kernel matrix exp(-‖a - b‖² / (2σ²)).

    Parameters
    ----------
    A : (n, d) float
    B : (m, d) float
    sigma : float, > 0, in the units of the features (curvature is unitless)

    Returns
    -------
    (n, m) float in (0, 1].
    """
    return np.exp(cdist(A, B, "sqeuclidean") / (-2.0 * sigma * sigma))


def _dual_solved(
    H: np.ndarray, row_sums: np.ndarray, alpha: np.ndarray, b: float, y: np.ndarray
) -> bool:
    """Whether ``(b, alpha (n,))`` solves H α + b·1 = y to a backward error of 1e-12.

    ``row_sums (n,)`` are H's row sums (its entries are >= 0), so ‖H‖∞ = max(row_sums); the
    other equation, 1ᵀα = 0, holds by construction of α = ν - b·η.
    """
    scale = float(row_sums.max()) * float(np.abs(alpha).max()) + abs(b) + float(np.abs(y).max())
    return bool(np.abs(H @ alpha + b - y).max() <= 1e-12 * scale)


def _check_positive(value: object, name: str) -> float:
    """``value`` as a float if it is finite and > 0, else a LearnError naming it."""
    try:
        number = float(value)  # type: ignore[arg-type]
    except (TypeError, ValueError):
        number = float("nan")
    if not np.isfinite(number) or number <= 0.0:
        raise LearnError(
            f"LSSVMRegressor {name}={value!r} is invalid; expected a finite number > 0 "
            f"(e.g. {name}=1.0)"
        )
    return number


def _finite(array: np.ndarray, name: str) -> None:
    if not np.isfinite(array).all():
        index = tuple(int(i) for i in np.argwhere(~np.isfinite(array))[0])
        raise LearnError(
            f"{name} has a non-finite value {array[index]!r} at index {index}; expected finite "
            "numbers only: drop or impute the NaN/inf samples first"
        )


class LSSVMRegressor(RegressorMixin, BaseEstimator):
    """LS-SVM regression with an RBF kernel, fitted in batch or grown one sample at a time.

    Parameters
    ----------
    gamma : float, > 0
        Regularisation γ: H = K + I/γ. Larger fits the data more closely (and makes H worse
        conditioned, cond(H) <= 1 + n·γ).
    sigma : float, > 0
        RBF width σ in the units of the features. For curvature λ0/(λ0+λ1+λ2), which lies in
        [0, 1/3], a σ of a few hundredths resolves the two peaks of seed 002's Fig. 4.

    Attributes
    ----------
    X_fit_ : (n, d) float
        The training inputs (every sample is a support vector in an LS-SVM).
    y_fit_ : (n,) float
        The training targets.
    alpha_ : (n,) float
        Dual coefficients α.
    intercept_ : float
        The bias b. ``predict(X) = rbf_kernel(X, X_fit_) @ alpha_ + intercept_``.
    n_features_in_ : int
        d. ``X`` of shape (n,) is taken as n samples of one feature (curvature).

    ``fit(X, y)`` solves the dual system; ``update(x, y)`` adds one sample in O(n²) (and starts a
    one-sample model when called before ``fit``); ``loo_mse()`` is the exact leave-one-out MSE
    without refitting; ``kfold_mse`` cross-validates with one seeded generator; ``to_dict`` /
    ``from_dict`` save and load the model as plain JSON values.
    """

    def __init__(self, gamma: float = 1.0, sigma: float = 1.0) -> None:
        self.gamma = gamma
        self.sigma = sigma

    # ---------------------------------------------------------------- input checks

    def _hyper(self) -> tuple[float, float]:
        return _check_positive(self.gamma, "gamma"), _check_positive(self.sigma, "sigma")

    def _samples(self, X: Any, *, reset: bool, name: str = "X") -> np.ndarray:
        """``X`` as a finite (n, d) float array; (n,) is read as n samples of one feature."""
        if not reset:
            self._check_fitted("predict")
        if X is None:
            raise LearnError(f"{name} is None; expected an (n, d) or (n,) array of numbers")
        if not hasattr(X, "shape"):  # lists and tuples; DataFrames and sparse matrices pass
            try:
                X = np.asarray(X)
            except ValueError as error:
                raise LearnError(f"{name} is not a rectangular array: {error}") from error
        if len(X.shape) == 1:
            if not reset and self.n_features_in_ != 1:
                raise LearnError(
                    f"{name} of shape {X.shape} is read as {X.shape[0]} samples of one feature, "
                    f"but the model was fitted with {self.n_features_in_} features; Reshape "
                    f"your data: X.reshape(1, -1) for one sample"
                )
            X = np.asarray(X).reshape(-1, 1)
        if len(X.shape) != 2:
            raise LearnError(
                f"{name} has {len(X.shape)} dimensions (shape {X.shape}); expected (n, d) "
                "samples by features, or (n,) for one feature"
            )
        if not reset and X.shape[1] != self.n_features_in_:
            raise LearnError(
                f"{name} has {X.shape[1]} features, but {type(self).__name__} is expecting "
                f"{self.n_features_in_} features as input (shape {X.shape}); pass the same "
                "features as in fit"
            )
        try:
            X = validate_data(self, X, reset=reset, dtype=np.float64, ensure_all_finite=False)
        except (TypeError, ValueError) as error:
            raise LearnError(f"{name} cannot be read as an array of numbers: {error}") from error
        _finite(X, name)
        return X

    @staticmethod
    def _targets(y: ArrayLike, n: int) -> np.ndarray:
        if y is None:
            raise LearnError(
                "LSSVMRegressor requires y to be passed, but the target y is None; expected "
                f"{n} target values"
            )
        try:
            y = np.asarray(y, dtype=np.float64)
        except (TypeError, ValueError) as error:
            raise LearnError(f"y cannot be read as numbers: {error}") from error
        if y.ndim == 2 and y.shape[1] == 1:
            warnings.warn(
                "A column-vector y was passed when a 1d array was expected; using y[:, 0]",
                DataConversionWarning,
                stacklevel=3,
            )
            y = y[:, 0]
        if y.shape != (n,):
            raise LearnError(f"y has shape {y.shape}; expected ({n},), one target per row of X")
        _finite(y, "y")
        return y

    # ---------------------------------------------------------------- training

    def fit(self, X: ArrayLike, y: ArrayLike) -> LSSVMRegressor:
        """Solve the dual system for ``X (n, d)`` (or ``(n,)``) and targets ``y (n,)``.

        H = K + I/γ is factored by Cholesky and inverted from the factor (O(n³)); H⁻¹ is kept
        for ``update`` and ``loo_mse``. Returns ``self``.
        """
        gamma, sigma = self._hyper()
        X = self._samples(X, reset=True)
        y = self._targets(y, X.shape[0])
        n = X.shape[0]
        H = rbf_kernel(X, X, sigma)
        H[np.diag_indices(n)] += 1.0 / gamma
        try:
            factor = scipy.linalg.cho_factor(H, lower=True, check_finite=False)  # H is kept
        except np.linalg.LinAlgError as error:
            raise LearnError(
                f"H = K + I/gamma is not numerically positive definite for gamma={self.gamma!r} "
                f"with {n} samples (near-duplicate inputs); use a smaller gamma"
            ) from error
        H_inv = scipy.linalg.cho_solve(factor, np.eye(n), check_finite=False)
        eta_nu = scipy.linalg.cho_solve(factor, np.column_stack([np.ones(n), y]))
        self._gamma, self._sigma = gamma, sigma
        H_inv = np.asfortranarray(0.5 * (H_inv + H_inv.T))
        self._H, self._row_sums = H, H.sum(axis=1)
        self._store(X, y, H_inv, eta_nu[:, 0], eta_nu[:, 1])
        return self

    def _store(
        self, X: np.ndarray, y: np.ndarray, H_inv: np.ndarray, eta: np.ndarray, nu: np.ndarray
    ) -> None:
        """Keep H⁻¹ (n, n), η = H⁻¹1 and ν = H⁻¹y (n,); b = 1ᵀν / 1ᵀη, α = ν - b·η."""
        self.X_fit_, self.y_fit_ = X, y
        self._H_inv, self._eta, self._nu = H_inv, eta, nu
        self.intercept_ = float(nu.sum() / eta.sum())
        self.alpha_ = nu - self.intercept_ * eta

    def update(self, x: ArrayLike, y: float) -> LSSVMRegressor:
        """Add one sample ``x (d,)`` (a scalar when d = 1) with target ``y`` without refitting.

        With k = K(X, x) (n,) and c = k(x, x) + 1/γ = 1 + 1/γ, the bordered matrix
        [[H, k], [kᵀ, c]] has the inverse [[H⁻¹ + u uᵀ/s, -u/s], [-uᵀ/s, 1/s]] with u = H⁻¹k and
        the Schur complement s = c - kᵀu (Schur; e.g. Golub & Van Loan, Matrix Computations,
        on block inverses). Then η = H⁻¹1, ν = H⁻¹y, b = 1ᵀν / 1ᵀη and α = ν - b·η: O(n²) in
        all (the products with H⁻¹ and writing the new H⁻¹). In exact arithmetic s >= 1/γ;
        when round-off drives it below that (γ huge, x nearly a repeat), or when the new (b, α)
        fails H α + b·1 = y to a backward error of 1e-12 (a Cholesky solve reaches about
        n·1e-16; checked against the bordered H in O(n²)), the model is refitted from scratch
        instead (O(n³)). Up to cond(H) ~ 1e11 an update is then as accurate as a fit; beyond
        (γ·n > 1e11) neither is reliable. Before ``fit`` this starts a one-sample model.
        Returns ``self``.
        """
        fitted = hasattr(self, "alpha_")
        # A fitted model keeps the gamma and sigma its H⁻¹ was built with (set_params acts at
        # the next fit, as in scikit-learn).
        gamma, sigma = (self._gamma, self._sigma) if fitted else self._hyper()
        try:
            x = np.asarray(x, dtype=np.float64)
        except (TypeError, ValueError) as error:
            raise LearnError(f"update's x cannot be read as numbers: {error}") from error
        d = self.n_features_in_ if fitted else (1 if x.ndim == 0 else x.shape[-1])
        if x.ndim > 2 or x.size != d or (x.ndim == 2 and x.shape[0] != 1):
            raise LearnError(
                f"update takes one sample; x has shape {x.shape}, expected ({d},)"
                + (" as in fit" if fitted else "")
            )
        row = x.reshape(1, d)
        _finite(row, "x")
        target = self._targets([y] if np.ndim(y) == 0 else y, 1)
        if not fitted:
            return self.fit(row, target)
        k = rbf_kernel(self.X_fit_, row, sigma)[:, 0]
        u = self._H_inv @ k
        s = 1.0 + 1.0 / gamma - float(k @ u)
        X = np.vstack([self.X_fit_, row])
        y_all = np.append(self.y_fit_, target)
        if not s >= (1.0 - 1e-6) / gamma:
            return self.fit(X, y_all)
        n = k.shape[0]
        # [[H⁻¹, 0], [0, 0]] + v vᵀ/s with v = [u; -1] is the bordered inverse; BLAS dger adds
        # the rank-one term in place (Fortran order), several times faster than numpy's outer.
        H_inv = np.zeros((n + 1, n + 1), order="F")
        H_inv[:n, :n] = self._H_inv
        v = np.append(u, -1.0)
        H_inv = scipy.linalg.blas.dger(1.0 / s, v, v, a=H_inv, overwrite_a=True)
        # η and ν from the new H⁻¹ (one pass over it): bordering them in O(n) as well drifts
        # from H⁻¹ when H is ill-conditioned, while this stays as accurate as H⁻¹ itself.
        eta, nu = (H_inv @ np.column_stack([np.ones(n + 1), y_all])).T
        H = np.empty((n + 1, n + 1))
        H[:n, :n] = self._H
        H[:n, n] = H[n, :n] = k
        H[n, n] = 1.0 + 1.0 / gamma
        row_sums = np.append(self._row_sums + k, k.sum() + H[n, n])
        b = float(nu.sum() / eta.sum())
        # The explicit inverse loses accuracy as cond(H) (<= 1 + nγ) grows; the backward error
        # of the new (b, α), checked against H itself in O(n²), says when to refit instead.
        if not _dual_solved(H, row_sums, nu - b * eta, b, y_all):
            return self.fit(X, y_all)
        self._H, self._row_sums = H, row_sums
        self._store(X, y_all, H_inv, eta, nu)
        return self

    # ---------------------------------------------------------------- prediction

    def predict(self, X: ArrayLike) -> np.ndarray:
        """``(m,) float`` f(x) = Σ α_i k(x, x_i) + b for ``X (m, d)`` (or ``(m,)`` when d = 1)."""
        X = self._samples(X, reset=False)
        return rbf_kernel(X, self.X_fit_, self._sigma) @ self.alpha_ + self.intercept_

    # ---------------------------------------------------------------- validation

    def loo_residuals(self) -> np.ndarray:
        """Exact leave-one-out residuals ``(n,) float``, r_i = y_i - f^(-i)(x_i), no refits.

        r_i = α_i / (A⁻¹)_ii with A = [[0, 1ᵀ], [1, H]] the (n+1)-system and (A⁻¹)_ii its
        diagonal entry of sample i (Cawley & Talbot, "Fast exact leave-one-out cross-validation
        of sparse least-squares support vector machines", Neural Networks 17(10), 2004). Why:
        fitting with y_i replaced by f^(-i)(x_i) gives α_i = 0 and the leave-one-out solution
        (that padded solution satisfies all n+1 equations); the solution is linear in y, so
        0 = α_i + (A⁻¹)_ii (f^(-i)(x_i) - y_i). By the block inverse with the Schur complement
        -1ᵀH⁻¹1 of H, (A⁻¹)_ii = (H⁻¹)_ii - η_i² / 1ᵀη with η = H⁻¹1.
        """
        self._check_fitted("loo_mse")
        n = self.alpha_.shape[0]
        if n < 2:
            raise LearnError(
                f"leave-one-out needs at least 2 samples; the model has {n}; add samples first"
            )
        diag = np.diag(self._H_inv) - self._eta**2 / self._eta.sum()
        return self.alpha_ / diag

    def loo_mse(self) -> float:
        """Exact leave-one-out mean squared error, mean(r_i²) (see ``loo_residuals``)."""
        return float(np.mean(self.loo_residuals() ** 2))

    def kfold_mse(self, X: ArrayLike, y: ArrayLike, k: int = 5, seed: int = 0) -> float:
        """k-fold cross-validated MSE of these hyperparameters on ``X (n, d)``, ``y (n,)``.

        One ``numpy.random.default_rng(seed)`` permutes the samples (its only draw); the
        permutation is cut into k folds of sizes differing by at most one; each fold is
        predicted by a fresh model fitted on the others. Returns the mean squared error over all
        n held-out predictions (equal to the mean of the fold MSEs when k divides n). ``self``
        is not changed.
        """
        self._hyper()
        data = clone(self)._samples(X, reset=True)  # a clone, so self's fitted state stays
        target = self._targets(y, data.shape[0])
        n = data.shape[0]
        if isinstance(k, bool) or not isinstance(k, int | np.integer) or not 2 <= k <= n:
            raise LearnError(
                f"k={k!r} folds for {n} samples; expected an integer with 2 <= k <= {n}"
            )
        order = np.random.default_rng(seed).permutation(n)
        squared = np.empty(n)
        for test in np.array_split(order, int(k)):
            train = np.setdiff1d(order, test)
            model = clone(self).fit(data[train], target[train])
            squared[test] = (model.predict(data[test]) - target[test]) ** 2
        return float(squared.mean())

    def _check_fitted(self, what: str) -> None:
        if not hasattr(self, "alpha_"):
            raise LSSVMNotFittedError(
                f"this {type(self).__name__} is not fitted yet; call fit(X, y) or update(x, y) "
                f"before {what}"
            )

    # ---------------------------------------------------------------- persistence

    def to_dict(self) -> dict[str, Any]:
        """The fitted model as plain JSON values (``json.dumps`` round-trips it exactly).

        Keys: ``format`` (:data:`FORMAT`), ``gamma``, ``sigma``, ``X`` (n lists of d floats),
        ``y``, ``alpha`` (n floats), ``b``. H⁻¹ is not stored (n² numbers); ``from_dict``
        rebuilds it from X and y and checks that the saved α and b solve that system.
        """
        self._check_fitted("to_dict")
        return {
            "format": FORMAT,
            "gamma": self._gamma,
            "sigma": self._sigma,
            "X": self.X_fit_.tolist(),
            "y": self.y_fit_.tolist(),
            "alpha": self.alpha_.tolist(),
            "b": float(self.intercept_),
        }

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> LSSVMRegressor:
        """A model from ``to_dict()`` output; LearnError names a missing key or a bad shape."""
        if not isinstance(data, dict) or data.get("format") != FORMAT:
            got = data.get("format") if isinstance(data, dict) else type(data).__name__
            raise LearnError(f"not a saved LSSVMRegressor: format {got!r}, expected {FORMAT!r}")
        missing = [key for key in ("gamma", "sigma", "X", "y", "alpha", "b") if key not in data]
        if missing:
            raise LearnError(f"saved LSSVMRegressor lacks the keys {missing}; re-save the model")
        arrays = {}
        for key, ndim in (("X", 2), ("y", 1), ("alpha", 1), ("b", 0)):
            try:
                arrays[key] = np.asarray(data[key], dtype=np.float64)
            except (TypeError, ValueError) as error:
                raise LearnError(f"saved LSSVMRegressor {key!r} is not numeric: {error}") from error
            if arrays[key].ndim != ndim:
                raise LearnError(
                    f"saved LSSVMRegressor {key!r} has shape {arrays[key].shape}; expected "
                    f"{ndim} dimensions"
                )
        n = arrays["X"].shape[0]
        if n > MAX_SAMPLES:
            raise LearnError(
                f"saved LSSVMRegressor has {n:,} samples; expected at most {MAX_SAMPLES:,} "
                "(MAX_SAMPLES: the refit holds two n x n matrices)"
            )
        for key in ("y", "alpha"):
            if arrays[key].shape != (n,):
                raise LearnError(
                    f"saved LSSVMRegressor {key!r} has shape {arrays[key].shape}; expected "
                    f"({n},), one per row of X {arrays['X'].shape}"
                )
        model = cls(gamma=data["gamma"], sigma=data["sigma"]).fit(arrays["X"], arrays["y"])
        scale = 1.0 + np.abs(model.alpha_).max(initial=0.0) + abs(model.intercept_)
        mismatch = max(
            np.abs(model.alpha_ - arrays["alpha"]).max(initial=0.0),
            abs(model.intercept_ - float(arrays["b"])),
        )
        if not mismatch <= 1e-6 * scale:
            raise LearnError(
                f"saved LSSVMRegressor alpha/b differ by {mismatch:.3g} from the solution of its "
                "own X, y, gamma, sigma; the file was altered or mixed up: re-save the model"
            )
        return model


def load_lssvm(path: str | Path) -> LSSVMRegressor:
    """The model of an ``lssvm.json`` (``to_dict()`` as JSON) or of the ``model`` of a
    ``session.json``, both written by ``grasplens plan-session --out``.

    The file's size (:data:`MAX_LSSVM_JSON_BYTES`), nesting and number of arrays/objects are
    checked before it is parsed (:mod:`grasplens.learn.limits`).

    Raises
    ------
    LearnError
        The file is missing, too large, not JSON, or not a saved model (see :meth:`from_dict`).
    """
    path = Path(path)
    expected = (
        "expected the lssvm.json (or session.json) that `grasplens plan-session --out` writes"
    )
    if not path.exists():
        raise LearnError(f"LS-SVM model '{path}' does not exist; {expected}")
    try:
        data = read_json_limited(path, MAX_LSSVM_JSON_BYTES, "MAX_LSSVM_JSON_BYTES", "LS-SVM model")
    except LearnError as exc:
        raise LearnError(f"{exc}; {expected}") from exc
    if isinstance(data, dict) and isinstance(data.get("model"), dict):  # a session.json
        data = data["model"]
    try:
        return LSSVMRegressor.from_dict(data)
    except LearnError as exc:  # the document's own error does not know the file's name
        raise LearnError(f"LS-SVM model '{path}': {exc}") from exc
