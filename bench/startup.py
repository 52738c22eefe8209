"""How long a ``grasplens`` command takes from start to exit, beside ``python -c pass``.

Each command runs as a fresh process, ``--repeats`` times (median; at least 7), after one
untimed run that warms the file cache (and, for the mesh run, the convex decomposition cache):
``grasplens --help``, a 10-hypothesis run of the built-in box, a 10-hypothesis run of a mesh
file (``--mesh``; default YCB's tomato soup can under /work/shared/data/ycb when present, else
a small hexagonal prism written here), and ``python -c "import grasplens"``. Every figure is
printed with the baseline (an interpreter that starts and exits), their ratio and difference,
and with the target of issue 17 where it has one (box run 0.4 s, import 0.1 s; targets are for
a machine where ``python -c pass`` takes about 10-20 ms). Then the ten largest cumulative import
times of the built-in run (``python -X importtime``): what a run still waits for.

The runs use a temporary cache folder (``GRASPLENS_CACHE_DIR``) and output folders, never the
user's. To time another tree, put it first on ``PYTHONPATH``; the subprocesses inherit it.

    python bench/startup.py
    python bench/startup.py --repeats 11 --mesh path/to/part.obj
"""

from __future__ import annotations

import argparse
import os
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

YCB_MESH = Path("/work/shared/data/ycb/YcbTomatoSoupCan/textured_simple_reoriented.obj")
TARGETS = {"simulate box": 0.4, "import grasplens": 0.1}  # issue 17, seconds


def prism_obj(path: Path, sides: int = 6, radius: float = 0.03, height: float = 0.1) -> Path:
    """A closed hexagonal prism as an OBJ file (metres), written without any mesh library."""
    import math

    lines = []
    for z in (-height / 2, height / 2):
        for k in range(sides):
            angle = 2 * math.pi * k / sides
            lines.append(f"v {radius * math.cos(angle):.6f} {radius * math.sin(angle):.6f} {z}")
    lines += [f"v 0 0 {-height / 2}", f"v 0 0 {height / 2}"]
    bottom, top = 2 * sides + 1, 2 * sides + 2  # OBJ indices start at 1
    for k in range(sides):
        a, b = k + 1, (k + 1) % sides + 1
        lines += [f"f {a} {b} {b + sides}", f"f {a} {b + sides} {a + sides}"]
        lines += [f"f {bottom} {b} {a}", f"f {top} {a + sides} {b + sides}"]
    path.write_text("\n".join(lines) + "\n")
    return path


def grasplens_command() -> list[str]:
    """The console script beside this interpreter, else ``python -m grasplens``."""
    script = Path(sys.executable).with_name("grasplens")
    return [str(script)] if script.is_file() else [sys.executable, "-m", "grasplens"]


def wall_time(argv: list[str], env: dict[str, str], before: list[str] | None = None) -> float:
    """Seconds from start to exit of one process (``before`` is removed first, untimed)."""
    for folder in before or []:
        shutil.rmtree(folder, ignore_errors=True)
    start = time.perf_counter()
    done = subprocess.run(argv, env=env, capture_output=True, text=True)
    seconds = time.perf_counter() - start
    if done.returncode != 0:
        raise SystemExit(f"{' '.join(argv)} failed ({done.returncode}):\n{done.stderr}")
    return seconds


def median_time(argv: list[str], env: dict[str, str], repeats: int, out: str | None) -> float:
    clear = [out] if out else None
    wall_time(argv, env, clear)  # warms the file cache (and the decomposition cache)
    return statistics.median(wall_time(argv, env, clear) for _ in range(repeats))


def import_times(argv: list[str], env: dict[str, str], top: int) -> list[tuple[float, str]]:
    """The ``top`` largest cumulative import times (s) of one run of ``argv`` (python)."""
    done = subprocess.run([argv[0], "-X", "importtime", *argv[1:]], env=env,
                          capture_output=True, text=True)  # fmt: skip
    rows = []
    for line in done.stderr.splitlines():
        if not line.startswith("import time:") or "cumulative" in line:
            continue
        _self, cumulative, name = line[len("import time:") :].split("|")
        rows.append((int(cumulative) / 1e6, name.rstrip()))
    return sorted(rows, reverse=True)[:top]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=7, help="timed runs per command (>= 7)")
    parser.add_argument("--mesh", type=Path, default=None, help="mesh file of the mesh run")
    parser.add_argument("--top", type=int, default=10, help="import-time rows to print")
    args = parser.parse_args()
    repeats = max(7, args.repeats)
    work = Path(tempfile.mkdtemp(prefix="grasplens-startup-"))
    try:
        mesh = args.mesh or (YCB_MESH if YCB_MESH.is_file() else prism_obj(work / "prism.obj"))
        env = {**os.environ, "GRASPLENS_CACHE_DIR": str(work / "cache")}
        grasplens = grasplens_command()
        run = ["--hypotheses", "10", "--out"]  # as a user types it (the bar goes to stderr)
        commands = {
            "python -c pass": ([sys.executable, "-c", "pass"], None),
            "import grasplens": ([sys.executable, "-c", "import grasplens"], None),
            "grasplens --help": ([*grasplens, "--help"], None),
            "simulate box": ([*grasplens, "simulate", "box", *run, str(work / "box")], "box"),
            "simulate mesh": ([*grasplens, "simulate", str(mesh), *run, str(work / "mesh")],
                              "mesh"),
        }  # fmt: skip
        seconds = {
            name: median_time(argv, env, repeats, str(work / out) if out else None)
            for name, (argv, out) in commands.items()
        }
        base = seconds["python -c pass"]
        print(f"whole-process wall time, median of {repeats} (Python {sys.version.split()[0]}, "
              f"{' '.join(grasplens)}); mesh: {mesh}")  # fmt: skip
        print(f"{'command':<20}{'time (s)':>10}{'baseline (s)':>14}{'ratio':>8}"
              f"{'difference (s)':>16}{'target (s)':>12}")  # fmt: skip
        for name, value in seconds.items():
            target = f"{TARGETS[name]:.2f}" if name in TARGETS else "-"
            print(f"{name:<20}{value:>10.3f}{base:>14.3f}{value / base:>8.1f}"
                  f"{value - base:>16.3f}{target:>12}")  # fmt: skip
        argv = [sys.executable, "-m", "grasplens", "simulate", "box", *run, str(work / "imp")]
        print(f"\nlargest cumulative import times of `grasplens simulate box {' '.join(run)} ...`:")
        for cumulative, name in import_times(argv, env, args.top):
            print(f"  {cumulative:8.3f} s  {name.strip()}")
    finally:
        shutil.rmtree(work, ignore_errors=True)


if __name__ == "__main__":
    main()
