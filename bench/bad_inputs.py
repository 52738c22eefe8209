"""How many of the bad-input catalogue's command lines get a clean refusal (issue 22).

Runs every case of ``tests/bad_inputs`` (each module's ``CASES``, one parametrized test each; the
check is :func:`tests.bad_inputs.catalogue.assert_refused`: a non-zero exit, exactly one line
``error: ...`` on stderr naming the bad value, no traceback, nothing written at the output
paths) through pytest, and prints per module and in all: cases tried, handled, not handled, the
share handled with its 95 % Wilson interval, against the target of 98 %, and the median seconds
a refusal takes (a refusal comes before any work, so it should be well under a second). Every
case not handled is listed with pytest's first line of why.

    python bench/bad_inputs.py
    python bench/bad_inputs.py --workers 2
"""

from __future__ import annotations

import argparse
import math
import statistics
import subprocess
import sys
import tempfile
import xml.etree.ElementTree as ET
from collections import defaultdict
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
TARGET = 0.98  # issue 22: at least 98 % of a few hundred bad inputs handled


def wilson(k: int, n: int, z: float = 1.96) -> tuple[float, float]:
    """The 95 % Wilson score interval of a share k/n (n > 0)."""
    p = k / n
    centre = (p + z * z / (2 * n)) / (1 + z * z / n)
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / (1 + z * z / n)
    return centre - half, centre + half


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--workers", default="auto", help="pytest-xdist workers (default: auto)")
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        report = Path(tmp) / "cases.xml"
        command = [sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider",
                   "-n", args.workers, f"--junitxml={report}", "-k", "refused",
                   "tests/bad_inputs"]  # fmt: skip
        subprocess.run(command, cwd=ROOT, stdout=subprocess.DEVNULL, check=False)
        if not report.exists():
            print("pytest wrote no report; run it by hand: " + " ".join(command))
            return 2
        cases = ET.parse(report).getroot().iter("testcase")
        tried: dict[str, list[float]] = defaultdict(list)
        failed: dict[str, list[str]] = defaultdict(list)
        for case in cases:
            module = case.get("classname", "?").rsplit(".", 1)[-1]
            if case.find("skipped") is not None:
                continue
            tried[module].append(float(case.get("time", "nan")))
            for bad in (*case.findall("failure"), *case.findall("error")):
                why = (bad.get("message") or "").splitlines()
                failed[module].append(f"{case.get('name')}: {why[0] if why else '?'}"[:240])
    n = sum(len(times) for times in tried.values())
    if n == 0:
        print("no bad-input cases found under tests/bad_inputs")
        return 2
    print(f"{'module':<24} {'tried':>6} {'handled':>8} {'not':>5}")
    for module in sorted(tried):
        k = len(tried[module]) - len(failed[module])
        print(f"{module:<24} {len(tried[module]):>6} {k:>8} {len(failed[module]):>5}")
    k = n - sum(len(f) for f in failed.values())
    low, high = wilson(k, n)
    median = statistics.median(t for times in tried.values() for t in times)
    print(f"\nhandled: {k} of {n} = {k / n:.1%} (95 % CI {low:.1%} .. {high:.1%}); "
          f"target {TARGET:.0%}; ratio to target {k / n / TARGET:.3f}")  # fmt: skip
    print(f"median seconds per refusal (pytest's time per case): {median:.3f}")
    for module in sorted(failed):
        for line in failed[module]:
            print(f"  not handled: {module}::{line}")
    return 0 if k / n >= TARGET else 1


if __name__ == "__main__":
    sys.exit(main())
