"""The table the seed-003 success predictor learns from: its columns, checks, split and a toy.

A table has one row per grasp trial with the operating parameters in the paper's units
(:data:`FNN_FEATURES`) and the label (:data:`FNN_LABEL`). :func:`load_fnn_table` reads one
from a CSV or Parquet file, a sweep folder (``grasplens sweep --out``) or a DataFrame and checks
it at this boundary; :func:`split_fnn_table` draws the paper's 7:3 split;
:func:`synthetic_fnn_table` makes a table with a known success probability (for tests, the
benchmark and trying the commands without a sweep). Not for the model (see
:mod:`grasplens.learn.fnn`) or the comparison of models (see :mod:`grasplens.learn.fnn_study`).
"""

from __future__ import annotations

import difflib
import importlib
import warnings
from collections.abc import Mapping
from pathlib import Path
from types import MappingProxyType
from typing import Any

import numpy as np
import pandas as pd

from grasplens.errors import GraspLensWarning, LearnError

__all__ = [
    "FNN_FEATURES",
    "FNN_LABEL",
    "FNN_RANGES",
    "NUMERIC_FEATURES",
    "OBJECT_TYPES",
    "SIM_FAILURE",
    "check_fnn_features",
    "load_fnn_table",
    "object_type_code",
    "split_fnn_table",
    "synthetic_fnn_table",
    "truth_probability",
]

#: Object type names; the index is the paper's code (0 handle-smooth ... 3 no-handle-rough).
OBJECT_TYPES: tuple[str, ...] = (
    "handle_smooth",
    "handle_rough",
    "no_handle_smooth",
    "no_handle_rough",
)
#: The model's inputs, in the order of an (n, 5) array.
FNN_FEATURES: tuple[str, ...] = ("x", "y", "force", "angle", "object_type")
#: The label column: the lift-and-shake trial succeeded.
FNN_LABEL = "success"
#: The continuous inputs, standardised before they reach a network.
NUMERIC_FEATURES: tuple[str, ...] = ("x", "y", "force", "angle")
#: The paper's range of each continuous input (closed): position in its units, force level,
#: angle in rad from horizontal. A table's values must lie inside (a typo in units, such as an
#: angle in degrees, is refused rather than learned).
FNN_RANGES: Mapping[str, tuple[float, float]] = MappingProxyType(
    {"x": (-1.5, -0.8), "y": (-1.5, -0.5), "force": (1.0, 10.0), "angle": (0.0, 3.0)}
)
#: Outcome of a trial MuJoCo could not run: not a grasp failure, so such rows are dropped.
SIM_FAILURE = "sim_failure"
_TABLE_SUFFIXES = {".csv": "csv", ".parquet": "parquet", ".pq": "parquet"}
_TOLERANCE = 1e-9  # a CSV's decimal round trip may land a bound a hair outside


def object_type_code(value: Any) -> int:
    """The code 0..3 of an object type given as a code (``2``, ``"2"``) or a name.

    Raises
    ------
    LearnError
        ``value`` is neither a code 0..3 nor one of :data:`OBJECT_TYPES`.
    """
    text = str(value).strip()
    if text in OBJECT_TYPES:
        return OBJECT_TYPES.index(text)
    try:
        number = float(text)
    except ValueError:
        number = float("nan")
    if number.is_integer() and 0 <= number < len(OBJECT_TYPES):
        return int(number)
    close = difflib.get_close_matches(text, OBJECT_TYPES, n=1)
    hint = f" (did you mean {close[0]!r}?)" if close else ""
    raise LearnError(
        f"object type {value!r} is not a code 0..3 or a name{hint}; expected one of "
        + ", ".join(f"{i} {name}" for i, name in enumerate(OBJECT_TYPES))
    )


