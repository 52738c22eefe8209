"""The parameter space of seed 003's dataset and its mapping onto a lift-and-shake trial.

Seed 003 gives every sample five operating parameters in its own units: a 2-D position
X ∈ [-1.5, -0.8], Y ∈ [-1.5, -0.5] (units unstated), a force level 1..10, an angle 0..3 rad
"from horizontal" and an object type 0..3 (handle / no handle × smooth / rough). This module
says what each one is in the simulator (:data:`PAPER_TO_SIM`, quoted by README), draws the
samples of a seed (each from its own Philox stream, so a sample never depends on batches or
workers), builds the scene of an (object type, force level) and runs one sample's trial.

The mapping (:class:`SweepSpace` holds the numbers; the defaults are these):

- **position** X, Y → the grasp point's offset from the object's axis in the table plane,
  linearly: the paper range's centre is the axis and its ends are ± ``offset_range``
  (1.2 cm): ``offset_x = offset_range (2 (X + 1.5) / 0.7 - 1)``, likewise Y over [-1.5, -0.5].
  World x lies in the approach's vertical plane (along the approach at angle 0), world y is
  the fingers' closing direction. The TCP (the centre between the pads) is put at the offset
  point, 1.5 cm below the objects' top (:data:`GRASP_HEIGHT`). Along y the open jaw leaves
  9 mm on each side of the 5 cm body, so |offset_y| > 9 mm places a pad inside the object
  (``object_collision``): about a quarter of the samples, the position's strongest effect.
- **force** level L ∈ 1..10 (integers, as in the paper's Table 2) → the gripper's squeeze
  parameter (``force_param``, the parallel jaw's ``grip_force``: N per pad), linearly from
  ``force_range[0]`` at L = 1 to ``force_range[1]`` at L = 10 (parallel jaw: 1 .. 15 N).
  A 0.2 kg object with the smooth friction 0.3 needs 2 μ F ≥ m (g + a): about 3.3 N per pad
  to hang still and 4.5 N through the shake's 3.55 m/s², so low levels slip and high ones hold.
- **angle** θ ∈ [0, 3] rad → the approach direction (TCP +z) (cos θ, 0, -sin θ) in the world's
  vertical xz plane: 0 approaches horizontally along +x (a side grasp), π/2 straight down,
  3 nearly horizontally from the other side (along -x, 8° downwards). The fingers always close
  horizontally, along world y; the pads then meet the upright body on its sides at every angle.
- **object type** 0..3 → (handle, surface): 0 handle-smooth, 1 handle-rough, 2 no-handle-
  smooth, 3 no-handle-rough. Handle: a mug of radius 2.5 cm, height 8 cm, its handle on +x (so
  the gripper comes from the handle's side at angles above π/2, and near 3 rad the palm hits
  the handle); no handle: a cylinder of the same radius and height. Both weigh ``mass``
  (0.2 kg), stand upright on a table and fit the parallel jaw's 6.8 cm opening. Smooth /
  rough: the object's friction against the fingers (``friction_smooth`` 0.3,
  ``friction_rough`` 0.9); the table's is 0.3.
- **label** the outcome of :func:`grasplens.sim.trial.run_trial_world`: close, lift 10 cm,
  hold, then ``shake`` (1 cm, 3 Hz, 2 cycles: peak 3.55 m/s²), ``success`` or not.

Sample i has object type i % 4 (every type equally often in any range of ids) and draws its
X, Y, force level and angle from the first four uniforms of its stream
(``hypothesis_uniforms(seed, [i], 4, STREAM_SWEEP)``): X and Y uniform over their ranges, the
level uniform over 1..10, the angle uniform over [0, 3]. Not here: storing (
:mod:`grasplens.database.sweep`), running many samples (:mod:`grasplens.runner.sweep`).
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass
from types import MappingProxyType
from typing import Any

import numpy as np

from grasplens._numbers import is_finite_number
from grasplens.errors import ConfigError, GripperError
from grasplens.geometry.se3 import SE3, matrix_to_quat
from grasplens.grippers import Gripper, get_gripper
from grasplens.objects.builtin import BuiltinGeometry, MugSize, mug_mesh, mug_parts
from grasplens.objects.library import builtin_model
from grasplens.objects.model import CollisionPart, ObjectModel
from grasplens.objects.primitives import cylinder_surface
from grasplens.objects.surface import SurfaceMesh
from grasplens.sim.contexts import GRAVITY, MAX_FRICTION, Context, Placement, Plane
from grasplens.sim.sampler import hypothesis_uniforms
from grasplens.sim.scene import Scene, Shake, SimOptions, build_scene
from grasplens.sim.trial import TrialResult, run_trial_world

__all__ = [
    "ANGLE_RANGE",
    "FORCE_LEVELS",
    "JAW_FORCE_RANGE",
    "OBJECT_TYPES",
    "PAPER_TO_SIM",
    "PAPER_X",
    "PAPER_Y",
    "STREAM_SWEEP",
    "SWEEP_SHAKE",
    "SWEEP_VERSION",
    "SweepSamples",
    "SweepSpace",
    "approach_pose",
    "run_sample",
    "sweep_object",
    "sweep_samples",
]

#: Object type names; the index is the paper's code (the same tuple as grasplens.learn's).
OBJECT_TYPES: tuple[str, ...] = (
    "handle_smooth",
    "handle_rough",
    "no_handle_smooth",
    "no_handle_rough",
)
#: The paper's position ranges (units unstated) and angle range (rad); force levels 1..10.
PAPER_X: tuple[float, float] = (-1.5, -0.8)
PAPER_Y: tuple[float, float] = (-1.5, -0.5)
ANGLE_RANGE: tuple[float, float] = (0.0, 3.0)
FORCE_LEVELS: tuple[int, int] = (1, 10)
#: Counter word of the sweep's Philox streams (0 and 1 are the hypotheses' and neighbourhoods').
STREAM_SWEEP = 2
#: Bumped when the same (seed, id, space) would give another sample or trial; in run.json.
SWEEP_VERSION = 1
#: The shake after the hold: 1 cm, 3 Hz, 2 cycles (peak acceleration 3.55 m/s²).
SWEEP_SHAKE = Shake(amplitude=0.01, frequency=3.0, cycles=2)
#: The objects: a 2.5 cm mug (8 cm tall, 4 mm wall, handle on +x) and a cylinder of its size.
SWEEP_MUG = MugSize(radius=0.025, height=0.08, wall=0.004, bottom=0.005, handle_radius=0.02,
                    handle_tube=0.005)  # fmt: skip
#: m above the table: the TCP's height, 1.5 cm below the objects' top, so that the pads (3 cm
#: along the approach) end at the rim of a top-down grasp and the palm (4.5 cm behind the TCP)
#: clears the rim at every angle.
GRASP_HEIGHT = SWEEP_MUG.height - 0.015
_HANDLE = (True, True, False, False)  # by type code
_ROUGH = (False, True, False, True)

#: The parallel jaw's grip_force (N per pad) at force levels 1 and 10.
JAW_FORCE_RANGE: tuple[float, float] = (1.0, 15.0)
#: The mapping from the paper's units to the simulator's, for README (defaults of SweepSpace).
PAPER_TO_SIM: MappingProxyType[str, str] = MappingProxyType(
    {
        "x ∈ [-1.5, -0.8]": "grasp-point offset from the object's axis along world x (in the "
        "approach plane), linear, -1.2 .. +1.2 cm (range centre = axis)",
        "y ∈ [-1.5, -0.5]": "offset along world y (the closing direction), linear, -1.2 .. +1.2 cm",
        "force 1..10": "parallel jaw grip_force, N per pad, linear, 1 N (level 1) .. 15 N (level "
        "10); another gripper: --force-param over --force-range",
        "angle 0..3 rad": "approach (cos θ, 0, -sin θ): 0 horizontal side grasp from -x, π/2 "
        "top-down, 3 nearly horizontal from +x (the handle's side); fingers close along y",
        "type 0..3": "0 mug smooth, 1 mug rough, 2 cylinder smooth, 3 cylinder rough; radius "
        "2.5 cm, height 8 cm, 0.2 kg, upright on a table; smooth/rough = finger friction 0.3 / 0.9",
        "success": "the lift (10 cm), hold and shake (1 cm, 3 Hz, 2 cycles) trial's outcome is "
        "'success'",
    }
)


@dataclass(frozen=True)
class SweepSpace:
    """What a sweep varies and how (see the module docstring; SI units).

    offset_range : m, the offset at each end of the paper's X and Y ranges.
    force_range : (low, high), the force parameter at levels 1 and 10 (parallel jaw: N/pad).
    force_param : the gripper parameter the level sets (a numeric one, e.g. ``grip_force``).
    friction_smooth, friction_rough : object-finger sliding friction of the two surfaces.
    mass : kg, of both objects. gripper : a built-in name or a model path.
    gripper_params : other overrides of the gripper's parameters.
    """

    offset_range: float = 0.012
    force_range: tuple[float, float] = JAW_FORCE_RANGE
    force_param: str = "grip_force"
    friction_smooth: float = 0.3
    friction_rough: float = 0.9
    mass: float = 0.2
    gripper: str = "parallel_jaw"
    gripper_params: tuple[tuple[str, Any], ...] = ()
    shake: Shake = SWEEP_SHAKE

    def __post_init__(self) -> None:
        given = tuple(self.force_range)
        if len(given) != 2 or not all(map(is_finite_number, given)):
            raise ConfigError(f"force range {self.force_range!r}; expected two numbers LO HI")
        low, high = float(given[0]), float(given[1])
        if not 0 < low <= high:
            raise ConfigError(f"force range {low} .. {high}; expected 0 < LO <= HI")
        object.__setattr__(self, "force_range", (float(low), float(high)))
        for name in ("friction_smooth", "friction_rough"):
            value = getattr(self, name)
            if not (is_finite_number(value) and 0 <= value <= MAX_FRICTION):
                raise ConfigError(
                    f"{name}={value!r}; expected a sliding friction coefficient from 0 to "
                    f"{MAX_FRICTION:g}"
                )
        if not (is_finite_number(self.offset_range) and self.offset_range >= 0):
            raise ConfigError(f"offset_range={self.offset_range!r} m; expected a number >= 0")
        if not (is_finite_number(self.mass) and self.mass > 0):
            raise ConfigError(f"mass={self.mass!r} kg; expected a positive number")
        object.__setattr__(self, "gripper_params", tuple(sorted(dict(self.gripper_params).items())))
        self.gripper_at(FORCE_LEVELS[0])  # fail here, not in a worker: a name, a parameter...
        try:  # ...and the gripper's bound at the top level
            self.gripper_at(FORCE_LEVELS[1])
        except GripperError as exc:
            raise GripperError(
                f"force range {low:g} .. {high:g} ({self.force_param} at levels "
                f"{FORCE_LEVELS[0]} and {FORCE_LEVELS[1]}): {exc}"
            ) from exc

    def force_value(self, level: np.ndarray | int) -> np.ndarray:
        """The force parameter of force level(s) ``level`` (1..10): linear over force_range."""
        low, high = self.force_range
        span = FORCE_LEVELS[1] - FORCE_LEVELS[0]
        return low + (high - low) * (np.asarray(level, dtype=float) - FORCE_LEVELS[0]) / span

    def friction(self, object_type: int) -> float:
        return self.friction_rough if _ROUGH[object_type] else self.friction_smooth

    def gripper_at(self, level: int) -> Gripper:
        """The gripper with its force parameter at force level ``level``.

        Raises
        ------
        GripperError
            The gripper has no numeric parameter ``force_param`` (the message lists its numeric
            parameters), or refuses the value.
        """
        base = get_gripper(self.gripper, **dict(self.gripper_params))
        numeric = sorted(k for k, v in base.config().items() if is_finite_number(v) and k != "name")
        if self.force_param not in numeric:
            raise GripperError(
                f"gripper {base.name!r} has no numeric parameter {self.force_param!r} to set the "
                f"force with; expected --force-param to be one of {', '.join(numeric)}"
            )
        value = float(self.force_value(level))
        return get_gripper(self.gripper, **{**dict(self.gripper_params), self.force_param: value})

    def to_dict(self) -> dict[str, Any]:
        """JSON-friendly form (for run.json)."""
        return {
            "offset_range": self.offset_range,
            "force_range": list(self.force_range),
            "force_param": self.force_param,
            "friction_smooth": self.friction_smooth,
            "friction_rough": self.friction_rough,
            "mass": self.mass,
            "gripper": self.gripper,
            "gripper_params": dict(self.gripper_params),
            "gripper_config": self.gripper_at(FORCE_LEVELS[1]).config(),
            "shake": {"amplitude": self.shake.amplitude, "frequency": self.shake.frequency,
                      "cycles": self.shake.cycles},
        }  # fmt: skip

    def build_scene(self, object_type: int, level: int, obj: ObjectModel | None = None) -> Scene:
        """The compiled scene of one object type with the gripper at one force level.

        obj : another object in the type's place (its friction is the type's), standing on
            the table with its origin ``obj.extents[2] / 2`` above it (e.g. to check that an
            object wider than the jaw never succeeds).
        """
        obj = sweep_object(object_type, self.mass) if obj is None else obj
        context = Context(
            "sweep_table",
            gravity=GRAVITY,
            elements=(Plane("table"),),
            placement=Placement(kind="pose", pose=SE3(pos=(0.0, 0.0, obj.extents[2] / 2))),
        )
        options = SimOptions(friction=self.friction(object_type))
        return build_scene(obj, self.gripper_at(level), context, options, shake=self.shake)


@functools.lru_cache(maxsize=8)
def sweep_object(object_type: int, mass: float = 0.2) -> ObjectModel:
    """The object of a type code (0..3): the mug (0, 1) or the cylinder (2, 3), upright along
    +z, origin on the cup's axis at mid-height, ``mass`` kg."""
    if object_type not in range(len(OBJECT_TYPES)):
        raise ConfigError(
            f"object type {object_type!r}; expected a code 0..3 or one of {', '.join(OBJECT_TYPES)}"
        )
    size = SWEEP_MUG
    if _HANDLE[object_type]:
        surface = SurfaceMesh.of(mug_mesh(size))
        parts, name = tuple(mug_parts(size)), "sweep_mug"
    else:  # trimesh.creation.cylinder's mesh, without trimesh
        surface = cylinder_surface(size.radius, size.height, sections=64)
        parts = (CollisionPart("cylinder", (size.radius, size.height / 2)),)
        name = "sweep_cylinder"
    return builtin_model(BuiltinGeometry(name, name, surface, parts), mass=mass)


