"""plan_grasp on simulated partial, noisy clouds: the size, the chosen point and its normal."""

from __future__ import annotations

import json
import os

os.environ.setdefault("MUJOCO_GL", "egl")  # effective only if mujoco is not imported yet

import numpy as np  # noqa: E402
import pytest  # noqa: E402
from numpy.testing import assert_allclose  # noqa: E402

from grasplens.errors import PlanningError  # noqa: E402
from grasplens.geometry.se3 import SE3  # noqa: E402
from grasplens.planning import build_arm  # noqa: E402
from grasplens.planning.pipeline import hand_span, plan_grasp, simulated_cloud  # noqa: E402

BOX = "box:0.06x0.08x0.1"  # rests on its 8 x 10 cm face: 10 x 8 cm footprint, 6 cm high
CYLINDER = "cylinder:0.03x0.12"  # upright on table:0: 6 cm across, 12 cm high


pytestmark = pytest.mark.needs_gl


@pytest.fixture(scope="module")
def arm():
    return build_arm()


@pytest.fixture(scope="module")
def box_cloud():
    return simulated_cloud(BOX, seed=1)


@pytest.fixture(scope="module")
def cylinder_cloud():
    return simulated_cloud(CYLINDER, seed=2)


def _angle_deg(a: np.ndarray, b: np.ndarray) -> float:
    cos = a @ b / (np.linalg.norm(a) * np.linalg.norm(b))
    return float(np.degrees(np.arccos(np.clip(cos, -1.0, 1.0))))


def _box_face(point: np.ndarray, pose_world_obj: SE3, half: np.ndarray) -> tuple[float, np.ndarray]:
    """Distance (m) of a world point to the box's surface and the outward normal of its face."""
    local = pose_world_obj.inverse().apply(point[None])[0]
    gaps = half - np.abs(local)  # distance to each pair of faces, >= 0 inside
    axis = int(np.argmin(np.abs(gaps)))
    normal_obj = np.zeros(3)
    normal_obj[axis] = np.sign(local[axis])
    return float(abs(gaps[axis])), pose_world_obj.rotation @ normal_obj


@pytest.mark.parametrize("task", ["handover", "explore"])
def test_box_size_and_the_chosen_point_on_a_face_with_its_normal(arm, box_cloud, task) -> None:
    plan = plan_grasp(box_cloud.points, task, viewpoint=box_cloud.viewpoint, arm=arm, n=6, m=6)
    assert_allclose(plan.box.size, (0.10, 0.08, 0.06), atol=0.01)
    assert plan.chosen is not None, plan.reason
    point, normal = plan.chosen.point, plan.chosen.normal
    gap, face_normal = _box_face(point, box_cloud.pose_world_obj, np.array([0.03, 0.04, 0.05]))
    assert gap < 0.004  # on the surface (depth noise ~0.5 mm here)
    assert _angle_deg(normal, face_normal) < 10.0
    # The hand's palm faces the surface: TCP z = -normal.
    assert _angle_deg(plan.chosen.configuration.pose_world_tcp.rotation[:, 2], -normal) < 1e-6
    along = (point - plan.box.center) @ plan.box.axes[0] / (plan.box.size[0] / 2)
    if task == "explore":
        assert _angle_deg(face_normal, np.array([0.0, 0.0, 1.0])) < 1e-6  # the top
    else:
        assert abs(along) > 0.3  # towards one end of the 10 cm axis
        ends = (plan.candidates.points - plan.box.center) @ plan.box.axes[0]
        assert (np.sign(ends) == np.sign(along)).all()  # every candidate at that end


