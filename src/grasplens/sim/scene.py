"""Building and compiling the MuJoCo scene of one (object, gripper, context).

A scene is compiled once per worker and reused for every hypothesis: a trial resets ``MjData``
and moves the kinematic gripper base, it never rebuilds the model. What a trial needs to find in
the compiled model (ids, address ranges, which geom belongs to which finger) is resolved here.

The environment is whatever the context lists (:mod:`grasplens.sim.contexts`): each element
becomes one geom of the world body, in the context's order, before the object; elements fitted
around the object are sized from its resting bounding box first.

Friction: MuJoCo mixes two geoms' friction by their maximum unless their ``priority`` differs, in
which case the higher-priority geom's parameters are used. The object outranks the fingers and
every environment element outranks the object, so object-finger contacts use the object's
friction and object-environment contacts use the element's, exactly as the user sets them.

Frames: the object's MuJoCo body sits at its centre of mass (axes those of the object frame),
not at the origin of its mesh file, and the built-in placements put that centre of mass above
the world origin (free: at it). The free joint's position is then the centre of mass, which is
what a trial's drop and speed checks measure, and an object whose mesh lies far from its
file's origin simulates as it would at the origin (a body frame metres away from the mass
turns every small rotation into a large, fast motion of the frame). ``Scene.pose_world_obj``
stays the object frame's pose: hypotheses and everything stored are in the object frame.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from enum import IntEnum
from typing import TYPE_CHECKING, Any

import mujoco
import numpy as np

from grasplens.errors import ConfigError, GraspLensError, SimulationError
from grasplens.geometry.se3 import SE3
from grasplens.grippers.base import (
    ENV_CONAFFINITY,
    ENV_CONTYPE,
    ENV_GROUP,
    OBJECT_CONAFFINITY,
    OBJECT_CONTYPE,
    OBJECT_GROUP,
    Gripper,
    mujoco_message,
)
from grasplens.sim.contexts import Box, Context, MeshElement, Plane
from grasplens.sim.scene_cache import SceneCache

if TYPE_CHECKING:
    from grasplens.objects.model import ObjectModel

__all__ = [
    "DEFAULT_FRICTION",
    "PAIR_GRIPPER_ENV",
    "PAIR_GRIPPER_OBJECT",
    "PAIR_OTHER",
    "GeomRole",
    "PairKind",
    "Scene",
    "Shake",
    "SimOptions",
    "build_scene",
    "free_joint_qpos",
    "object_pose_in_context",
]

DEFAULT_FRICTION = 0.8  # object-finger sliding friction: rubber pads on cardboard/ceramic
TORSIONAL_FRICTION = 0.005  # m; stands in for the pad's contact patch (condim 4)

# The lift joint: heavy and stiff, so the gripper follows its trajectory within a fraction of a
# millimetre whatever the object weighs (armature kg, kp N/m, kv N s/m).
LIFT_ARMATURE = 5.0
LIFT_KP = 2.0e5
LIFT_KV = 2.0e3
# Contacts stiffer than MuJoCo's default, so an 80 N squeeze sinks the pads < 1 mm.
CONTACT_SOLREF = (0.005, 1.0)
CONTACT_SOLIMP = (0.95, 0.99, 0.001, 0.5, 2.0)


class GeomRole(IntEnum):
    """What a geom of a compiled scene belongs to (``Scene.geom_role`` holds these values)."""

    OTHER = -1  # e.g. the lift's mass, gripper geoms that collide with nothing
    OBJECT = 0
    GRIPPER = 1
    ENVIRONMENT = 2  # an element of the context


class PairKind(IntEnum):
    """What a contact between two geoms means for the collision filter (higher codes win)."""

    OTHER = 0
    GRIPPER_ENV = 1
    GRIPPER_OBJECT = 2


PAIR_OTHER, PAIR_GRIPPER_ENV, PAIR_GRIPPER_OBJECT = PairKind
# Every environment element's contact parameters; the table of seed 001 used these.
ENV_PRIORITY = 2  # outranks the object (1): object-element contacts use the element's friction
ENV_CONDIM = 3
ENV_FRICTION_ROLLING = (0.005, 0.0001)  # torsional (m), rolling (m)
ENV_RGBA = (0.7, 0.7, 0.7, 1.0)

_PRIMITIVES = {
    "box": mujoco.mjtGeom.mjGEOM_BOX,
    "sphere": mujoco.mjtGeom.mjGEOM_SPHERE,
    "cylinder": mujoco.mjtGeom.mjGEOM_CYLINDER,
    "capsule": mujoco.mjtGeom.mjGEOM_CAPSULE,
}


@dataclass(frozen=True)
class SimOptions:
    """Physics and trial-timing settings (SI units). Part of a run's configuration."""

    timestep: float = 0.002
    friction: float = DEFAULT_FRICTION
    close_time_max: float = 0.5  # s; closing ends earlier once the fingers stop
    lift_time: float = 0.4  # s; duration of the minimum-jerk lift
    hold_time: float = 0.2  # s; held still at the top before judging
    drop_tolerance: float = 0.02  # m; object motion relative to the gripper counted as a drop
    collision_tolerance: float = 1e-4  # m; penetration below this is not a collision


