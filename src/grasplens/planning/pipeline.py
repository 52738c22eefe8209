"""The whole power-grasp planner on one point cloud (seed 002): size, regions, candidates, arm.

:func:`plan_grasp` runs the seed's pipeline on a cloud of an object on a table: the table plane
by RANSAC, the object's cluster, its minimum-area box (an object wider than the hand's span is
flagged and not planned: the plan says why), normals oriented to the camera and curvature,
region growing, the palm-sized regions, the scored candidates (:mod:`.candidates`), and for the
best n of them the m hand orientations about the normal solved by IK
(:func:`~.ik.best_configuration`); among all n x m reachable configurations the one of highest
manipulability is chosen, as the paper does. :class:`GraspPlan` holds every stage's result
and the seconds each took; :meth:`GraspPlan.to_dict` is the JSON of ``grasplens plan``.
:func:`simulated_cloud` renders the partial, noisy cloud a camera above the arm's base sees of
a built-in object on the table.

Frames: the cloud must be in the world frame of :mod:`grasplens.planning.arm`, the table's frame
(table top z = 0 around the origin, z up; the arm's base at ``arm.pose_world_base``,
0.55 m along -x from the table's centre by default), because the IK places the arm there. A
cloud in a camera's frame is moved into it with the camera's pose ``pose_world_cam``
(``depth_to_cloud(..., pose_world_cam=...)``, ``stereo_to_cloud(..., pose_world_cam=...)``;
``grasplens plan --camera-pose``). Every position of the plan is in that frame, in metres; angles
in radians; quaternions wxyz. Not the execution of the grasp nor the learning loop
(:mod:`grasplens.planning.session`).
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, field, replace
from typing import TYPE_CHECKING, Any

import numpy as np

from grasplens.errors import PlanningError
from grasplens.geometry.se3 import SE3
from grasplens.grippers.three_finger import SDH2, ThreeFinger, pad_positions
from grasplens.perception import (
    ObjectBox,
    Plane,
    as_points,
    estimate_normals,
    find_table_plane,
    grow_regions,
    nearest_neighbors,
    object_box,
    object_cluster,
    palm_regions,
    region_extents,
)
from grasplens.planning.arm import ArmModel, build_arm
from grasplens.planning.candidates import (
    DEFAULT_WEIGHTS,
    EDGE_SCALE,
    TASKS,
    Candidates,
    ScoreWeights,
    score_candidates,
)
from grasplens.planning.ik import (
    ArmConfiguration,
    ConfigurationChoice,
    IKOptions,
    best_configuration,
)

if TYPE_CHECKING:
    from grasplens.learn.lssvm import LSSVMRegressor
    from grasplens.sim.camera import CameraIntrinsics, DepthNoise

__all__ = [
    "DEFAULT_EYE",
    "DEFAULT_PALM_PATCH",
    "DEFAULT_TARGET",
    "ChosenGrasp",
    "GraspPlan",
    "RegionInfo",
    "SimulatedCloud",
    "hand_span",
    "plan_grasp",
    "simulated_cloud",
]

#: m, world: the simulated camera, above and behind the arm's base like a robot's head.
DEFAULT_EYE = (-0.35, -0.05, 0.40)
#: m, world: where it looks (just above the table's centre, where objects stand).
DEFAULT_TARGET = (0.0, 0.0, 0.04)
#: m: the patch of a region the palm must find flat, (length, width). Smaller than the SDH-2's
#: 9 x 9 cm palm: in a power grasp the fingers wrap round an object narrower than the palm, so
#: only the palm's central part presses on the surface.
DEFAULT_PALM_PATCH = (0.04, 0.03)


def hand_span(hand: ThreeFinger = SDH2, preshape: str = "ccyl") -> float:
    """m: the widest object the hand closes around, the distance between the opposing distal
    pads (along the TCP's x axis) in the preshape's open configuration (0.25 m for the SDH-2's
    ``ccyl``)."""
    pads = pad_positions(hand, hand.open_qpos(preshape))
    return float(np.ptp(pads[:, 0]))


@dataclass(frozen=True)
class RegionInfo:
    """One grown region: id (its label), n_points, mean_curvature, extent (length, width) m in
    its tangent plane, kept (large enough for the palm patch)."""

    id: int
    n_points: int
    mean_curvature: float
    extent: tuple[float, float]
    kept: bool

    def to_dict(self) -> dict[str, Any]:
        return {
            "id": self.id,
            "n_points": self.n_points,
            "mean_curvature": self.mean_curvature,
            "extent": list(self.extent),
            "kept": self.kept,
        }


@dataclass(frozen=True, eq=False)
class ChosenGrasp:
    """The chosen grasp: ``candidate`` (its rank, 0 = best score), point (3,) m and outward
    normal (3,), the arm configuration (hand pose = TCP pose, joints (7,) rad, translational
    manipulability m³, the orientation's index k)."""

    candidate: int
    point: np.ndarray
    normal: np.ndarray
    configuration: ArmConfiguration

    def to_dict(self) -> dict[str, Any]:
        pose = self.configuration.pose_world_tcp
        return {
            "candidate": self.candidate,
            "point": self.point.tolist(),
            "normal": self.normal.tolist(),
            "hand_pose": {"pos": list(pose.pos), "quat": list(pose.quat)},
            "joints": self.configuration.joints.tolist(),
            "manipulability": self.configuration.manipulability,
            "orientation": self.configuration.orientation,
        }


@dataclass(frozen=True, eq=False)
class GraspPlan:
    """Everything :func:`plan_grasp` found, in the cloud's (world) frame.

    task : the task. n_points : points in the input cloud. plane : the table.
    object_points : (k, 3) m, the object's cluster. box : its box. normals : (k, 3), curvature
    (k,), labels (k,) every grown region, kept (k,) the palm-sized ones (-1: none; from the
    region stage on, else None). regions : one :class:`RegionInfo` per grown region.
    candidates : the best n, best first (None before that stage). choices : one
    :class:`~.ik.ConfigurationChoice` per candidate. chosen : the grasp, or None with ``reason``.
    timings : seconds per stage (table, cluster, box, normals, regions, candidates, ik).
    """

    task: str
    n_points: int
    plane: Plane
    object_points: np.ndarray
    box: ObjectBox
    normals: np.ndarray | None = None
    curvature: np.ndarray | None = None
    labels: np.ndarray | None = None
    kept: np.ndarray | None = None
    regions: tuple[RegionInfo, ...] = ()
    candidates: Candidates | None = None
    choices: tuple[ConfigurationChoice, ...] = ()
    chosen: ChosenGrasp | None = None
    reason: str | None = None
    timings: dict[str, float] = field(default_factory=dict)

    @property
    def too_big(self) -> bool:
        return self.box.too_big

    @property
    def perception_seconds(self) -> float:
        """Perception and scoring together (every stage before IK), s."""
        return sum(v for k, v in self.timings.items() if k != "ik")

    def to_dict(self) -> dict[str, Any]:
        """The plan as JSON-ready data: bbox, regions, candidates (best first), chosen, ..."""
        box = self.box
        candidates = [] if self.candidates is None else self.candidates.to_dicts()
        for item, choice in zip(candidates, self.choices, strict=False):
            item["reachable"] = choice.reachable
            item["manipulability"] = None if choice.chosen is None else choice.chosen.manipulability
        return {
            "task": self.task,
            "frame": "world: the table's frame (top z = 0, z up); metres, radians, quat wxyz",
            "n_points": self.n_points,
            "n_object_points": int(self.object_points.shape[0]),
            "table": {"normal": self.plane.normal.tolist(), "offset": self.plane.offset},
            "bbox": {
                "center": box.center.tolist(),
                "size": [float(s) for s in box.size],
                "yaw": box.yaw,
                "too_big": box.too_big,
            },
            "regions": [r.to_dict() for r in self.regions],
            "candidates": candidates,
            "chosen": None if self.chosen is None else self.chosen.to_dict(),
            "reason": self.reason,
            "timings": dict(self.timings),
        }


def _check_count(name: str, value: object) -> int:
    if isinstance(value, bool) or not isinstance(value, int | np.integer) or value < 1:
        raise PlanningError(f"{name} is {value!r}; expected an integer >= 1")
    return int(value)


def _orient_outward(points: np.ndarray, normals: np.ndarray) -> np.ndarray:
    """Normals turned away from the cluster's centroid (a convex object's outside)."""
    flip = np.einsum("ij,ij->i", normals, points - points.mean(axis=0)) < 0
    normals[flip] *= -1.0
    return normals


def _regions(
    pts: np.ndarray, curvature: np.ndarray, labels: np.ndarray, kept: np.ndarray
) -> tuple[RegionInfo, ...]:
    extents = region_extents(pts, labels)
    out = []
    for r in range(extents.shape[0]):
        members = labels == r
        out.append(
            RegionInfo(
                id=r,
                n_points=int(members.sum()),
                mean_curvature=float(curvature[members].mean()) if members.any() else 0.0,
                extent=(float(extents[r, 0]), float(extents[r, 1])),
                kept=bool((kept[members] >= 0).any()),
            )
        )
    return tuple(out)


def plan_grasp(
    cloud: np.ndarray,
    task: str = "handover",
    *,
    viewpoint: np.ndarray | tuple[float, float, float] | None,
    n: int = 10,
    m: int = 8,
    lssvm: LSSVMRegressor | None = None,
    seed: int | np.random.Generator = 0,
    arm: ArmModel | None = None,
    max_span: float | None = None,
    palm_patch: tuple[float, float] = DEFAULT_PALM_PATCH,
    weights: ScoreWeights = DEFAULT_WEIGHTS,
    k: int = 16,
    edge_scale: float = EDGE_SCALE,
    standoff: float = 0.0,
    ik_options: IKOptions | None = None,
    progress: Callable[[int, int], None] | None = None,
) -> GraspPlan:
    """Plan a power grasp of the object on the table in ``cloud``.

    cloud : (N, 3) float, m, the world (table) frame (see the module docstring).
    task : ``handover`` or ``explore`` (:func:`~.candidates.task_term`).
    viewpoint : (3,) m, the camera position in the same frame (normals are turned towards it);
        None turns them away from the object's centroid (right for convex objects).
    n : candidates tried on the arm. m : hand orientations about each normal.
    lssvm : v(p), curvature -> success; None: the neutral prior. seed : the RANSAC and IK
        generator (a seed or a Generator). arm : from :func:`~.arm.build_arm` (built if None;
        pass one to plan many clouds). max_span : m, the widest object the hand closes round
        (default :func:`hand_span` of the arm's hand). palm_patch : (length, width) m a region
        must hold. weights, edge_scale : the score (:mod:`.candidates`). k : neighbours of the
        normals and region growing. ik_options : the IK's settings (None: the defaults).
        standoff : m, TCP distance from the surface along the normal (0: where the fingers
        meet on the surface, the hand's convention). progress : called as ``progress(done,
        total)`` as the arm's configurations are sought, once per candidate (the plan's
        longest stage: each candidate costs ``m`` IK problems).

    Returns a :class:`GraspPlan`; when the object is too big, no region holds the palm patch or
    no configuration is reachable, ``chosen`` is None and ``reason`` says which. Raises
    PerceptionError for a cloud without a table or an object on it, PlanningError for a bad
    task or count.
    """
    if task not in TASKS:
        raise PlanningError(f"task {task!r} is unknown; expected one of {', '.join(TASKS)}")
    n, m = _check_count("n", n), _check_count("m", m)
    pts = as_points(cloud, "cloud", min_points=3)
    rng = seed if isinstance(seed, np.random.Generator) else np.random.default_rng(seed)
    vp = None if viewpoint is None else np.asarray(viewpoint, dtype=np.float64).reshape(-1)
    timings: dict[str, float] = {}
    clock = time.perf_counter()

    def lap(stage: str) -> None:
        nonlocal clock
        now = time.perf_counter()
        timings[stage] = now - clock
        clock = now

    fit = find_table_plane(pts, rng=rng, viewpoint=vp)
    lap("table")
    obj = pts[object_cluster(pts, fit.plane)]
    lap("cluster")
    if arm is None:
        arm = build_arm()
        clock = time.perf_counter()  # building the arm is not planning
    span = hand_span(arm.hand, arm.preshape) if max_span is None else max_span
    box = object_box(obj, fit.plane, max_span=span)
    lap("box")
    base = GraspPlan(task, pts.shape[0], fit.plane, obj, box, timings=timings)
    if box.too_big:
        reason = (
            f"too big for the hand: the object is {box.size[1]:.3f} m wide, more than the "
            f"hand's span of {span:.3f} m"
        )
        return replace(base, reason=reason)
    if obj.shape[0] < k:
        raise PlanningError(
            f"the object has {obj.shape[0]} points, fewer than the k = {k} neighbours of its "
            "normals; expected a denser cloud of it (move the camera closer, use a larger "
            "image) or plan_grasp(k=...) with fewer neighbours"
        )
    neighbors = nearest_neighbors(obj, k)
    normals, curvature = estimate_normals(
        obj, k=k, viewpoint=vp if vp is not None else (0.0, 0.0, 0.0), neighbors=neighbors
    )
    if vp is None:
        normals = _orient_outward(obj, normals)
    lap("normals")
    labels = grow_regions(obj, normals, curvature, neighbors=neighbors)
    kept = palm_regions(obj, labels, palm_size=palm_patch)
    regions = _regions(obj, curvature, labels, kept)
    lap("regions")
    candidates = score_candidates(
        obj, normals, curvature, labels, box, task, kept=kept, lssvm=lssvm, weights=weights,
        n=n, edge_scale=edge_scale, toward=arm.pose_world_base.translation,
    )  # fmt: skip
    lap("candidates")
    surfaces = replace(
        base, normals=normals, curvature=curvature, labels=labels, kept=kept, regions=regions,
        candidates=candidates,
    )  # fmt: skip
    if len(candidates) == 0:
        reason = (
            f"no smooth region holds the palm patch of {palm_patch[0]} x {palm_patch[1]} m "
            f"({len(regions)} regions grown)"
        )
        return replace(surfaces, reason=reason)
    options = IKOptions() if ik_options is None else ik_options
    choices: list[ConfigurationChoice] = []
    if progress is not None:
        progress(0, len(candidates))
    for i in range(len(candidates)):
        choices.append(
            best_configuration(
                arm, candidates.points[i], candidates.normals[i], m, rng, options, standoff
            )
        )
        if progress is not None:
            progress(i + 1, len(candidates))
    lap("ik")
    best: ChosenGrasp | None = None
    for i, choice in enumerate(choices):
        c = choice.chosen
        if c is not None and (best is None or c.manipulability > best.configuration.manipulability):
            best = ChosenGrasp(i, candidates.points[i].copy(), candidates.normals[i].copy(), c)
    unreachable: str | None = None
    if best is None:
        unreachable = (
            f"none of the {len(candidates)} candidates x {m} orientations is reachable without "
            f"touching the table (first candidate: {'; '.join(choices[0].reasons[:2])})"
        )
    return replace(surfaces, choices=tuple(choices), chosen=best, reason=unreachable)


@dataclass(frozen=True, eq=False)
class SimulatedCloud:
    """A rendered partial cloud: points (n, 3) m, world; viewpoint (3,) m, the camera's
    position; pose_world_cam, pose_world_obj; depth (h, w) float32 m; intrinsics; the object's
    spec and the context's name."""

    points: np.ndarray
    viewpoint: np.ndarray
    pose_world_cam: SE3
    pose_world_obj: SE3
    depth: np.ndarray
    intrinsics: CameraIntrinsics
    object_spec: str
    context: str


def simulated_cloud(
    object_spec: str,
    *,
    view: SE3 | None = None,
    intrinsics: CameraIntrinsics | None = None,
    noise: DepthNoise | None = None,
    seed: int = 0,
    context: str = "table:0",
) -> SimulatedCloud:
    """The cloud a depth camera sees of a built-in object resting on the table.

    object_spec : e.g. ``"box:0.06x0.08x0.1"`` (:func:`grasplens.objects.load_object`).
    view : pose_world_cam (default: at :data:`DEFAULT_EYE` looking at :data:`DEFAULT_TARGET`).
    intrinsics : default 240 x 180 pixels, 45 degrees vertical field of view. noise : depth
        noise (default ``STRUCTURED_LIGHT_NOISE``: 1.5 mm at 1 m, 2 % dropout), drawn from
        ``seed``. context : ``table:K``, the object's K-th most probable resting pose.
    The table top of the simulator is the world's z = 0, as the arm's frame expects. Needs
    OpenGL (MUJOCO_GL=egl; SimulationError otherwise).
    """
    from grasplens.objects import load_object
    from grasplens.perception.depth import Intrinsics, depth_to_cloud
    from grasplens.sim import parse_context
    from grasplens.sim.camera import (
        STRUCTURED_LIGHT_NOISE,
        CameraIntrinsics,
        camera_scene,
        look_at,
        render_depth,
    )

    pose = look_at(DEFAULT_EYE, DEFAULT_TARGET) if view is None else view
    camera = CameraIntrinsics.from_fovy(240, 180, 45.0) if intrinsics is None else intrinsics
    scene = camera_scene(load_object(object_spec), parse_context(context), textured=False)
    depth = render_depth(
        scene.model, scene.data, camera, pose,
        noise=STRUCTURED_LIGHT_NOISE if noise is None else noise, rng=seed,
    )  # fmt: skip
    k = Intrinsics(camera.fx, camera.fy, camera.cx, camera.cy, camera.width, camera.height)
    points = depth_to_cloud(depth, k, pose_world_cam=pose)
    return SimulatedCloud(
        points, pose.translation.copy(), pose, scene.pose_world_obj, depth, camera,
        object_spec, parse_context(context).name,
    )  # fmt: skip
