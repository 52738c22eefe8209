"""Finger-object contacts read from MuJoCo's state at one instant, and what they say.

Which contacts join a finger to the object (the scene's pair lookups, built with its
:class:`~grasplens.sim.scene_cache.TrialViews`), where they are and how hard they press, in the
object frame; whether two fingers sank through the object between them; Q1-Q3 of the fingers'
contact centroids. The trial (:mod:`grasplens.sim.trial`) calls these after closing and after
the hold. Nothing here steps the simulation, judges an outcome or raises for physics problems.
"""

from __future__ import annotations

from typing import NamedTuple

import mujoco
import numpy as np

from grasplens.quality.visual import finger_centroids_unchecked, visual_quality_unchecked
from grasplens.sim.scene import GeomRole, Scene
from grasplens.sim.scene_cache import TrialViews

__all__ = [
    "NO_FINGERS",
    "NO_POINTS",
    "NO_VALUES",
    "SUNK_SHARE_LIMIT",
    "ContactArrays",
    "FingerContacts",
    "finger_contacts",
    "finger_contacts_of",
    "fingers_sank_through",
    "fingers_sank_through_of",
    "trial_views",
    "visual_metrics",
]

_OPPOSED = -0.5  # cosine: contact normals more than 120° apart push against each other
# Two fingers that sank through more than this share of the object between them have all but
# met inside it (seen: 0.95 to 1.01 on light spheres; grips of solid objects stay under 0.6).
SUNK_SHARE_LIMIT = 0.75
_ELLIPTIC = int(mujoco.mjtCone.mjCONE_ELLIPTIC)
NO_POINTS = np.zeros((0, 3))
NO_VALUES = np.zeros(0)
NO_FINGERS = np.zeros(0, dtype=np.int16)
for _empty in (NO_POINTS, NO_VALUES, NO_FINGERS):
    _empty.flags.writeable = False  # shared by every result without contacts


