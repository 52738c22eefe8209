"""Bad inputs of ``plan``, ``plan-session`` and ``objects``: each is one ``error:`` line naming
the bad value, and no output is written (see tests/bad_inputs/conftest.py)."""

from __future__ import annotations

import io
import json

import cv2
import numpy as np
import pytest

from tests.bad_inputs.catalogue import GARBAGE, OUT, UNTOUCHED, Case, Files, assert_refused


def _npy(array: np.ndarray) -> bytes:
    buffer = io.BytesIO()
    np.save(buffer, array, allow_pickle=True)
    return buffer.getvalue()


def _png(image: np.ndarray) -> bytes:
    ok, data = cv2.imencode(".png", image)
    assert ok
    return data.tobytes()


_RNG = np.random.default_rng(0)
#: A table top (z = 0) and a 6 cm cube on it: a cloud the planner accepts.
_CLOUD = _npy(np.vstack([
    np.column_stack([_RNG.uniform(-0.3, 0.3, (3000, 2)), np.zeros(3000)]),
    _RNG.uniform((-0.03, -0.03, 0.0), (0.03, 0.03, 0.06), (1500, 3)),
]))  # fmt: skip
_K = json.dumps({"fx": 200, "fy": 200, "cx": 80, "cy": 60})
_CALIB = json.dumps({"fx": 200, "cx": 80, "cy": 60, "baseline": 0.06})
_DEPTH = _png(np.full((120, 160), 500, dtype=np.uint16))
_IMAGE = _png(np.zeros((120, 160, 3), dtype=np.uint8))
_POSE = ("--camera-pose", "0,0,0.5,0,1,0,0")
_PLY_HEAD = "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"


def _plan(id: str, *argv: str, names: tuple[str, ...] = (), files: Files | None = None) -> Case:
    """``plan ... --out {tmp}/o`` with ``{tmp}/c.npy`` a good cloud (unless ``files`` says)."""
    return Case(f"plan-{id}", ("plan", *argv, *OUT, "--no-progress"), names=names,
                untouched=UNTOUCHED, files={"c.npy": _CLOUD, **(files or {})})  # fmt: skip


_C = "{tmp}/c.npy"
_LSSVM = {"format": "grasplens.lssvm/1", "gamma": 1.0, "sigma": 0.01}