@dataclass(frozen=True, eq=False)
class SweepSamples:
    """The parameters of a batch of samples, each (n,): ids int64; x, y paper units; force
    int64 level; angle rad; object_type int8; offset_x_m, offset_y_m m; force_value (the
    gripper's force parameter)."""

    ids: np.ndarray
    x: np.ndarray
    y: np.ndarray
    force: np.ndarray
    angle: np.ndarray
    object_type: np.ndarray
    offset_x_m: np.ndarray
    offset_y_m: np.ndarray
    force_value: np.ndarray

    def __len__(self) -> int:
        return len(self.ids)


def _to_offset(value: np.ndarray, paper: tuple[float, float], half: float) -> np.ndarray:
    low, high = paper
    return half * (2 * (value - low) / (high - low) - 1)


def sweep_samples(seed: int, ids: np.ndarray, space: SweepSpace = SweepSpace()) -> SweepSamples:
    """The samples ``ids`` ((n,) int) of ``seed``: each from (seed, id) alone."""
    ids = np.asarray(ids, dtype=np.int64).reshape(-1)
    u = hypothesis_uniforms(seed, ids, 4, STREAM_SWEEP)
    x = PAPER_X[0] + (PAPER_X[1] - PAPER_X[0]) * u[:, 0]
    y = PAPER_Y[0] + (PAPER_Y[1] - PAPER_Y[0]) * u[:, 1]
    n_levels = FORCE_LEVELS[1] - FORCE_LEVELS[0] + 1
    force = np.minimum(FORCE_LEVELS[0] + np.floor(u[:, 2] * n_levels), FORCE_LEVELS[1])
    force = force.astype(np.int64)
    angle = ANGLE_RANGE[0] + (ANGLE_RANGE[1] - ANGLE_RANGE[0]) * u[:, 3]
    return SweepSamples(
        ids=ids,
        x=x,
        y=y,
        force=force,
        angle=angle,
        object_type=(ids % len(OBJECT_TYPES)).astype(np.int8),
        offset_x_m=_to_offset(x, PAPER_X, space.offset_range),
        offset_y_m=_to_offset(y, PAPER_Y, space.offset_range),
        force_value=space.force_value(force),
    )


def approach_pose(
    offset_x: float, offset_y: float, angle: float, height: float
) -> tuple[np.ndarray, np.ndarray]:
    """The world TCP pose of a sample: position (3,) m = (offset_x, offset_y, height) and
    quaternion (4,) wxyz whose z axis (the approach) is (cos θ, 0, -sin θ) and whose x axis
    (the closing direction of the parallel jaw) is world +y."""
    c, s = math.cos(angle), math.sin(angle)
    rot = np.array([[0.0, s, c], [1.0, 0.0, 0.0], [0.0, c, -s]])  # columns: x, y, z of the TCP
    return np.array([offset_x, offset_y, height]), np.asarray(matrix_to_quat(rot), dtype=float)


def run_sample(scene: Scene, offset_x: float, offset_y: float, angle: float) -> TrialResult:
    """The lift-and-shake trial of one sample in the scene of its type and force level.

    Never raises for the physics: collisions of the open gripper and MuJoCo failures are
    outcomes (``object_collision``, ``collision``, ``sim_failure`` with a reason).
    """
    pos, quat = approach_pose(offset_x, offset_y, angle, GRASP_HEIGHT)
    preshape = scene.gripper.preshapes[0]
    return run_trial_world(scene, pos, quat, preshape)