@dataclass(frozen=True)
class Shake:
    """An optional shake after the hold: the gripper moves up and down through its lift actuator.

    The lift target follows z(t) = amplitude sin(2 pi frequency t) for ``cycles`` full periods
    (it starts and ends at the hold height with the same speed as it left: no jump in target).
    Peak acceleration of the target is amplitude (2 pi frequency)²: 0.01 m at 3 Hz gives
    3.55 m/s² (0.36 g) on top of gravity, in both directions. ``cycles = 0`` (the default) is
    no shake: trials are then bit for bit those of a scene without one. Not part of
    :class:`SimOptions`, so the run.json of ordinary runs is unchanged; the sweep records it.

    amplitude : m. frequency : Hz. cycles : full periods, an integer >= 0.
    """

    amplitude: float = 0.01
    frequency: float = 3.0
    cycles: int = 0

    def __post_init__(self) -> None:
        if isinstance(self.cycles, bool) or not isinstance(self.cycles, int) or self.cycles < 0:
            raise ConfigError(f"shake cycles={self.cycles!r}; expected an integer >= 0")
        for name in ("amplitude", "frequency"):
            value = getattr(self, name)
            if not (isinstance(value, int | float) and np.isfinite(value) and value > 0):
                raise ConfigError(f"shake {name}={value!r}; expected a positive number")

    @property
    def peak_acceleration(self) -> float:
        """m/s²: amplitude (2 pi frequency)²."""
        return self.amplitude * (2 * np.pi * self.frequency) ** 2

    @property
    def duration(self) -> float:
        """s: cycles / frequency."""
        return self.cycles / self.frequency

    def lift_speeds(self, chunk_time: float) -> np.ndarray:
        """(chunks,) lift actuator ctrl (m/s) of each chunk of about ``chunk_time`` s: the mean
        speed of the target over the chunk, so the integrated target lies on the sine at every
        chunk's end and is back at the hold height at the end. Empty without a shake."""
        if self.cycles == 0:
            return np.zeros(0)
        chunks = max(1, int(round(self.duration / chunk_time)))
        z = self.amplitude * np.sin(np.linspace(0.0, 2 * np.pi * self.cycles, chunks + 1))
        z[-1] = 0.0  # a whole number of periods: exactly back where it started
        return np.diff(z) / chunk_time  # the period rounded to whole chunks (3 Hz: 3.03 Hz)


@dataclass(eq=False)
class Scene:
    """A compiled scene and the indices a trial needs. One per worker and configuration."""

    model: mujoco.MjModel
    data: mujoco.MjData
    gripper: Gripper
    context: Context
    options: SimOptions
    pose_world_obj: SE3
    object_body: int
    object_qpos: int  # address of the object's free joint in qpos (7 values)
    object_dof: int  # address in qvel (6 values)
    tcp_body: int
    lift_qpos: int
    lift_actuator: int
    joint_qpos: np.ndarray  # (j,) qpos addresses of the gripper joints
    joint_dof: np.ndarray  # (j,) qvel addresses of the gripper joints
    actuators: np.ndarray  # (a,) actuator ids
    geom_role: np.ndarray  # (ngeom,) int, GeomRole of each geom
    geom_finger: np.ndarray  # (ngeom,) finger index of gripper geoms, -1 otherwise
    pair_kind: np.ndarray  # (ngeom, ngeom) PAIR_* code of a contact between two geoms
    n_fingers: int
    hull_obj: np.ndarray  # (h, 3) vertices of the object's convex hull, m, object frame
    com_obj: np.ndarray  # (3,) centre of mass, m, object frame: where the object body sits
    cache: SceneCache = field(default_factory=SceneCache)  # what trials make once
    shake: Shake = Shake()  # after the hold; Shake() (0 cycles) is none


