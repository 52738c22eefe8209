"""What seed 003's network costs on CPU next to the gradient-boosting baseline, on the same data.

Draws the paper's 10,000 samples (``synthetic_fnn_table``, a known truth over its ranges), splits
them 7:3 and times, on the 7,000 training rows x 5 inputs: the network's training for
``--epochs`` epochs (the paper: 1000; timed once, it is the long part, unless ``--repeats``
asks for more) and scikit-learn's GradientBoostingClassifier (median of ``--repeats``). Then
predictions per second of each on ``--predict-rows`` rows (median of 5), their test AUC, and the
ratios network / boosting. ``--quick`` is a smoke run (20 epochs, 2,000 samples).

    python bench/fnn_train.py
    python bench/fnn_train.py --quick
"""

from __future__ import annotations

import argparse
import statistics
import time
from collections.abc import Callable

import torch
from sklearn.metrics import roc_auc_score

from grasplens.learn.fnn import FNNClassifier
from grasplens.learn.fnn_data import FNN_FEATURES, split_fnn_table, synthetic_fnn_table
from grasplens.learn.fnn_study import baseline_models


def _median_time(fn: Callable[[], object], repeats: int) -> float:
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        fn()
        times.append(time.perf_counter() - start)
    return statistics.median(times)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--samples", type=int, default=10_000)
    parser.add_argument("--epochs", type=int, default=1000)
    parser.add_argument("--batch-size", type=int, default=64)
    parser.add_argument("--repeats", type=int, default=1, help="network fits (boosting: 3+)")
    parser.add_argument("--predict-rows", type=int, default=100_000)
    parser.add_argument("--quick", action="store_true", help="20 epochs on 2,000 samples")
    args = parser.parse_args()
    if args.quick:
        args.samples, args.epochs, args.predict_rows = 2_000, 20, 20_000
    train, test = split_fnn_table(synthetic_fnn_table(args.samples, seed=0), seed=0)
    X, y = train[list(FNN_FEATURES)], train["success"].to_numpy()
    grid = synthetic_fnn_table(args.predict_rows, seed=1)[list(FNN_FEATURES)]
    fnn = FNNClassifier(epochs=args.epochs, batch_size=args.batch_size, random_state=0)
    boosting = baseline_models(0)["gradient_boosting"]
    fit_fnn = _median_time(lambda: fnn.fit(X, y), args.repeats)
    fit_gb = _median_time(lambda: boosting.fit(X, y), max(3, args.repeats))
    pred_fnn = args.predict_rows / _median_time(lambda: fnn.predict_proba(grid), 5)
    pred_gb = args.predict_rows / _median_time(lambda: boosting.predict_proba(grid), 5)
    auc = {name: roc_auc_score(test["success"], m.predict_proba(test)[:, 1])
           for name, m in (("fnn", fnn), ("gb", boosting))}  # fmt: skip
    print(f"{len(train)} training rows x {len(FNN_FEATURES)} inputs; network: {args.epochs} "
          f"epochs, batch {args.batch_size}, torch {torch.__version__} on CPU "
          f"({torch.get_num_threads()} threads available, fit uses 1)")  # fmt: skip
    print(f"{'model':<20}{'train s':>10}{'predictions/s':>16}{'test AUC':>10}")
    print(f"{'fnn':<20}{fit_fnn:>10.2f}{pred_fnn:>16,.0f}{auc['fnn']:>10.3f}")
    print(f"{'gradient_boosting':<20}{fit_gb:>10.2f}{pred_gb:>16,.0f}{auc['gb']:>10.3f}")
    print(f"ratio fnn / boosting: training time x{fit_fnn / fit_gb:.1f}, "
          f"prediction rate x{pred_fnn / pred_gb:.2f}; "
          f"network per epoch {fit_fnn / args.epochs * 1e3:.1f} ms")  # fmt: skip


if __name__ == "__main__":
    main()