PLAN = [
    _plan("no-input", names=("give one input", "none")),
    _plan("cloud-and-simulate", _C, "--simulate", "mug", names=("CLOUD", "--simulate")),
    _plan("missing-cloud", "{tmp}/nosuch.ply", names=("nosuch.ply", "does not exist")),
    _plan(
        "cloud-of-another-suffix",
        "{tmp}/c.obj",
        names=("c.obj", ".npy"),
        files={"c.obj": "v 0 0 0\n"},
    ),  # fmt: skip
    _plan("cloud-is-a-folder", "{tmp}", names=("directory",)),
    _plan("empty-ply", "{tmp}/c.ply", names=("c.ply",), files={"c.ply": ""}),
    _plan("garbage-ply", "{tmp}/c.ply", names=("c.ply",), files={"c.ply": GARBAGE}),
    _plan(
        "ply-without-end-header", "{tmp}/c.ply", names=("end_header",), files={"c.ply": _PLY_HEAD}
    ),  # fmt: skip
    _plan(
        "ply-without-z",
        "{tmp}/c.ply",
        names=("x, y and z",),
        files={"c.ply": _PLY_HEAD + "end_header\n0 0\n1 0\n0 1\n"},
    ),  # fmt: skip
    _plan(
        "ply-truncated",
        "{tmp}/c.ply",
        names=("c.ply", "truncated"),
        files={"c.ply": _PLY_HEAD + "property float z\nend_header\n0 0 0\n"},
    ),  # fmt: skip
    _plan(
        "ply-big-endian",
        "{tmp}/c.ply",
        names=("binary_big_endian",),
        files={"c.ply": "ply\nformat binary_big_endian 1.0\nend_header\n"},
    ),  # fmt: skip
    _plan(
        "ply-negative-count",
        "{tmp}/c.ply",
        names=("-3",),
        files={"c.ply": "ply\nformat ascii 1.0\nelement vertex -3\nend_header\n"},
    ),  # fmt: skip
    _plan(
        "xyz-two-numbers", "{tmp}/c.xyz", names=("line 2",), files={"c.xyz": "0 0 0\n1 2\n"}
    ),  # fmt: skip
    _plan(
        "xyz-words", "{tmp}/c.xyz", names=("line 1", "north"), files={"c.xyz": "north east up\n"}
    ),  # fmt: skip
    _plan("xyz-empty", "{tmp}/c.xyz", names=("c.xyz", "no points"), files={"c.xyz": ""}),
    _plan(
        "npy-of-2d-points",
        "{tmp}/p.npy",
        names=("p.npy", "(5, 2)"),
        files={"p.npy": _npy(np.zeros((5, 2)))},
    ),  # fmt: skip
    _plan(
        "npy-of-objects",
        "{tmp}/p.npy",
        names=("p.npy",),
        files={"p.npy": _npy(np.array([{"x": 1}] * 3, dtype=object))},
    ),  # fmt: skip
    _plan(
        "npy-empty",
        "{tmp}/p.npy",
        names=("p.npy", "no points"),
        files={"p.npy": _npy(np.zeros((0, 3)))},
    ),  # fmt: skip
    _plan(
        "npy-all-nan",
        "{tmp}/p.npy",
        names=("p.npy", "finite"),
        files={"p.npy": _npy(np.full((10, 3), np.nan))},
    ),  # fmt: skip
    _plan("npy-garbage", "{tmp}/p.npy", names=("p.npy",), files={"p.npy": GARBAGE}),
    _plan("two-points", "{tmp}/p.npy", names=("2",), files={"p.npy": _npy(np.eye(3)[:2])}),
    _plan(
        "camera-pose-six-numbers",
        _C,
        "--camera-pose",
        "0,0,0.5,1,0,0",
        names=("--camera-pose", "7"),
    ),  # fmt: skip
    _plan("camera-pose-nan", _C, "--camera-pose", "0,0,nan,1,0,0,0", names=("--camera-pose",)),
    _plan(
        "camera-pose-zero-quaternion",
        _C,
        "--camera-pose",
        "0,0,0.5,0,0,0,0",
        names=("--camera-pose", "zero quaternion"),
    ),  # fmt: skip
    _plan("camera-pose-words", _C, "--camera-pose", "above", names=("--camera-pose", "above")),
    _plan("viewpoint-two-numbers", _C, "--viewpoint", "0,0", names=("--viewpoint", "0,0")),
    _plan("viewpoint-infinite", _C, "--viewpoint", "0,0,inf", names=("--viewpoint",)),
    _plan("n-candidates-zero", _C, "--n-candidates", "0", names=("--n-candidates", "0")),
    _plan("n-candidates-too-many", _C, "--n-candidates", "101", names=("--n-candidates", "101")),
    _plan("n-candidates-text", _C, "--n-candidates", "all", names=("--n-candidates", "all")),
    _plan("n-orientations-zero", _C, "--n-orientations", "0", names=("--n-orientations", "0")),
    _plan("n-orientations-73", _C, "--n-orientations", "73", names=("--n-orientations", "73")),
    _plan("old-n-zero", _C, "--n", "0", names=("--n", "0")),
    _plan("old-m-too-many", _C, "--m", "100", names=("--m", "100")),
    _plan(
        "old-and-new-n", _C, "--n", "3", "--n-candidates", "4", names=("--n", "--n-candidates")
    ),  # fmt: skip
    _plan("seed-negative", _C, "--seed", "-1", names=("--seed", "-1")),
    _plan("max-span-zero", _C, "--max-span", "0", names=("--max-span", "0")),
    _plan("max-span-negative", _C, "--max-span", "-0.1", names=("--max-span", "-0.1")),
    _plan("max-span-nan", _C, "--max-span", "nan", names=("--max-span", "nan")),
    _plan("max-span-infinite", _C, "--max-span", "inf", names=("--max-span", "inf")),
    _plan("unknown-task", _C, "--task", "grab", names=("--task", "grab")),
    _plan("lssvm-missing", _C, "--lssvm", "{tmp}/nosuch.json", names=("nosuch.json",)),
    _plan(
        "lssvm-garbage",
        _C,
        "--lssvm",
        "{tmp}/m.json",
        names=("m.json",),
        files={"m.json": GARBAGE},
    ),  # fmt: skip
    _plan(
        "lssvm-other-format",
        _C,
        "--lssvm",
        "{tmp}/m.json",
        names=("sklearn",),
        files={"m.json": '{"format": "sklearn"}'},
    ),  # fmt: skip
    _plan(
        "lssvm-missing-keys",
        _C,
        "--lssvm",
        "{tmp}/m.json",
        names=("m.json", "lacks"),
        files={"m.json": json.dumps(_LSSVM)},
    ),  # fmt: skip
    _plan(
        "lssvm-too-many-samples",
        _C,
        "--lssvm",
        "{tmp}/m.json",
        names=("m.json", "20,001 samples"),
        files={
            "m.json": json.dumps(
                {
                    **_LSSVM,
                    "X": [[0.0]] * 20_001,
                    "y": [0.0] * 20_001,
                    "alpha": [0.0] * 20_001,
                    "b": 0.0,
                }
            )
        },
    ),  # fmt: skip
    _plan(
        "lssvm-nested-too-deep",
        _C,
        "--lssvm",
        "{tmp}/m.json",
        names=("m.json", "deep"),
        files={"m.json": "[" * 300 + "]" * 300},
    ),  # fmt: skip
    _plan("lssvm-a-folder", _C, "--lssvm", "{tmp}", names=("--lssvm", "directory")),
    _plan(
        "depth-without-intrinsics",
        "--depth",
        "{tmp}/d.png",
        *_POSE,
        names=("--intrinsics",),
        files={"d.png": _DEPTH},
    ),  # fmt: skip
    _plan(
        "depth-without-camera-pose",
        "--depth",
        "{tmp}/d.png",
        "--intrinsics",
        "{tmp}/k.json",
        names=("--camera-pose",),
        files={"d.png": _DEPTH, "k.json": _K},
    ),  # fmt: skip
    _plan(
        "depth-missing",
        "--depth",
        "{tmp}/nosuch.png",
        "--intrinsics",
        "{tmp}/k.json",
        *_POSE,
        names=("nosuch.png",),
        files={"k.json": _K},
    ),  # fmt: skip
    _plan(
        "depth-garbage",
        "--depth",
        "{tmp}/d.png",
        "--intrinsics",
        "{tmp}/k.json",
        *_POSE,
        names=("d.png",),
        files={"d.png": GARBAGE, "k.json": _K},
    ),  # fmt: skip
    _plan(
        "depth-of-colour",
        "--depth",
        "{tmp}/d.png",
        "--intrinsics",
        "{tmp}/k.json",
        *_POSE,
        names=("d.png",),
        files={"d.png": _IMAGE, "k.json": _K},
    ),  # fmt: skip
    _plan(
        "intrinsics-missing-key",
        "--depth",
        "{tmp}/d.png",
        "--intrinsics",
        "{tmp}/k.json",
        *_POSE,
        names=("k.json", "cy"),
        files={"d.png": _DEPTH, "k.json": '{"fx": 200, "fy": 200, "cx": 80}'},
    ),  # fmt: skip
    _plan(
        "intrinsics-negative-focal",
        "--depth",
        "{tmp}/d.png",
        "--intrinsics",
        "{tmp}/k.json",
        *_POSE,
        names=("k.json", "fx"),
        files={"d.png": _DEPTH, "k.json": _K.replace("200", "-200", 1)},
    ),  # fmt: skip
    _plan(
        "intrinsics-garbage",
        "--depth",
        "{tmp}/d.png",
        "--intrinsics",
        "{tmp}/k.json",
        *_POSE,
        names=("k.json",),
        files={"d.png": _DEPTH, "k.json": GARBAGE},
    ),  # fmt: skip
    _plan(
        "intrinsics-too-large",
        "--depth",
        "{tmp}/d.png",
        "--intrinsics",
        "{tmp}/k.json",
        *_POSE,
        names=("k.json", "65,537 bytes"),
        files={"d.png": _DEPTH, "k.json": _K + " " * (65_537 - len(_K))},
    ),  # fmt: skip
    _plan(
        "stereo-without-calib",
        "--stereo",
        "{tmp}/l.png",
        "{tmp}/r.png",
        *_POSE,
        names=("--calib",),
        files={"l.png": _IMAGE, "r.png": _IMAGE},
    ),  # fmt: skip
    _plan(
        "stereo-missing-image",
        "--stereo",
        "{tmp}/l.png",
        "{tmp}/nosuch.png",
        "--calib",
        "{tmp}/c.json",
        *_POSE,
        names=("nosuch.png",),
        files={"l.png": _IMAGE, "c.json": _CALIB},
    ),  # fmt: skip
    _plan(
        "stereo-of-two-sizes",
        "--stereo",
        "{tmp}/l.png",
        "{tmp}/r.png",
        "--calib",
        "{tmp}/c.json",
        *_POSE,
        names=("l.png", "r.png", "size"),
        files={"l.png": _IMAGE, "r.png": _png(np.zeros((60, 80, 3), np.uint8)), "c.json": _CALIB},
    ),  # fmt: skip
    _plan(
        "calib-zero-baseline",
        "--stereo",
        "{tmp}/l.png",
        "{tmp}/r.png",
        "--calib",
        "{tmp}/c.json",
        *_POSE,
        names=("c.json", "baseline"),
        files={"l.png": _IMAGE, "r.png": _IMAGE, "c.json": _CALIB.replace("0.06", "0")},
    ),  # fmt: skip
    _plan("simulate-unknown-object", "--simulate", "teapot", names=("teapot",)),
    _plan("simulate-bad-size", "--simulate", "sphere:-1", names=("sphere:-1",)),
    Case(
        "plan-out-is-a-file",
        ("plan", _C, "--out", "{tmp}/afile"),
        names=("afile",),
        files={"c.npy": _CLOUD, "afile": "x"},
    ),  # fmt: skip
    _plan("unknown-option", _C, "--candidates", "3", names=("--candidates",)),
]