def test_cylinder_size_and_a_radial_normal_for_handover(arm, cylinder_cloud) -> None:
    plan = plan_grasp(
        cylinder_cloud.points, "handover", viewpoint=cylinder_cloud.viewpoint, arm=arm, n=6, m=6
    )
    length, width, height = plan.box.size
    assert_allclose([length, width, height], (0.06, 0.06, 0.12), atol=0.01)
    assert plan.chosen is not None, plan.reason
    point, normal = plan.chosen.point, plan.chosen.normal
    axis_xy = cylinder_cloud.pose_world_obj.translation[:2]
    radial = np.array([*(point[:2] - axis_xy), 0.0])
    assert abs(np.linalg.norm(radial) - 0.03) < 0.004  # on the side
    assert _angle_deg(normal, radial) < 12.0


def test_explore_on_the_cylinder_picks_the_top_disc(arm, cylinder_cloud) -> None:
    plan = plan_grasp(
        cylinder_cloud.points, "explore", viewpoint=cylinder_cloud.viewpoint, arm=arm, n=4, m=4
    )
    assert plan.chosen is not None, plan.reason
    assert plan.chosen.point[2] == pytest.approx(0.12, abs=0.004)
    assert _angle_deg(plan.chosen.normal, np.array([0.0, 0.0, 1.0])) < 10.0


def test_an_object_wider_than_the_hand_is_flagged_not_planned(arm, box_cloud) -> None:
    plan = plan_grasp(box_cloud.points, viewpoint=box_cloud.viewpoint, arm=arm, max_span=0.05)
    assert plan.too_big and plan.chosen is None and plan.candidates is None
    assert "too big for the hand: the object is 0.08" in plan.reason
    data = json.loads(json.dumps(plan.to_dict()))
    assert data["bbox"]["too_big"] and data["chosen"] is None and data["candidates"] == []
    assert hand_span() == pytest.approx(0.2547, abs=1e-3)  # the SDH-2's open ccyl pads


def test_plan_json_has_the_documented_keys(arm, box_cloud) -> None:
    plan = plan_grasp(box_cloud.points, "explore", viewpoint=None, arm=arm, n=3, m=4)
    data = json.loads(json.dumps(plan.to_dict()))
    assert set(data["bbox"]) >= {"center", "size", "yaw"} and len(data["bbox"]["size"]) == 3
    assert {"id", "n_points", "mean_curvature"} <= set(data["regions"][0])
    assert len(data["candidates"]) == 3
    assert {"point", "normal", "curvature", "score", "region"} <= set(data["candidates"][0])
    scores = [c["score"] for c in data["candidates"]]
    assert scores == sorted(scores, reverse=True)
    chosen = data["chosen"]
    assert {"point", "normal", "hand_pose", "joints", "manipulability"} <= set(chosen)
    assert set(chosen["hand_pose"]) == {"pos", "quat"} and len(chosen["joints"]) == 7
    # viewpoint None: normals turned away from the object's centre still point out of the top
    assert chosen["normal"][2] > 0.9
    assert set(data["timings"]) == {"table", "cluster", "box", "normals", "regions",
                                    "candidates", "ik"}  # fmt: skip


def test_no_region_for_the_palm_and_no_reachable_pose_are_reasons(arm, box_cloud) -> None:
    plan = plan_grasp(box_cloud.points, viewpoint=box_cloud.viewpoint, arm=arm,
                      palm_patch=(0.3, 0.2))  # fmt: skip
    assert plan.chosen is None and "no smooth region holds the palm patch" in plan.reason
    far = build_arm(pose_world_base=SE3(pos=(-3.0, 0.0, 0.0)))
    plan = plan_grasp(box_cloud.points, viewpoint=box_cloud.viewpoint, arm=far, n=2, m=2)
    assert plan.chosen is None and "none of the 2 candidates x 2 orientations" in plan.reason


def test_bad_task_and_counts_are_refused(arm, box_cloud) -> None:
    with pytest.raises(PlanningError, match="task 'grab' is unknown"):
        plan_grasp(box_cloud.points, "grab", viewpoint=None, arm=arm)
    with pytest.raises(PlanningError, match="m is 0; expected an integer >= 1"):
        plan_grasp(box_cloud.points, viewpoint=None, arm=arm, m=0)