def _pair_kinds(geom_role: np.ndarray) -> np.ndarray:
    """(ngeom, ngeom) PairKind lookup: gripper-object, gripper-environment or other, either
    order."""
    a, b = geom_role[:, None], geom_role[None, :]
    gripper = (a == GeomRole.GRIPPER) | (b == GeomRole.GRIPPER)
    kinds = np.full((len(geom_role), len(geom_role)), PairKind.OTHER, dtype=np.int8)
    env = (a == GeomRole.ENVIRONMENT) | (b == GeomRole.ENVIRONMENT)
    kinds[gripper & env] = PairKind.GRIPPER_ENV
    kinds[gripper & ((a == GeomRole.OBJECT) | (b == GeomRole.OBJECT))] = PairKind.GRIPPER_OBJECT
    return kinds


def _resting_pose(obj: ObjectModel, context: Context) -> SE3:
    from grasplens.errors import ConfigError
    from grasplens.objects import stable_poses

    placement = context.placement
    index = placement.stable_pose
    assert index is not None  # Placement checks it for this kind
    poses = stable_poses(obj)
    if index >= len(poses):
        raise ConfigError(
            f"context {context.name!r}: object {obj.name!r} has {len(poses)} stable poses; "
            f"expected an index from 0 to {len(poses) - 1}"
        )
    pose = poses[index].transform  # its lowest point at z = 0
    if placement.support_height == 0:
        return pose
    x, y, z = pose.pos
    return SE3(pos=(x, y, z + placement.support_height), quat=pose.quat)


def _given_pose(obj: ObjectModel, context: Context) -> SE3:
    pose = context.placement.pose
    assert pose is not None  # Placement checks it for this kind
    return pose


#: Placement kind -> T_world_obj of an object in a context.
_PLACEMENTS: dict[str, Callable[[ObjectModel, Context], SE3]] = {
    "free": lambda obj, context: SE3(pos=tuple(-np.asarray(obj.com, dtype=float))),
    "stable_pose": _resting_pose,
    "pose": _given_pose,
}


def object_pose_in_context(obj: ObjectModel, context: Context) -> SE3:
    """T_world_obj: where the object starts in ``context`` (its :class:`Placement`). A free
    object has its centre of mass at the world origin, a resting one above it."""
    return _PLACEMENTS[context.placement.kind](obj, context)


def object_bounds_world(obj: ObjectModel, pose_world_obj: SE3) -> np.ndarray:
    """(2, 3) float, m, world frame: lowest and highest corner of the object's mesh at a pose."""
    verts = pose_world_obj.apply(np.asarray(obj.surface.vertices, dtype=float))
    return np.stack([verts.min(axis=0), verts.max(axis=0)])


def _env_geom(spec: mujoco.MjSpec, element: Plane | Box | MeshElement, **shape: Any) -> None:
    """Add one environment element's geom to the world body (common contact parameters)."""
    spec.worldbody.add_geom(
        name=element.name,
        pos=list(element.pose.pos),
        quat=list(element.pose.quat),
        contype=ENV_CONTYPE,
        conaffinity=ENV_CONAFFINITY,
        group=ENV_GROUP,
        priority=ENV_PRIORITY,
        condim=ENV_CONDIM,
        friction=[element.friction, *ENV_FRICTION_ROLLING],
        solref=CONTACT_SOLREF,
        solimp=CONTACT_SOLIMP,
        rgba=list(ENV_RGBA),
        **shape,
    )


def _add_plane(spec: mujoco.MjSpec, plane: Plane) -> None:
    # size: rendering only (0 = infinite); MuJoCo collides a plane as a half-space.
    _env_geom(spec, plane, type=mujoco.mjtGeom.mjGEOM_PLANE, size=[0, 0, 1])


def _add_box(spec: mujoco.MjSpec, box: Box) -> None:
    _env_geom(spec, box, type=mujoco.mjtGeom.mjGEOM_BOX, size=list(box.half_extents))


def _add_mesh(spec: mujoco.MjSpec, element: MeshElement) -> None:
    mesh = spec.add_mesh(name=f"env_mesh_{element.name}")
    mesh.uservert = np.asarray(element.vertices, dtype=float).reshape(-1)
    if element.faces:
        mesh.userface = np.asarray(element.faces, dtype=np.int32).reshape(-1)
    _env_geom(spec, element, type=mujoco.mjtGeom.mjGEOM_MESH, meshname=mesh.name)


#: Element type -> the builder that adds its geom (a new element type adds one entry).
_ELEMENT_BUILDERS: dict[type, Callable] = {Plane: _add_plane, Box: _add_box, MeshElement: _add_mesh}