def _missing_columns_error(frame: pd.DataFrame, required: tuple[str, ...], origin: str) -> None:
    found = [str(c) for c in frame.columns]
    missing = [c for c in required if c not in found]
    if not missing:
        return
    hints = []
    for name in missing:
        lowered = {c.lower().strip(): c for c in found}
        close = [lowered[name]] if name in lowered else []
        close = close or difflib.get_close_matches(name, found, n=1, cutoff=0.6)
        if close:
            hints.append(f"{close[0]!r} -> {name!r}?")
    hint = f"; rename {', '.join(hints)}" if hints else ""
    raise LearnError(
        f"{origin} lacks column(s) {', '.join(missing)}; expected columns "
        f"{', '.join(required)}, found {', '.join(found) or 'none'}{hint}"
    )


def _bad_row(
    frame: pd.DataFrame, mask: np.ndarray, column: str, origin: str, expected: str
) -> None:
    if not mask.any():
        return
    position = int(np.flatnonzero(mask)[0])
    label = frame.index[position]
    value = frame[column].iloc[position]
    value = value.item() if isinstance(value, np.generic) else value
    more = f" (and {int(mask.sum()) - 1} more rows)" if mask.sum() > 1 else ""
    raise LearnError(f"{origin}: row {label!r} has {column} = {value!r}{more}; expected {expected}")


def _numbers(frame: pd.DataFrame, column: str, origin: str) -> np.ndarray:
    values = pd.to_numeric(frame[column], errors="coerce").to_numpy(dtype=float)
    _bad_row(frame, ~np.isfinite(values), column, origin, "a finite number")
    return values


def check_fnn_features(
    frame: pd.DataFrame, *, origin: str = "table", ranges: bool = True
) -> pd.DataFrame:
    """``frame``'s :data:`FNN_FEATURES` as clean columns (float64; object_type int8 codes).

    Parameters
    ----------
    frame : DataFrame with at least the columns of :data:`FNN_FEATURES`; object_type as codes
        0..3 or names; other columns are ignored.
    origin : how messages name the table (a file name).
    ranges : also require x, y, force, angle inside :data:`FNN_RANGES`.

    Returns
    -------
    DataFrame, same index, exactly the columns of :data:`FNN_FEATURES`.

    Raises
    ------
    LearnError
        A column is missing (the message lists the expected and found columns and close
        matches), or a value is not finite, out of range or not an object type (naming the row).
    """
    _missing_columns_error(frame, FNN_FEATURES, origin)
    clean = pd.DataFrame(index=frame.index)
    for column in NUMERIC_FEATURES:
        values = _numbers(frame, column, origin)
        if ranges:
            low, high = FNN_RANGES[column]
            outside = (values < low - _TOLERANCE) | (values > high + _TOLERANCE)
            _bad_row(
                frame, outside, column, origin, f"a value in [{low:g}, {high:g}] (paper units)"
            )
        clean[column] = values
    types = frame["object_type"]
    codes = np.full(len(frame), -1, dtype=np.int64)
    for i, value in enumerate(types.to_numpy()):
        try:
            codes[i] = object_type_code(value)
        except LearnError:
            pass
    _bad_row(frame, codes < 0, "object_type", origin,
             "a code 0..3 or one of " + ", ".join(OBJECT_TYPES))  # fmt: skip
    clean["object_type"] = codes.astype(np.int8)
    return clean


def _labels(frame: pd.DataFrame, origin: str) -> np.ndarray:
    raw = frame[FNN_LABEL]
    if raw.dtype == bool:
        return raw.to_numpy()
    words = {"true": 1.0, "false": 0.0, "1": 1.0, "0": 0.0, "1.0": 1.0, "0.0": 0.0}
    if pd.api.types.is_numeric_dtype(raw):
        values = pd.to_numeric(raw, errors="coerce").to_numpy(dtype=float)
    else:  # words or mixed values
        values = np.array([words.get(str(v).strip().lower(), np.nan) for v in raw], dtype=float)
    _bad_row(frame, ~np.isin(values, (0.0, 1.0)), FNN_LABEL, origin,
             "true/false or 1/0 (the trial succeeded)")  # fmt: skip
    return values == 1.0


