"""``grasplens plan``: the power-grasp plan of the paper "Power grasp on incomplete point
clouds" for an object on a table seen from one view.

The work is done by :func:`grasplens.planning.plan_grasp`; this module reads the input (a cloud
file, a depth image with intrinsics, or a rectified stereo pair with its calibration), moves it
into the world (table) frame with ``--camera-pose`` and prints or saves the plan.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import TYPE_CHECKING

import click

from grasplens._files import write_atomic
from grasplens.cli.common import Progress, cli, echo_json, progress_option, renamed

if TYPE_CHECKING:  # imported where used: `grasplens --help` stays light
    import numpy as np

    from grasplens.geometry.se3 import SE3
    from grasplens.learn.lssvm import LSSVMRegressor

__all__ = ["plan"]

PLAN_JSON = "plan.json"
REPORT_HTML = "report.html"
#: Upper bounds of --n-candidates and --n-orientations: the IK stage solves n x m problems of
#: up to ~0.15 s each, so the bounds keep a plan within minutes (the defaults, 10 x 8, take
#: about a second).
MAX_CANDIDATES = 100
MAX_ORIENTATIONS = 72


def _floats(text: str | None, count: int, option: str) -> list[float] | None:
    if text is None:
        return None
    try:
        values = [float(v) for v in text.replace(",", " ").split()]
    except ValueError:
        values = []
    if len(values) != count or not all(v == v and abs(v) != float("inf") for v in values):
        raise click.BadParameter(
            f"{text!r} is not {count} finite numbers separated by commas", param_hint=option
        )
    return values


def _camera_pose(text: str | None) -> SE3 | None:
    values = _floats(text, 7, "--camera-pose")
    if values is None:
        return None
    from grasplens.geometry.se3 import SE3

    quat = values[3:]
    if sum(q * q for q in quat) < 1e-12:
        raise click.BadParameter(
            f"{text!r} has a zero quaternion; expected x,y,z,qw,qx,qy,qz with a unit quaternion "
            "(wxyz), e.g. 0,0,0.5,0,1,0,0 for a camera 0.5 m above looking down",
            param_hint="--camera-pose",
        )
    return SE3(pos=(values[0], values[1], values[2]), quat=(quat[0], quat[1], quat[2], quat[3]))


def _read_lssvm(path: Path | None) -> LSSVMRegressor | None:
    if path is None:
        return None
    from grasplens.learn.lssvm import load_lssvm

    return load_lssvm(path)


def _input_cloud(
    cloud: Path | None,
    depth: Path | None,
    intrinsics: Path | None,
    stereo: tuple[Path, Path] | None,
    calib: Path | None,
    pose: SE3 | None,
    simulate: str | None = None,
    seed: int = 0,
) -> tuple[np.ndarray, str, np.ndarray | None]:
    """(the cloud (n, 3) in the world frame, a description of where it came from, the camera's
    position when the input knows it, else None)."""
    given = [name for name, v in (("CLOUD", cloud), ("--depth", depth), ("--stereo", stereo),
                                  ("--simulate", simulate)) if v is not None]  # fmt: skip
    if len(given) != 1:
        raise click.UsageError(
            "give one input: a CLOUD file, --depth DEPTH.png --intrinsics K.json, --stereo "
            "LEFT RIGHT --calib CALIB.json, or --simulate OBJECT "
            f"(got {', '.join(given) or 'none'})"
        )
    if simulate is not None:
        from grasplens.planning import simulated_cloud

        seen = simulated_cloud(simulate, seed=seed)
        source = f"a simulated depth camera's view of {simulate} on the table ({seen.context})"
        return seen.points, source, seen.viewpoint
    if cloud is not None:
        from grasplens.perception import read_cloud

        points = read_cloud(cloud)
        if pose is not None:
            points = pose.apply(points)
        return points, str(cloud), None
    if pose is None:
        raise click.UsageError(
            f"{given[0]} gives a cloud in the camera's frame; pass --camera-pose "
            "x,y,z,qw,qx,qy,qz (the camera's pose in the table's frame) so the arm can plan"
        )
    if depth is not None:
        if intrinsics is None:
            raise click.UsageError("--depth needs --intrinsics K.json (fx, fy, cx, cy in pixels)")
        from grasplens.perception.depth import depth_to_cloud, read_depth_png, read_intrinsics

        image = read_depth_png(depth)
        cloud_world = depth_to_cloud(image, read_intrinsics(intrinsics), pose_world_cam=pose)
        return cloud_world, str(depth), None
    assert stereo is not None
    if calib is None:
        raise click.UsageError("--stereo needs --calib CALIB.json (fx, cx, cy, baseline)")
    from grasplens.perception.stereo import (
        read_stereo_calibration,
        read_stereo_pair,
        stereo_to_cloud,
    )

    left, right = read_stereo_pair(*stereo)
    calibration = read_stereo_calibration(calib)
    cloud_world = stereo_to_cloud(left, right, calibration, pose_world_cam=pose)
    return cloud_world, f"{stereo[0]} + {stereo[1]}", None


@cli.command()
@click.argument("cloud", required=False, type=click.Path(dir_okay=False, path_type=Path))
@click.option("--task", type=click.Choice(["handover", "explore"]), default="handover",
              show_default=True,
              help="handover: hold one end of the long axis; explore: grasp the top.")  # fmt: skip
@click.option("--depth", type=click.Path(dir_okay=False, path_type=Path), default=None,
              help="A 16-bit depth PNG in millimetres (instead of CLOUD).")  # fmt: skip
@click.option("--intrinsics", type=click.Path(dir_okay=False, path_type=Path), default=None,
              help='JSON {"fx", "fy", "cx", "cy"} in pixels, for --depth.')  # fmt: skip
@click.option("--stereo", nargs=2, type=click.Path(dir_okay=False, path_type=Path), default=None,
              metavar="LEFT RIGHT", help="A rectified stereo pair (instead of CLOUD).")  # fmt: skip
@click.option("--calib", type=click.Path(dir_okay=False, path_type=Path), default=None,
              help='JSON {"fx", "cx", "cy", "baseline"} (pixels, m), for --stereo.')  # fmt: skip
@click.option("--simulate", default=None, metavar="OBJECT",
              help="Instead of CLOUD: what a simulated depth camera sees of a built-in "
                   "object on the table (e.g. cylinder:0.03x0.12), noise from --seed.")  # fmt: skip
@click.option("--camera-pose", default=None, metavar="X,Y,Z,QW,QX,QY,QZ",
              help="The camera's pose in the table's frame (m, unit quaternion wxyz); needed "
                   "for --depth and --stereo, moves a camera-frame CLOUD.")  # fmt: skip
@click.option("--viewpoint", default=None, metavar="X,Y,Z",
              help="Camera position in the table's frame, m, to orient normals (default: the "
                   "camera pose's; none: away from the object's centre).")  # fmt: skip
@click.option("--n-candidates", "n_candidates", type=click.IntRange(min=1, max=MAX_CANDIDATES),
              default=10, show_default=True,
              help="Best candidate points tried on the arm (each costs --n-orientations IK "
                   "problems).")  # fmt: skip
@click.option("--n-orientations", "n_orientations",
              type=click.IntRange(min=1, max=MAX_ORIENTATIONS), default=8, show_default=True,
              help="Hand orientations about each normal (72: every 5 degrees).")  # fmt: skip
@click.option("--n", "old_n", type=click.IntRange(min=1, max=MAX_CANDIDATES), default=None,
              hidden=True)  # the old spelling of --n-candidates  # fmt: skip
@click.option("--m", "old_m", type=click.IntRange(min=1, max=MAX_ORIENTATIONS), default=None,
              hidden=True)  # the old spelling of --n-orientations  # fmt: skip
@click.option("--seed", type=click.IntRange(min=0, max=2**32 - 1), default=0, show_default=True,
              help="Seed of RANSAC and of the IK restarts.")  # fmt: skip
@click.option(
    "--max-span",
    type=click.FloatRange(min=0, min_open=True),
    default=None,
    help="Widest object the hand closes round, m (default: the SDH-2's open ccyl).",
)
@click.option("--lssvm", "lssvm_path", type=click.Path(dir_okay=False, path_type=Path),
              default=None, help="The learned curvature model for v(p): lssvm.json or "
              "session.json of `grasplens plan-session --out`; default the neutral prior "
              "0.5.")  # fmt: skip
@click.option("--json", "as_json", is_flag=True, help="Print the plan as JSON.")
@click.option("--out", type=click.Path(file_okay=False, path_type=Path), default=None,
              help="Folder for plan.json, plan_views.png and report.html.")  # fmt: skip
@progress_option
def plan(cloud: Path | None, task: str, depth: Path | None, intrinsics: Path | None,
         stereo: tuple[Path, Path] | None, calib: Path | None, camera_pose: str | None,
         viewpoint: str | None, n_candidates: int, n_orientations: int, old_n: int | None,
         old_m: int | None, seed: int, max_span: float | None, lssvm_path: Path | None,
         as_json: bool, out: Path | None, simulate: str | None,
         progress: bool) -> None:  # fmt: skip
    """Plan a power grasp of the object on the table: its size, smooth regions, ranked
    candidate points, and the hand pose and arm joints of highest manipulability.

    CLOUD is a PLY, XYZ or NPY cloud (N x 3, metres) in the table's frame (top z = 0, the
    Panda's base 0.55 m along -x from the table's centre), or in the camera's frame with
    --camera-pose. An object wider than the hand is reported, not planned.

    The hand pose is the TCP's (where the closed fingers meet) on the chosen point, the palm's
    z axis along the inward normal; joints are the Panda's 7, radians. In the examples,
    scan.ply, depth.png, left.png, right.png, K.json and calib.json stand for your own files;
    --simulate needs none.

    \b
    Examples:
      grasplens plan --simulate cylinder:0.03x0.12 --task explore --out plan-out
      grasplens plan scan.ply --task explore --viewpoint -0.35,-0.05,0.4
      grasplens plan scan.ply --lssvm session-out/lssvm.json
      grasplens plan scan.ply --json > plan.json
      grasplens plan --depth depth.png --intrinsics K.json \\
          --camera-pose -0.35,-0.05,0.4,0.286,-0.699,0.606,-0.248 --out plan-out
      grasplens plan --stereo left.png right.png --calib calib.json \\
          --camera-pose -0.35,-0.05,0.4,0.286,-0.699,0.606,-0.248 --task handover
    """
    from grasplens.planning import plan_grasp

    if max_span is not None and not max_span < float("inf"):  # NaN passes FloatRange
        raise click.BadParameter(f"{max_span!r} is not a finite span in metres",
                                 param_hint="--max-span")  # fmt: skip
    n = renamed("--n", "--n-candidates", old_n, n_candidates, default=10)
    m = renamed("--m", "--n-orientations", old_m, n_orientations, default=8)
    pose = _camera_pose(camera_pose)
    vp = _floats(viewpoint, 3, "--viewpoint")
    lssvm = _read_lssvm(lssvm_path)  # a bad model file is refused before the cloud is read
    points, source, camera = _input_cloud(cloud, depth, intrinsics, stereo, calib, pose,
                                          simulate, seed)  # fmt: skip
    if vp is None and pose is not None:
        vp = [float(v) for v in pose.translation]
    if vp is None and camera is not None:
        vp = [float(v) for v in camera]
    eye = None if vp is None else (vp[0], vp[1], vp[2])
    with Progress("planning", enabled=progress, unit="candidates") as bar:
        result = plan_grasp(points, task, viewpoint=eye, n=n, m=m, seed=seed, max_span=max_span,
                            lssvm=lssvm, progress=bar)  # fmt: skip
    document = {"source": source, **result.to_dict()}
    if out is not None:
        from grasplens.errors import PlanningError
        from grasplens.report import write_report
        from grasplens.report.planning import planning_sections

        try:
            out.mkdir(parents=True, exist_ok=True)
            write_atomic(out / PLAN_JSON, json.dumps(document, indent=2) + "\n")
        except OSError as exc:
            raise PlanningError(f"cannot write the plan to '{out}': {exc}") from exc
        sections = planning_sections(result, out)
        meta = {"input": source, "task": task, "candidates": n, "orientations": m, "seed": seed}
        write_report(out / REPORT_HTML, "grasplens: power grasp plan", sections, meta)
    if as_json:
        echo_json(document)
    else:
        from grasplens.report.planning import plan_summary

        for line in plan_summary(result):
            click.echo(line)
    if out is not None:
        click.echo(f"plan.json, plan_views.png and report.html -> {out}", err=True)