def _add_environment(
    spec: mujoco.MjSpec, obj: ObjectModel, context: Context, pose_world_obj: SE3
) -> tuple[str, ...]:
    """Every element of ``context`` as a world geom, in order (fitted boxes resolved first);
    the geoms' names."""
    bounds = object_bounds_world(obj, pose_world_obj) if context.fitted else None
    elements = context.resolve_elements(bounds)
    for element in elements:
        _ELEMENT_BUILDERS[type(element)](spec, element)
    return tuple(e.name for e in elements)


def free_joint_qpos(com_obj: np.ndarray, pose_world_obj: SE3) -> np.ndarray:
    """The object's free-joint qpos (7,) (centre of mass in the world, m; quaternion wxyz) when
    its object frame is at ``pose_world_obj``. com_obj : (3,) float, m, object frame."""
    com_world = pose_world_obj.apply(np.asarray(com_obj, dtype=float)[None, :])[0]
    return np.concatenate([com_world, pose_world_obj.quat])


def _add_object(spec: mujoco.MjSpec, obj: ObjectModel, friction: float) -> mujoco.MjsBody:
    # The body frame is the centre of mass (see the module docstring); parts move with it.
    com = np.asarray(obj.com, dtype=float)
    body = spec.worldbody.add_body(name="object")
    body.add_freejoint(name="object_free")
    body.explicitinertial = True
    body.mass = float(obj.mass)
    body.ipos = np.zeros(3)
    inertia = np.asarray(obj.inertia, dtype=float)
    body.fullinertia = [
        inertia[0, 0], inertia[1, 1], inertia[2, 2], inertia[0, 1], inertia[0, 2], inertia[1, 2]
    ]  # fmt: skip
    common = dict(
        contype=OBJECT_CONTYPE,
        conaffinity=OBJECT_CONAFFINITY,
        group=OBJECT_GROUP,
        priority=1,
        condim=4,
        friction=[friction, TORSIONAL_FRICTION, 0.0001],
        solref=CONTACT_SOLREF,
        solimp=CONTACT_SOLIMP,
        rgba=[0.8, 0.55, 0.3, 1],
    )
    for k, part in enumerate(obj.parts):
        if part.kind == "mesh":
            mesh = spec.add_mesh(name=f"object_part{k}")
            mesh.uservert = np.asarray(part.vertices, dtype=float).reshape(-1)
            mesh.userface = np.asarray(part.faces, dtype=np.int32).reshape(-1)
            body.add_geom(
                name=f"object_geom{k}",
                type=mujoco.mjtGeom.mjGEOM_MESH,
                meshname=mesh.name,
                pos=np.asarray(part.pos, dtype=float) - com,
                quat=part.quat,
                **common,
            )
        else:  # CollisionPart admits only mesh and MuJoCo's primitives
            size = list(part.size) + [0.0] * (3 - len(part.size))
            body.add_geom(
                name=f"object_geom{k}",
                type=_PRIMITIVES[part.kind],
                size=size,
                pos=np.asarray(part.pos, dtype=float) - com,
                quat=part.quat,
                **common,
            )
    return body