def _read_source(source: str | Path) -> tuple[pd.DataFrame, str]:
    path = Path(source)
    if path.is_dir():
        try:
            sweep = importlib.import_module("grasplens.database.sweep")
        except ModuleNotFoundError as exc:
            raise LearnError(
                f"'{path}' is a folder, but this grasplens cannot read sweep folders "
                "(grasplens.database.sweep is missing); give a CSV or Parquet table"
            ) from exc
        return sweep.read_sweep(path), f"sweep '{path}'"
    kind = _TABLE_SUFFIXES.get(path.suffix.lower())
    if kind is None:
        raise LearnError(
            f"cannot read '{path}': expected a .csv or .parquet table or a sweep folder "
            "(`grasplens sweep --out FOLDER`)"
        )
    try:
        frame = pd.read_csv(path) if kind == "csv" else pd.read_parquet(path)
    except (OSError, ValueError, ImportError) as exc:  # pandas' parser errors are ValueErrors
        reason = getattr(exc, "strerror", None) or str(exc).splitlines()[0]
        raise LearnError(f"cannot read table '{path}': {reason}") from exc
    return frame, f"'{path}'"


def _warn_outside_paper_ranges(clean: pd.DataFrame, origin: str) -> None:
    """One warning naming the inputs whose values leave the paper's ranges (your own units are
    fine: the network standardises its inputs; an angle in degrees would show here)."""
    spans = []
    for column in NUMERIC_FEATURES:
        low, high = FNN_RANGES[column]
        values = clean[column].to_numpy()
        if len(values) and (values.min() < low - _TOLERANCE or values.max() > high + _TOLERANCE):
            spans.append(f"{column} spans {values.min():g} .. {values.max():g} "
                         f"(the paper: {low:g} .. {high:g})")  # fmt: skip
    if spans:
        warnings.warn(
            f"{origin}: {'; '.join(spans)}. Fine for your own units: the network scales its "
            "inputs and best settings are sought over the training data's ranges; check the "
            "units if this is a surprise (an angle in degrees, say)",
            GraspLensWarning,
            stacklevel=3,
        )


def load_fnn_table(
    source: str | Path | pd.DataFrame,
    *,
    label: bool = True,
    ranges: bool = False,
    warn_ranges: bool = True,
) -> pd.DataFrame:
    """A checked table of grasp trials for the success predictor.

    Parameters
    ----------
    source : a .csv or .parquet file, a sweep folder (read with
        ``grasplens.database.sweep.read_sweep``) or a DataFrame.
    label : require and check the :data:`FNN_LABEL` column (False for tables to predict on).
    ranges : require the inputs inside :data:`FNN_RANGES` (an error naming the row); by default
        values outside them only give one :class:`~grasplens.errors.GraspLensWarning` naming
        the inputs and their spans, so a table in the user's own units is accepted.
    warn_ranges : give that warning (False: the caller warns in its own words, as ``grasplens
        predict`` does with :meth:`~grasplens.learn.fnn.FNNClassifier.range_warnings`).

    Returns
    -------
    DataFrame with a fresh 0..n-1 index: :data:`FNN_FEATURES` (x, y, force, angle float64,
    object_type int8), ``success`` (bool, when ``label``), ``type_name``, then the source's other
    columns. Rows whose ``outcome`` is ``"sim_failure"`` are dropped with a
    :class:`~grasplens.errors.GraspLensWarning` giving their count.

    Raises
    ------
    LearnError
        The file cannot be read, a column is missing or misnamed, or a value is invalid (the
        message names the row, the value and what was expected).
    """
    if isinstance(source, pd.DataFrame):
        frame, origin = source, "table"
    else:
        frame, origin = _read_source(source)
    _missing_columns_error(frame, (*FNN_FEATURES, FNN_LABEL) if label else FNN_FEATURES, origin)
    if "outcome" in frame.columns:
        failed = (frame["outcome"] == SIM_FAILURE).to_numpy()
        if failed.any():
            warnings.warn(
                f"{origin}: dropped {int(failed.sum())} of {len(frame)} rows whose outcome is "
                f"{SIM_FAILURE} (MuJoCo could not run the trial; not a grasp failure)",
                GraspLensWarning,
                stacklevel=2,
            )
            frame = frame.loc[~failed]
    clean = check_fnn_features(frame, origin=origin, ranges=ranges)
    if warn_ranges:
        _warn_outside_paper_ranges(clean, origin)
    if label:
        clean[FNN_LABEL] = _labels(frame, origin)
    clean["type_name"] = np.asarray(OBJECT_TYPES, dtype=object)[clean["object_type"].to_numpy()]
    rest = [c for c in frame.columns if c not in clean.columns]
    table = pd.concat([clean, frame[rest]], axis=1) if rest else clean
    return table.reset_index(drop=True)