def _finger_pairs(geom_finger: np.ndarray, geom_role: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(ngeom, ngeom) lookups of a contact (geom1, geom2) between a finger and the object:
    sign +1.0 when geom1 is the finger's geom and geom2 the object's, -1.0 the other way round,
    0.0 for any other pair; and the finger's index (-1 for other pairs)."""
    f1, f2 = geom_finger[:, None], geom_finger[None, :]
    first = (f1 >= 0) & (geom_role[None, :] == GeomRole.OBJECT)
    second = ~first & (f2 >= 0) & (geom_role[:, None] == GeomRole.OBJECT)
    sign = np.where(first, 1.0, np.where(second, -1.0, 0.0))
    finger = np.where(first, f1, np.where(second, f2, -1)).astype(np.int16)
    return sign, finger


def trial_views(scene: Scene) -> TrialViews:
    """The scene's TrialViews, made at its first trial (again if its MjData was replaced)."""
    views = scene.cache.views
    if views is None or views.data is not scene.data:
        m, d = scene.model, scene.data
        oq, tcp = scene.object_qpos, scene.tcp_body
        pair_sign, pair_finger = _finger_pairs(scene.geom_finger, scene.geom_role)
        views = scene.cache.views = TrialViews(
            data=d,
            qpos=d.qpos,
            qvel=d.qvel,
            ctrl=d.ctrl,
            warnings=d.warning.number,
            speed=np.empty_like(d.qvel),
            object_qpos=d.qpos[oq : oq + 7],
            tcp_pos=d.xpos[tcp],
            tcp_rot_t=d.xmat[tcp].reshape(3, 3).T,
            tcp_body_pos=m.body_pos[tcp],
            tcp_body_quat=m.body_quat[tcp],
            pair_sign=pair_sign,
            pair_finger=pair_finger,
        )
    return views


class FingerContacts(NamedTuple):
    """The c contacts between finger geoms and the object at one instant."""

    pos_obj: np.ndarray  # (c, 3) float, m, object frame
    normal_obj: np.ndarray  # (c, 3) float, unit, object frame, from the finger into the object
    force: np.ndarray  # (c,) float, N, normal force
    finger: np.ndarray  # (c,) int16, finger index
    pos_world: np.ndarray  # (c, 3) float, m, world frame


class ContactArrays(NamedTuple):
    """All c contacts of one world at one instant, as a batched simulator lists them (MuJoCo
    Warp's ``Data.contact``, cut to one world): what the ``*_of`` functions read instead of
    ``MjData``."""

    geom: np.ndarray  # (c, 2) int, the two geoms
    dist: np.ndarray  # (c,) float, m, negative when penetrating
    pos: np.ndarray  # (c, 3) float, m, world frame
    normal: np.ndarray  # (c, 3) float, unit, world frame, from geom[:, 0] to geom[:, 1]
    force: np.ndarray  # (c,) float, N, normal force (0 for a contact outside the constraints)


_NO_CONTACTS = FingerContacts(NO_POINTS, NO_POINTS, NO_VALUES, NO_FINGERS, NO_POINTS)


def finger_contacts(
    scene: Scene, v: TrialViews, pos_obj: np.ndarray, rot_obj: np.ndarray
) -> FingerContacts:
    """Contacts between finger geoms and the object, in the object frame (and the world's).

    pos_obj, rot_obj : the object's world position (3,) and rotation matrix (3, 3).
    """
    m, d = scene.model, scene.data
    if d.ncon == 0:
        return _NO_CONTACTS
    contact = d.contact  # a new wrapper at each access: read once
    chosen, sign, fingers = _finger_object(v, contact.geom)
    if len(chosen) == 0:
        return _NO_CONTACTS
    if m.opt.cone == _ELLIPTIC:
        # With elliptic cones a contact's first constraint row is its normal force, which is
        # what mj_contactForce copies out (a contact outside the constraints has none).
        address = contact.efc_address[chosen]
        force = np.where(address >= 0, d.efc_force[np.maximum(address, 0)], 0.0)
    else:
        force = np.empty(len(chosen))
        wrench = np.zeros(6)
        for k, i in enumerate(chosen):
            mujoco.mj_contactForce(m, d, int(i), wrench)
            force[k] = wrench[0]
    return _in_object_frame(
        contact.frame[chosen, :3] * sign[:, None], contact.pos[chosen], force, fingers,
        pos_obj, rot_obj,
    )  # fmt: skip


def finger_contacts_of(
    v: TrialViews, world: ContactArrays, pos_obj: np.ndarray, rot_obj: np.ndarray
) -> FingerContacts:
    """:func:`finger_contacts` of contacts given as arrays (one world of a batched simulator).

    v : the scene's views (only its pair lookups are read). world : that world's contacts.
    pos_obj, rot_obj : the object's world position (3,) and rotation matrix (3, 3).
    """
    chosen, sign, fingers = _finger_object(v, world.geom)
    if len(chosen) == 0:
        return _NO_CONTACTS
    return _in_object_frame(
        world.normal[chosen] * sign[:, None], world.pos[chosen], world.force[chosen], fingers,
        pos_obj, rot_obj,
    )  # fmt: skip


def _finger_object(v: TrialViews, geom: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Which of c contacts (their geoms, (c, 2) int) are between a finger and the object: their
    indices, the sign (+1/-1) that turns each one's normal from the finger into the object, and
    each one's finger."""
    geom1, geom2 = geom.T
    sign = v.pair_sign[geom1, geom2]
    (chosen,) = sign.nonzero()
    return chosen, sign[chosen], v.pair_finger[geom1[chosen], geom2[chosen]]


def _in_object_frame(
    normal: np.ndarray,
    pos_world: np.ndarray,
    force: np.ndarray,
    fingers: np.ndarray,
    pos_obj: np.ndarray,
    rot_obj: np.ndarray,
) -> FingerContacts:
    """FingerContacts of finger-object contacts: normal (c, 3) from the finger into the
    object and pos_world (c, 3), world frame; force (c,) N; fingers (c,) int16."""
    # Row vectors: v @ R is R^T v, world → object frame.
    return FingerContacts(
        (pos_world - pos_obj) @ rot_obj, normal @ rot_obj, force, fingers, pos_world
    )


def fingers_sank_through(scene: Scene, v: TrialViews | None = None) -> tuple[float, float] | None:
    """Whether two fingers sank through most of the object between them (passed through it).

    MuJoCo's contacts are soft, and their stiffness in newtons per metre scales with the mass
    they push: a squeeze far above a light or thin object's weight sinks the fingers into it,
    up to meeting inside (the jaw's pads 4 mm deep in an 8 mm sphere, from both sides). Such an
    object is held by the overlap, not by its surface. For every two contacts k, l on different
    fingers whose normals oppose (more than 120° apart) and that face each other (l's surface
    point within 45° of k's normal from k's), the object's thickness between them is taken
    along k's normal, from one object surface to the other (the contact point lies half-way
    between the finger's and the object's surface, so each surface is half a penetration depth
    away from it). Returns (depth the two fingers sank, that thickness), m, for the pair that
    sank through the largest share, when that share is above :data:`SUNK_SHARE_LIMIT`, else
    None. Such a trial is a ``sim_failure``.
    """
    d = scene.data
    if d.ncon < 2:
        return None
    v = v or trial_views(scene)
    contact = d.contact  # a new wrapper at each access: read once
    chosen, sign, finger = _finger_object(v, contact.geom)
    if len(chosen) < 2:
        return None
    normal = contact.frame[chosen, :3] * sign[:, None]  # from the finger into the object
    return _sank_through(finger, normal, contact.pos[chosen], contact.dist[chosen])


def fingers_sank_through_of(v: TrialViews, world: ContactArrays) -> tuple[float, float] | None:
    """:func:`fingers_sank_through` of contacts given as arrays (one world of a batched
    simulator); v : the scene's views (only its pair lookups are read)."""
    chosen, sign, finger = _finger_object(v, world.geom)
    if len(chosen) < 2:
        return None
    normal = world.normal[chosen] * sign[:, None]
    return _sank_through(finger, normal, world.pos[chosen], world.dist[chosen])


def _sank_through(
    finger: np.ndarray, normal: np.ndarray, pos: np.ndarray, dist: np.ndarray
) -> tuple[float, float] | None:
    """The test of :func:`fingers_sank_through` on the c >= 2 finger-object contacts: their
    fingers (c,), normals (c, 3) from the finger into the object, points (c, 3) and MuJoCo
    distances (c,), m (negative: penetration)."""
    opposed = (normal @ normal.T < _OPPOSED) & (finger[:, None] != finger[None, :])
    if not opposed.any():
        return None
    depth = np.maximum(-dist, 0.0)
    # The object's surface at contact k, and the thickness from k's surface to l's along k's
    # normal: thickness[k, l]; the two fingers sank depth[k] + depth[l] into it.
    surface = pos - normal * (depth / 2)[:, None]
    between = surface[None, :, :] - surface[:, None, :]  # [k, l]: from k's surface to l's
    thickness = np.einsum("kli,ki->kl", between, normal)
    lateral = np.sqrt(np.maximum(np.einsum("kli,kli->kl", between, between) - thickness**2, 0))
    # Only contacts that face each other across the object (within 45° of k's push): a pinch
    # of a thin wall by pads at an angle has contacts side by side, not through the wall.
    facing = opposed & (lateral <= thickness)
    sunk = depth[:, None] + depth[None, :]
    share = np.where(facing, sunk / np.maximum(thickness, 1e-12), 0.0)
    worst = np.unravel_index(int(np.argmax(share)), share.shape)
    if share[worst] <= SUNK_SHARE_LIMIT:
        return None
    return float(sunk[worst]), float(max(thickness[worst], 0.0))


def visual_metrics(
    scene: Scene,
    contacts: FingerContacts,
    pos_obj: np.ndarray,
    rot_obj: np.ndarray,
    com_world: np.ndarray | None = None,
) -> dict[str, float]:
    """Q1-Q3 of the grasp after closing, as a camera under a clear table would see it.

    One point per finger (the force-weighted centroid of its contacts), the object's centre of
    mass and outline (its convex-hull vertices: the farthest outline point from the centre of
    mass, which Q2 needs, is always one of them), all projected on the world x-y plane.
    """
    if len(contacts.force) == 0:
        return {}
    # The arrays are the trial's own, well formed: skip the public functions' validation.
    points = finger_centroids_unchecked(contacts.pos_world[:, :2], contacts.force, contacts.finger)
    com = (scene.data.xipos[scene.object_body] if com_world is None else com_world)[:2]
    outline = (scene.hull_obj @ rot_obj.T + pos_obj)[:, :2]
    quality = visual_quality_unchecked(points, com, outline)
    return {"q1": quality.q1, "q2": quality.q2, "q3": quality.q3}
