"""The seed's learning protocol in simulation: exploration, the learned v(p), two test sessions.

:func:`run_session` reproduces seed 002's experiments with the simulated robot. Each built-in
object stands on the table (``table:K``, K its tallest of the four most probable resting poses,
so the three-finger hand's splayed open fingers can clear the table) and is seen from ``views``
seeded camera positions around it: a noisy depth image (:mod:`grasplens.sim.camera`) becomes a
partial cloud in the world frame; the table plane, the object's cluster, normals and curvature,
region growing and the palm-sized regions (:mod:`grasplens.perception`) give the candidate
points. Then, one grasp at a time, each planned by :func:`~grasplens.planning.execution
.plan_power_grasp` and executed by :func:`~grasplens.planning.execution.execute_grasp`:

1. ``exploratory`` grasps (the paper: 100) on the objects in turn, each at a view drawn at random
   and the candidate whose curvature is nearest a target drawn uniformly over that view's range
   of candidate curvatures; the LS-SVM v(curvature) is grown by ``update`` after each grasp, and
   its 5-fold MSE on these grasps is reported beside the paper's 0.0028.
2. On the test object (the paper's sixth), ``session`` grasps (20) at candidates drawn among the
   ``share`` (10 %) of the view's candidates with the lowest v, then ``session`` grasps among
   those with the highest v (the paper: 60 % and 85 % success).
3. ``overall`` grasps (20) on each object at its highest-v candidates (the paper: 84 % over 100).

The model is updated after every executed grasp of every phase (the online loop). A candidate
that no orientation reaches (IK, table) is not executed; another is drawn, up to
``max_tries`` times, after which the grasp counts as the outcome ``unreachable`` (a failure, no
update). Every random draw comes from one ``numpy.random.default_rng(seed)`` in a fixed order, so
a seed gives the same session; nothing else (time, file order, threads) enters. The learning
target is the lift test (see :mod:`~grasplens.planning.execution`). Not here: the CLI
(``grasplens plan-session``) and the pictures (:mod:`grasplens.report.power_grasp`).
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import asdict, dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np

from grasplens.errors import ConfigError, PlanningError
from grasplens.learn.lssvm import MAX_SAMPLES, LSSVMRegressor
from grasplens.planning.arm import ArmModel, build_arm
from grasplens.planning.execution import POWER_PRESHAPE, execute_grasp, plan_power_grasp

if TYPE_CHECKING:
    from grasplens.objects.model import ObjectModel
    from grasplens.sim.contexts import Context
    from grasplens.sim.scene import Scene

__all__ = [
    "DEFAULT_OBJECTS",
    "PAPER",
    "TEST_OBJECT",
    "GraspRecord",
    "Observation",
    "SessionConfig",
    "SessionResult",
    "observe",
    "run_session",
    "standing_context",
]

#: Five built-ins the SDH-2-sized hand can hold: a bottle, a can, a cube, a ball, a mug.
DEFAULT_OBJECTS: tuple[str, ...] = (
    "cylinder:0.03x0.20",
    "cylinder:0.045x0.15",
    "box:0.10x0.10x0.10",
    "sphere:0.05",
    "mug",
)
#: The object of the two test sessions (the paper's sixth): a cylinder of another radius.
TEST_OBJECT = "cylinder:0.04x0.18"
#: The paper's figures (Section II).
PAPER: dict[str, float] = {
    "kfold_mse": 0.0028,
    "low_success": 0.60,
    "peak_success": 0.85,
    "overall_success": 0.84,
}
_PHASES = ("explore", "low", "peak", "overall")


@dataclass(frozen=True)
class SessionConfig:
    """The protocol's settings (see the module). Sizes in grasps; lengths m; angles degrees.

    objects : built-in specs of the exploration and overall phases. test_object : the two
    sessions'. exploratory, session, overall : grasps of each phase (overall: per object).
    views : camera views per object. share : fraction of a view's candidates counted as its
    lows / peaks. gamma, sigma : the LS-SVM's (sigma in curvature units). m : hand orientations
    per candidate. image : (width, height) of the depth images, pixels. max_tries : candidates
    drawn per grasp before it counts as unreachable. palm : (length, width) m a region must cover.
    seed : of the one generator.
    """

    objects: tuple[str, ...] = DEFAULT_OBJECTS
    test_object: str = TEST_OBJECT
    exploratory: int = 100
    session: int = 20
    overall: int = 20
    views: int = 4
    share: float = 0.1
    gamma: float = 1.0
    sigma: float = 0.01
    m: int = 8
    image: tuple[int, int] = (160, 120)
    max_tries: int = 8
    palm: tuple[float, float] = (0.03, 0.03)
    seed: int = 0

    def __post_init__(self) -> None:
        if not self.objects:
            raise ConfigError("session objects=(); expected at least one built-in object spec")
        for name in ("exploratory", "session", "overall", "views", "m", "max_tries"):
            value = getattr(self, name)
            low = {"session": 0, "overall": 0, "exploratory": 2}.get(name, 1)
            if isinstance(value, bool) or not isinstance(value, int) or value < low:
                raise ConfigError(
                    f"session {name}={value!r}; expected an integer >= {low}"
                    + (" (5-fold MSE needs at least 2 grasps)" if name == "exploratory" else "")
                )
        for spec in (*self.objects, self.test_object):
            _check_builtin(spec)
        if not (0 < self.share <= 1):
            raise ConfigError(f"session share={self.share!r}; expected a fraction in (0, 1]")
        # Checked here, not at the LS-SVM's first update minutes into the session.
        for name in ("gamma", "sigma"):
            value = getattr(self, name)
            if isinstance(value, bool) or not (np.isfinite(value) and value > 0):
                raise ConfigError(
                    f"session {name}={value!r}; expected a finite number > 0 (the LS-SVM's "
                    f"{name}; the default is {getattr(SessionConfig, name)})"
                )
        grasps = self.exploratory + 2 * self.session + self.overall * len(self.objects)
        if grasps > MAX_SAMPLES:  # the online LS-SVM keeps an n x n inverse, one row a grasp
            raise ConfigError(
                f"session of {grasps:,} grasps ({self.exploratory} exploratory, 2 x {self.session}"
                f" in the sessions, {self.overall} on each of {len(self.objects)} objects); "
                f"expected at most {MAX_SAMPLES:,} (the LS-SVM's MAX_SAMPLES): fewer trials or "
                "objects"
            )
        if len(self.palm) != 2 or not all(np.isfinite(v) and v > 0 for v in self.palm):
            raise ConfigError(
                f"session palm={self.palm!r}; expected (length, width) in metres, both > 0"
            )

    @classmethod
    def scaled(cls, trials: int, **overrides: Any) -> SessionConfig:
        """The protocol scaled to ``trials`` grasps per session: 5 x trials exploratory grasps,
        trials per session and per object (``trials=20`` is the paper's)."""
        if isinstance(trials, bool) or not isinstance(trials, int) or trials < 1:
            raise ConfigError(f"trials={trials!r}; expected an integer >= 1 (the paper: 20)")
        return cls(**{"exploratory": 5 * trials, "session": trials, "overall": trials, **overrides})


@dataclass(frozen=True, eq=False)
class Observation:
    """One camera view of one object, perceived: the candidate points and their regions.

    obj : the object spec. view : its index. eye : (3,) m, world, the camera position.
    points, normals : (c, 3) world, m / unit, the candidates (points of palm-sized regions).
    curvature : (c,) λ0/(λ0+λ1+λ2). region : (c,) int label. region_size : (c,) int, points of
    each candidate's region. cloud_points : points of the object's cluster.
    """

    obj: str
    view: int
    eye: np.ndarray
    points: np.ndarray
    normals: np.ndarray
    curvature: np.ndarray
    region: np.ndarray
    region_size: np.ndarray
    cloud_points: int


@dataclass(frozen=True)
class GraspRecord:
    """One grasp of a session (a row of session.json's ``grasps``); NaN where not executed."""

    phase: str
    obj: str
    view: int
    curvature: float
    predicted: float  # v(curvature) before this grasp's update (NaN before the first)
    outcome: str
    lifted: bool
    measure: float
    deviation: float
    n_region: int
    gap: float
    manipulability: float
    tries: int
    point: tuple[float, float, float]
    normal: tuple[float, float, float]
    tcp_pos: tuple[float, ...] = ()  # (3,) m, world: the executed TCP pose (empty if none)
    tcp_quat: tuple[float, ...] = ()  # (4,) wxyz


@dataclass(frozen=True, eq=False)
class SessionResult:
    """A whole session: config, every grasp, the model's curve and the summary figures."""

    config: SessionConfig
    grasps: tuple[GraspRecord, ...]
    model: LSSVMRegressor = field(repr=False)
    curve_x: np.ndarray  # (g,) curvature grid over the exploratory range
    curve_v: np.ndarray  # (g,) v on it right after exploration
    kfold_mse: float  # 5-fold MSE of v on the exploratory grasps (targets: lift 0/1)
    kfold_mse_measure: float  # the same for an LS-SVM of the paper's measure
    seconds: float  # wall time (not part of the result's identity)
    poses: dict[str, int] = field(default_factory=dict)  # object -> stable pose K

    def phase(self, name: str) -> tuple[GraspRecord, ...]:
        return tuple(g for g in self.grasps if g.phase == name)

    def success(self, name: str, obj: str | None = None) -> float:
        """Share of lifted grasps in phase ``name`` (of ``obj`` only, if given); NaN if none."""
        rows = [g for g in self.phase(name) if obj is None or g.obj == obj]
        return float(np.mean([g.lifted for g in rows])) if rows else float("nan")

    def summary(self) -> dict[str, Any]:
        per_object = {o: self.success("overall", o) for o in self.config.objects}
        return {
            "kfold_mse": self.kfold_mse,
            "kfold_mse_measure": self.kfold_mse_measure,
            "explore_success": self.success("explore"),
            "low_success": self.success("low"),
            "peak_success": self.success("peak"),
            "overall_success": self.success("overall"),
            "overall_per_object": per_object,
            "peaks_beat_lows": bool(self.success("peak") > self.success("low")),
            "paper": dict(PAPER),
        }

    def to_dict(self) -> dict[str, Any]:
        """Plain JSON values (NaN becomes None)."""
        return _plain(
            {
                "config": asdict(self.config),
                "summary": self.summary(),
                "poses": self.poses,
                "curve": {"curvature": self.curve_x, "v": self.curve_v},
                "grasps": [asdict(g) for g in self.grasps],
                "model": self.model.to_dict(),
                "seconds": self.seconds,
            }
        )


def _plain(value: Any) -> Any:
    if isinstance(value, dict):
        return {str(k): _plain(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_plain(v) for v in value]
    if isinstance(value, np.ndarray):
        return _plain(value.tolist())
    if isinstance(value, np.generic):
        value = value.item()
    if isinstance(value, float) and not np.isfinite(value):
        return None
    return value


def _check_builtin(spec: str) -> None:
    """A built-in spec whose sizes parse, checked before any rendering: a bad size (``box:abc``)
    must not surface minutes into a session."""
    from grasplens.objects.builtin import builtin_geometry, is_builtin_spec

    if not (isinstance(spec, str) and is_builtin_spec(spec)):
        raise ConfigError(
            f"session object {spec!r} is not a built-in; expected e.g. 'mug', "
            "'cylinder:0.03x0.20' (see grasplens objects list)"
        )
    try:
        builtin_geometry(spec)
    except ConfigError as exc:
        raise ConfigError(f"session object: {exc}") from None


def standing_context(spec: str) -> tuple[ObjectModel, Context, int]:
    """(ObjectModel, Context, K) of a built-in standing on the table in its tallest resting
    pose among the four most probable (ties: the more probable)."""
    from grasplens.objects import load_object, stable_poses
    from grasplens.sim.contexts import parse_context
    from grasplens.sim.scene import object_bounds_world

    _check_builtin(spec)
    obj = load_object(spec)
    poses = stable_poses(obj)[:4]
    heights = [float(object_bounds_world(obj, p.transform)[1, 2]) for p in poses]
    k = int(np.argmax(np.round(heights, 6)))
    return obj, parse_context(f"table:{k}"), k


def observe(
    obj: ObjectModel, context: Context, view: int, rng: np.random.Generator, config: SessionConfig
) -> Observation:
    """One seeded view of ``obj`` on the table, perceived (see the module). Raises
    PlanningError when the view shows no palm-sized region."""
    from grasplens.perception import (
        estimate_normals,
        find_table_plane,
        grow_regions,
        object_cluster,
        palm_regions,
    )
    from grasplens.perception.depth import Intrinsics, depth_to_cloud
    from grasplens.sim.camera import (
        STRUCTURED_LIGHT_NOISE,
        CameraIntrinsics,
        camera_scene,
        look_at,
        render_depth,
    )
    from grasplens.sim.scene import object_bounds_world

    scene = camera_scene(obj, context, textured=False)
    top = float(object_bounds_world(obj, scene.pose_world_obj)[1, 2])
    azimuth = 2 * np.pi * (view + rng.uniform()) / config.views
    elevation = np.deg2rad(rng.uniform(25.0, 60.0))
    distance = 0.5
    target = np.array([0.0, 0.0, top / 2])
    eye = target + distance * np.array(
        [
            np.cos(elevation) * np.cos(azimuth),
            np.cos(elevation) * np.sin(azimuth),
            np.sin(elevation),
        ]
    )
    pose = look_at(eye, target)
    k = CameraIntrinsics.from_fovy(*config.image, 45.0)
    depth = render_depth(scene.model, scene.data, k, pose, noise=STRUCTURED_LIGHT_NOISE, rng=rng)
    cloud = depth_to_cloud(depth, Intrinsics(k.fx, k.fy, k.cx, k.cy), pose_world_cam=pose)
    fit = find_table_plane(cloud, rng=rng, viewpoint=eye)
    pts = cloud[object_cluster(cloud, fit.plane)]
    normals, curvature = estimate_normals(pts, viewpoint=eye)
    labels = grow_regions(pts, normals, curvature, min_size=30)
    kept = palm_regions(pts, labels, palm_size=config.palm)
    idx = np.flatnonzero(kept >= 0)
    if idx.size == 0:
        raise PlanningError(
            f"view {view} of {obj.name!r} shows no region the palm ({config.palm} m) fits on; "
            "expected a larger object or a larger image (SessionConfig.image)"
        )
    sizes = np.bincount(kept[idx])
    return Observation(
        obj.name, view, eye, pts[idx], normals[idx], curvature[idx], kept[idx],
        sizes[kept[idx]], int(pts.shape[0]),
    )  # fmt: skip


@dataclass
class _World:
    """Per object: its simulation scene and its perceived views."""

    scene: Scene
    views: list[Observation]


def _choose(
    phase: str, obs: Observation, model: LSSVMRegressor | None, rng: np.random.Generator,
    share: float,
) -> int:  # fmt: skip
    """Index of the candidate a grasp of ``phase`` goes for (one or two draws from rng)."""
    c = obs.curvature
    if phase == "explore" or model is None:
        target = rng.uniform(float(c.min()), float(c.max()))
        return int(np.argmin(np.abs(c - target)))
    v = model.predict(c.reshape(-1, 1))
    count = max(1, int(round(share * c.size)))
    order = np.argsort(v if phase == "low" else -v, kind="stable")
    return int(order[rng.integers(count)])


def run_session(
    config: SessionConfig = SessionConfig(),
    *,
    arm: ArmModel | None = None,
    progress: Callable[[int, int], None] | None = None,
) -> SessionResult:
    """Run the protocol of the module (everything drawn from ``config.seed``).

    progress : called as progress(done, total) after each grasp. Raises ConfigError for an
    object that is not a built-in, PlanningError for a view without palm-sized regions.
    """
    from grasplens.grippers import SDH2
    from grasplens.sim.scene import build_scene

    start = time.perf_counter()
    rng = np.random.default_rng(config.seed)
    arm = build_arm(SDH2, preshape=POWER_PRESHAPE) if arm is None else arm
    worlds: dict[str, _World] = {}
    poses: dict[str, int] = {}
    for spec in dict.fromkeys((*config.objects, config.test_object)):
        obj, context, k = standing_context(spec)
        poses[spec] = k
        views = [observe(obj, context, i, rng, config) for i in range(config.views)]
        worlds[spec] = _World(build_scene(obj, SDH2, context), views)

    plan: list[tuple[str, str]] = [
        ("explore", config.objects[i % len(config.objects)]) for i in range(config.exploratory)
    ]
    plan += [("low", config.test_object)] * config.session
    plan += [("peak", config.test_object)] * config.session
    plan += [("overall", o) for o in config.objects for _ in range(config.overall)]

    model = LSSVMRegressor(gamma=config.gamma, sigma=config.sigma)
    fitted = False
    records: list[GraspRecord] = []
    curve_x = curve_v = np.zeros(0)
    for done, (phase, spec) in enumerate(plan):
        if phase != "explore" and curve_x.size == 0:
            curve_x, curve_v = _curve(records, model)
        world = worlds[spec]
        chosen = None
        tries = 0
        while chosen is None and tries < config.max_tries:
            tries += 1
            obs = world.views[int(rng.integers(len(world.views)))]
            j = _choose(phase, obs, model if fitted else None, rng, config.share)
            pose, _ = plan_power_grasp(
                world.scene, arm, obs.points[j], obs.normals[j], rng, m=config.m
            )
            if pose is not None:
                chosen = (obs, j, pose)
        if chosen is None:
            records.append(_unreachable(phase, spec, obs, j, tries, model, fitted))
        else:
            obs, j, pose = chosen
            result = execute_grasp(world.scene, pose.pose_world_tcp, int(obs.region_size[j]))
            c = float(obs.curvature[j])
            predicted = float(model.predict([[c]])[0]) if fitted else float("nan")
            model.update([c], result.score)
            fitted = True
            records.append(
                GraspRecord(
                    phase, spec, obs.view, c, predicted, result.outcome, result.lifted,
                    result.measure, result.deviation, result.n_region, pose.gap,
                    pose.manipulability, tries, _vec3(obs.points[j]), _vec3(obs.normals[j]),
                    tuple(map(float, pose.pose_world_tcp.pos)),
                    tuple(map(float, pose.pose_world_tcp.quat)),
                )
            )  # fmt: skip
        if progress is not None:
            progress(done + 1, len(plan))
    if curve_x.size == 0:
        curve_x, curve_v = _curve(records, model)
    explored = [g for g in records if g.phase == "explore" and g.outcome != "unreachable"]
    mse, mse_measure = _kfold(explored, config)
    return SessionResult(
        config, tuple(records), model, curve_x, curve_v, mse, mse_measure,
        time.perf_counter() - start, poses,
    )  # fmt: skip


def _vec3(v: np.ndarray) -> tuple[float, float, float]:
    """(3,) array -> a plain 3-tuple of floats (a GraspRecord field)."""
    return float(v[0]), float(v[1]), float(v[2])


def _unreachable(
    phase: str, spec: str, obs: Observation, j: int, tries: int, model: LSSVMRegressor,
    fitted: bool,
) -> GraspRecord:  # fmt: skip
    c = float(obs.curvature[j])
    nan = float("nan")
    predicted = float(model.predict([[c]])[0]) if fitted else nan
    return GraspRecord(
        phase, spec, obs.view, c, predicted, "unreachable", False, nan, nan,
        int(obs.region_size[j]), nan, nan, tries, _vec3(obs.points[j]), _vec3(obs.normals[j]),
    )  # fmt: skip


def _curve(records: list[GraspRecord], model: LSSVMRegressor) -> tuple[np.ndarray, np.ndarray]:
    """v on 200 curvatures spanning the executed grasps so far (empty before any)."""
    c = np.array([g.curvature for g in records if g.outcome != "unreachable"])
    if c.size == 0:
        return np.zeros(0), np.zeros(0)
    x = np.linspace(float(c.min()), float(c.max()), 200)
    return x, model.predict(x.reshape(-1, 1))


def _kfold(explored: list[GraspRecord], config: SessionConfig) -> tuple[float, float]:
    """5-fold MSE (seeded by config.seed) of v on the lift targets and of the paper's measure."""
    n = len(explored)
    if n < 2:
        return float("nan"), float("nan")
    x = np.array([[g.curvature] for g in explored])
    folds = min(5, n)
    est = LSSVMRegressor(gamma=config.gamma, sigma=config.sigma)
    lifted = np.array([float(g.lifted) for g in explored])
    measure = np.array([g.measure for g in explored])
    mse = est.kfold_mse(x, lifted, k=folds, seed=config.seed)
    ok = np.isfinite(measure)
    mse_m = (
        est.kfold_mse(x[ok], measure[ok], k=min(5, int(ok.sum())), seed=config.seed)
        if ok.sum() >= 2
        else float("nan")
    )
    return mse, mse_m