# ------------------------------------------------------------------------------ plan-session
def _session(id: str, *argv: str, names: tuple[str, ...] = (), files: Files | None = None) -> Case:
    return Case(f"plan-session-{id}", ("plan-session", *argv, *OUT, "--no-progress"),
                names=names, untouched=UNTOUCHED, files=files or {})  # fmt: skip


SESSION = [
    _session("trials-zero", "--trials", "0", names=("--trials", "0")),
    _session("trials-negative", "--trials", "-2", names=("--trials", "-2")),
    _session("trials-beyond-the-range", "--trials", "10001", names=("--trials", "10001")),
    _session("trials-text", "--trials", "some", names=("--trials", "some")),
    _session(
        "more-grasps-than-the-model-holds", "--trials", "2000", names=("24,000 grasps", "20,000")
    ),  # fmt: skip
    _session("unknown-object", "--object", "teapot", names=("teapot",)),
    _session("empty-object", "--object", "", names=("''",)),
    _session("bad-object-size", "--object", "box:abc", names=("box:abc",)),
    _session(
        "negative-object-size", "--object", "cylinder:-0.03x0.1", names=("cylinder:-0.03x0.1",)
    ),  # fmt: skip
    _session(
        "mesh-file-as-object",
        "--object",
        "{tmp}/m.obj",
        names=("m.obj",),
        files={"m.obj": "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n"},
    ),  # fmt: skip
    _session("unknown-test-object", "--test-object", "teapot", names=("teapot",)),
    _session("bad-test-object-size", "--test-object", "sphere:-0.1", names=("sphere:-0.1",)),
    _session("seed-negative", "--seed", "-1", names=("--seed", "-1")),
    _session("seed-too-large", "--seed", str(2**63), names=("--seed",)),
    Case(
        "plan-session-out-is-a-file",
        ("plan-session", "--trials", "1", "--out", "{tmp}/afile"),
        names=("afile",),
        files={"afile": "x"},
    ),  # fmt: skip
    _session("unknown-option", "--sessions", "2", names=("--sessions",)),
]