def build_scene(
    obj: ObjectModel,
    gripper: Gripper,
    context: Context,
    options: SimOptions = SimOptions(),
    *,
    shake: Shake = Shake(),
) -> Scene:
    """Build and compile the scene: the context's elements, the object on its free joint where
    the context places it, the gripper on its lift. ``shake``: what trials do after the hold
    (:class:`Shake`; none by default)."""
    spec = mujoco.MjSpec()
    spec.modelname = f"{obj.name}-{gripper.name}-{context.name}"
    spec.option.timestep = options.timestep
    spec.option.integrator = mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    spec.option.gravity = [0.0, 0.0, -context.gravity]
    spec.option.cone = mujoco.mjtCone.mjCONE_ELLIPTIC
    pose_world_obj = object_pose_in_context(obj, context)

    environment = _add_environment(spec, obj, context, pose_world_obj)
    _add_object(spec, obj, options.friction)
    # The gripper hangs from a "lift" body on a vertical slide joint. A mocap base would move by
    # teleporting, with zero velocity, so friction could not carry the object along; an
    # actuated joint moves it with a real velocity. The TCP body's pose in the lift frame is
    # set per hypothesis in the compiled model (model.body_pos / body_quat).
    lift = spec.worldbody.add_body(name="lift", gravcomp=1.0)
    lift.add_joint(
        name="lift_z",
        type=mujoco.mjtJoint.mjJNT_SLIDE,
        axis=[0, 0, 1],
        armature=LIFT_ARMATURE,
        limited=mujoco.mjtLimited.mjLIMITED_FALSE,
    )
    lift.add_geom(
        name="lift_mass", type=mujoco.mjtGeom.mjGEOM_SPHERE, size=[0.01, 0, 0],
        contype=0, conaffinity=0, group=3, mass=0.1,
    )  # fmt: skip
    spec.add_actuator(
        name="lift",
        target="lift_z",
        trntype=mujoco.mjtTrn.mjTRN_JOINT,
        gaintype=mujoco.mjtGain.mjGAIN_FIXED,
        biastype=mujoco.mjtBias.mjBIAS_AFFINE,
        # Integrated velocity: ctrl is the target's speed, its integral (act) the target
        # height, so a piecewise-constant ctrl gives a continuous trajectory and the lift runs
        # in MuJoCo's own multi-step loop.
        dyntype=mujoco.mjtDyn.mjDYN_INTEGRATOR,
        gainprm=[LIFT_KP] + [0] * 9,
        biasprm=[0, -LIFT_KP, -LIFT_KV] + [0] * 7,
    )
    base = lift.add_body(name="tcp", gravcomp=1.0)
    try:
        build = gripper.build(spec, base)
    except ValueError as exc:  # MjSpec refuses e.g. a geom name an element already took
        if isinstance(exc, GraspLensError):
            raise
        raise SimulationError(
            f"cannot build scene of object {obj.name!r}, gripper {gripper.name!r}, context "
            f"{context.name!r}: {exc}; if the name is one of the context's elements, rename it"
        ) from exc
    try:
        model = spec.compile()
    except Exception as exc:  # MuJoCo raises ValueError with its compiler message
        raise SimulationError(
            f"cannot compile scene of object {obj.name!r}, gripper {gripper.name!r}, "
            f"context {context.name!r}: {mujoco_message(exc)}"
        ) from exc
    data = mujoco.MjData(model)

    def _id(kind: mujoco.mjtObj, name: str) -> int:
        idx = mujoco.mj_name2id(model, kind, name)
        if idx < 0:
            raise SimulationError(f"gripper {gripper.name!r} did not create {name!r}")
        return idx

    obj_body = _id(mujoco.mjtObj.mjOBJ_BODY, "object")
    free = _id(mujoco.mjtObj.mjOBJ_JOINT, "object_free")
    joints = np.array([_id(mujoco.mjtObj.mjOBJ_JOINT, j) for j in build.joints], dtype=int)
    geom_role = np.full(model.ngeom, GeomRole.OTHER, dtype=int)
    geom_role[model.geom_bodyid == obj_body] = GeomRole.OBJECT
    geom_finger = np.full(model.ngeom, -1, dtype=int)
    tcp_body = _id(mujoco.mjtObj.mjOBJ_BODY, "tcp")
    # Every geom of the gripper's subtree is gripper; finger geoms are named by the gripper.
    root = model.body_rootid[model.geom_bodyid]
    lift_body = _id(mujoco.mjtObj.mjOBJ_BODY, "lift")
    geom_role[(root == lift_body) & (model.geom_contype > 0)] = GeomRole.GRIPPER
    for finger, names in enumerate(build.finger_geoms):
        for name in names:
            geom_finger[_id(mujoco.mjtObj.mjOBJ_GEOM, name)] = finger
    for name in environment:
        geom_role[_id(mujoco.mjtObj.mjOBJ_GEOM, name)] = GeomRole.ENVIRONMENT
    return Scene(
        pair_kind=_pair_kinds(geom_role),
        model=model,
        data=data,
        gripper=gripper,
        context=context,
        options=options,
        pose_world_obj=pose_world_obj,
        object_body=obj_body,
        object_qpos=int(model.jnt_qposadr[free]),
        object_dof=int(model.jnt_dofadr[free]),
        tcp_body=tcp_body,
        lift_qpos=int(model.jnt_qposadr[_id(mujoco.mjtObj.mjOBJ_JOINT, "lift_z")]),
        lift_actuator=_id(mujoco.mjtObj.mjOBJ_ACTUATOR, "lift"),
        joint_qpos=model.jnt_qposadr[joints].astype(int),
        joint_dof=model.jnt_dofadr[joints].astype(int),
        actuators=np.array([_id(mujoco.mjtObj.mjOBJ_ACTUATOR, a) for a in build.actuators]),
        geom_role=geom_role,
        geom_finger=geom_finger,
        n_fingers=len(build.finger_geoms),
        hull_obj=np.asarray(obj.surface.hull_vertices, dtype=float),
        com_obj=np.asarray(obj.com, dtype=float),
        shake=shake,
    )