def split_fnn_table(
    table: pd.DataFrame, *, test_size: float = 0.3, seed: int = 0
) -> tuple[pd.DataFrame, pd.DataFrame]:
    """The paper's 7:3 split of a checked table: ``(train, test)``, stratified by the label.

    Raises
    ------
    LearnError
        The table has fewer than 2 successes or 2 failures (no stratified split exists).
    """
    counts = table[FNN_LABEL].value_counts()
    if len(table) < 4 or counts.min() < 2 or len(counts) < 2:
        found = ", ".join(f"{bool(k)}: {int(v)}" for k, v in counts.items()) or "no rows"
        raise LearnError(
            f"cannot split the table for training: need at least 2 successes and 2 failures, "
            f"found {found}; give more trials (e.g. a larger sweep)"
        )
    from sklearn.model_selection import train_test_split  # not at import: the CLI reads this module

    train, test = train_test_split(
        table, test_size=test_size, random_state=seed, stratify=table[FNN_LABEL]
    )
    return train, test


def truth_probability(frame: pd.DataFrame) -> np.ndarray:
    """The known success probability of :func:`synthetic_fnn_table`: (n,) float in (0, 1).

    Logistic in the paper's trends: rises with force, falls with angle from horizontal and with
    the distance from the position range's centre; handle types are easier, rough handle-less
    hardest.
    """
    type_bonus = np.array([1.0, 0.6, -0.2, -0.8])[frame["object_type"].to_numpy(dtype=int)]
    off = np.hypot(frame["x"].to_numpy() + 1.15, frame["y"].to_numpy() + 1.0)
    logit = (
        0.45 * (frame["force"].to_numpy() - 5.5)
        - 1.2 * (frame["angle"].to_numpy() - 1.5)
        - 4.0 * (off - 0.25)
        + type_bonus
    )
    return 1.0 / (1.0 + np.exp(-logit))


def synthetic_fnn_table(n: int, *, seed: int = 0) -> pd.DataFrame:
    """``n`` rows drawn uniformly over :data:`FNN_RANGES` and the 4 types, labelled by a seeded
    Bernoulli draw of :func:`truth_probability` (column ``truth`` holds it)."""
    rng = np.random.default_rng(seed)
    frame = pd.DataFrame(
        {
            "x": rng.uniform(*FNN_RANGES["x"], n),
            "y": rng.uniform(*FNN_RANGES["y"], n),
            "force": rng.integers(1, 11, n).astype(np.int64),
            "angle": rng.uniform(*FNN_RANGES["angle"], n),
            "object_type": rng.integers(0, len(OBJECT_TYPES), n).astype(np.int8),
        }
    )
    frame["truth"] = truth_probability(frame)
    frame[FNN_LABEL] = rng.random(n) < frame["truth"].to_numpy()
    return frame