# ------------------------------------------------------------------------------------ objects
def _show(id: str, *argv: str, names: tuple[str, ...] = (), files: Files | None = None) -> Case:
    return Case(f"objects-show-{id}", ("objects", "show", *argv), names=names, files=files or {})


OBJECTS = [
    Case("objects-list-unknown-option", ("objects", "list", "--all"), names=("--all",)),
    Case("objects-unknown-command", ("objects", "describe", "mug"), names=("describe",)),
    _show("no-object", names=("OBJECT",)),
    _show("unknown-object", "teapot", names=("teapot",)),
    _show("bad-size", "box:abc", names=("box:abc",)),
    _show("zero-size", "box:0x0.1x0.1", names=("box:0x0.1x0.1",)),
    _show("negative-radius", "sphere:-0.03", names=("sphere:-0.03",)),
    _show("mass-zero", "mug", "--mass", "0", names=("mass", "0")),
    _show("mass-negative", "mug", "--mass", "-1", names=("mass", "-1")),
    _show("mass-nan", "mug", "--mass", "nan", names=("mass", "nan")),
    _show("mass-huge", "mug", "--mass", "1e300", names=("mass", "1e+300")),
    _show("mass-text", "mug", "--mass", "heavy", names=("--mass", "heavy")),
    _show(
        "density-zero",
        "{tmp}/m.obj",
        "--density",
        "0",
        names=("density", "0"),
        files={
            "m.obj": "v 0 0 0\nv 0.1 0 0\nv 0 0.1 0\nv 0 0 0.1\nf 1 3 2\nf 1 2 4\n"
            "f 1 4 3\nf 2 3 4\n"
        },
    ),  # fmt: skip
    _show("density-tiny", "mug", "--density", "1e-300", names=("density", "1e-300")),
    _show("density-nan", "mug", "--density", "nan", names=("density", "nan")),
    _show("density-text", "mug", "--density", "light", names=("--density", "light")),
    _show(
        "unknown-decomposition",
        "mug",
        "--decomposition",
        "vhacd4",
        names=("--decomposition", "vhacd4"),
    ),  # fmt: skip
    _show("a-folder", "{tmp}", names=("directory",)),
    _show("empty-mesh", "{tmp}/e.obj", names=("e.obj", "0 faces"), files={"e.obj": ""}),
    _show("garbage-stl", "{tmp}/g.stl", names=("g.stl",), files={"g.stl": GARBAGE}),
    _show("missing-mesh", "{tmp}/nosuch.obj", names=("nosuch.obj",)),
]

CASES = [*PLAN, *SESSION, *OBJECTS]


@pytest.mark.parametrize("case", CASES, ids=[c.id for c in CASES])
def test_refused(case, tmp_path, monkeypatch):
    monkeypatch.setenv("MUJOCO_GL", "egl")
    assert_refused(case, tmp_path)
