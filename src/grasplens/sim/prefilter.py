"""A vectorised pre-filter that rejects open-gripper/object overlaps before MuJoCo is asked.

Most hypotheses of a database run are rejected by the trial's collision filter because the
*open* gripper already overlaps the object. Each such rejection costs one ``mj_kinematics``,
one ``mj_collision`` and some Python. :class:`OverlapFilter` decides, for a whole batch of TCP
poses at once and in numpy only, which hypotheses *surely* have the open gripper penetrating
the object deeper than the collision tolerance; only the others need MuJoCo's check.

What it decides
    Only pairs (gripper geom, object geom) that MuJoCo's contype/conaffinity rule and body
    filters let collide, and only box-box and box-sphere pairs. A broadphase first discards
    pairs that cannot penetrate deeply enough (the gripper geom's bounding sphere against the
    object geom's box, after a test against the box bounding the whole object); survivors get
    an exact test: the separating-axis test over the 15 axes of two oriented boxes, or the
    distance from a sphere's centre to a box. Each hypothesis tests its likeliest pair first
    and stops at the first sure one. Other pair types (capsules, cylinders, meshes) are left
    undecided. Everything runs on whole arrays: no Python loop over hypotheses.

Why a flag is safe
    For two convex solids, any translation that separates them is at least as long as their
    overlap along every axis, so the minimum overlap over the separating-axis candidates is a
    lower bound on the translation needed to pull them apart; for two boxes, whose Minkowski
    difference has its facet normals among the 15 axes, it is exactly the penetration depth
    (for a sphere and a box the depth is the radius minus the signed distance from the centre
    to the box). MuJoCo's box-box and box-sphere colliders then report a contact at least that
    deep. A pair is flagged only when its depth exceeds the collision tolerance plus a safety
    margin (1 mm by default), which absorbs rounding and the small error of skipping the
    edge-edge axes of nearly parallel edges (of the order of 1e-9 x the box size).

The environment
    :meth:`OverlapFilter.sure_environment_collision` decides the other rejection, ``collision``
    (the open gripper penetrates an element of the context and not the object, which would
    win). It reads each element's shape from the scene, the same data the scene was built
    from: a plane is a half-space, and a gripper box's depth in it is what MuJoCo's plane-box
    collider reports (the deepest of the corners on the plane's side of the box's centre; when
    rounding could make MuJoCo pick other corners, only the centre's depth, which every corner
    it reports exceeds, is trusted); a sphere's is its radius minus its centre's height; box
    elements are tested like object boxes above. A pose is flagged only if, besides, a
    separating axis keeps every gripper geom's bounding box (MuJoCo's ``geom_aabb``) more than
    the safety margin from every object geom's: then no object contact exists at all. Mesh
    elements, and gripper geoms other than boxes and spheres, are left to MuJoCo.

What it does not decide
    ``False`` means "not sure", never "free": every hypothesis not flagged, every undecided
    pair type and every model the filter cannot reason about (explicit ``<pair>`` elements,
    contacts disabled, a contact-filter callback, sleeping) goes to MuJoCo's own check as
    before.
"""

from __future__ import annotations

import mujoco
import numpy as np

from grasplens.errors import SimulationError
from grasplens.geometry.se3 import quat_to_matrix
from grasplens.sim.overlap_tests import (
    BOX,
    PLANE,
    SPHERE,
    HalfSpaces,
    box_box_deeper,
    check_poses,
    collidable,
    dynamic_contacts_only,
    excluded,
    sphere_in_box,
)
from grasplens.sim.scene import GeomRole, Scene
from grasplens.sim.trial import initial_qpos

__all__ = ["OverlapFilter"]

_BLOCK = 1024  # hypotheses per block of work
# Pair kinds, gripper geom first; -1: not decided.
_BOX_BOX, _BOX_SPHERE, _SPHERE_BOX = 0, 1, 2
_KINDS = {(BOX, BOX): _BOX_BOX, (BOX, SPHERE): _BOX_SPHERE, (SPHERE, BOX): _SPHERE_BOX}


def _half_extents(geom_type: np.ndarray, size: np.ndarray) -> np.ndarray:
    """(n, 3) half extents of the box bounding each geom in its own frame (box or sphere)."""
    return np.where((geom_type == SPHERE)[:, None], size[:, :1], size)


class OverlapFilter:
    """Which TCP poses surely make the open gripper penetrate the object (see module doc).

    Built once per scene and preshape with :meth:`from_scene`. The gripper geoms are frozen in
    the TCP frame, the object geoms in the frame the TCP pose is given in (the TCP body's
    parent, which is the world frame in a trial's collision check: the lift rests at 0).
    """

    def __init__(
        self,
        threshold: float,
        gripper_type: np.ndarray,
        gripper_pos: np.ndarray,
        gripper_rot: np.ndarray,
        gripper_size: np.ndarray,
        object_type: np.ndarray,
        object_pos: np.ndarray,
        object_rot: np.ndarray,
        object_size: np.ndarray,
        pairs: np.ndarray | None = None,
        *,
        environment: _Environment | None = None,
    ) -> None:
        """Low-level constructor from geometry; scenes use :meth:`from_scene`.

        Parameters
        ----------
        threshold : float
            A pair is flagged when its penetration depth exceeds this (m).
        gripper_type, gripper_pos, gripper_rot, gripper_size : (g,), (g, 3), (g, 3, 3), (g, 3)
            Gripper geoms in the TCP frame: MuJoCo geom type, centre (m), rotation (columns
            are the geom's axes) and MuJoCo size (box half extents; sphere radius first).
        object_type, object_pos, object_rot, object_size : (o,), (o, 3), (o, 3, 3), (o, 3)
            Object geoms in the frame of the TCP poses, likewise.
        pairs : (p, 2) int, optional
            (gripper index, object index) of the pairs that can collide; default all. Pairs
            of types other than box-box and box-sphere are ignored.
        environment : what :meth:`sure_environment_collision` decides with (made by
            :meth:`from_scene`); None decides nothing there.
        """
        self.threshold = float(threshold)
        self._environment = environment
        #: (gripper geom, environment element) pairs the environment test decides.
        self.n_environment_pairs = 0 if environment is None else environment.n_pairs
        g_type = np.asarray(gripper_type, dtype=int).reshape(-1)
        o_type = np.asarray(object_type, dtype=int).reshape(-1)
        n_g, n_o = len(g_type), len(o_type)
        if pairs is None:
            pairs = np.stack(np.meshgrid(np.arange(n_g), np.arange(n_o), indexing="ij"), -1)
        kind = np.full((n_g, n_o), -1, dtype=np.intp)
        for g, o in np.asarray(pairs, dtype=np.intp).reshape(-1, 2).tolist():
            kind[g, o] = _KINDS.get((int(g_type[g]), int(o_type[o])), -1)
        # Keep only geoms with a decidable pair: (g, o) tables below are dense.
        used_g = np.flatnonzero((kind >= 0).any(axis=1))
        used_o = np.flatnonzero((kind >= 0).any(axis=0))
        self._kind = kind[np.ix_(used_g, used_o)]
        self.n_pairs: int = int((self._kind >= 0).sum())
        g_type, o_type = g_type[used_g], o_type[used_o]
        self._g_pos = np.asarray(gripper_pos, dtype=float).reshape(n_g, 3)[used_g]
        self._g_rot = np.asarray(gripper_rot, dtype=float).reshape(n_g, 3, 3)[used_g]
        self._g_size = np.asarray(gripper_size, dtype=float).reshape(n_g, 3)[used_g]
        o_pos = np.asarray(object_pos, dtype=float).reshape(n_o, 3)[used_o]
        o_rot = np.asarray(object_rot, dtype=float).reshape(n_o, 3, 3)[used_o]
        self._o_rot_t = np.swapaxes(o_rot, 1, 2).copy()
        self._o_size = np.asarray(object_size, dtype=float).reshape(n_o, 3)[used_o]
        if self.n_pairs == 0:
            return  # decides nothing: sure_object_overlap returns at once
        # Broadphase. A pair can penetrate deeper than the threshold only if, on every axis
        # of the object geom's frame, the gripper geom's centre lies within the object geom's
        # bounding box grown by the gripper geom's bounding sphere, less the threshold (else a
        # move along that axis shorter than the threshold separates them). The same holds for
        # the box bounding all object geoms (frame of the TCP poses), tested first.
        o_half = _half_extents(o_type, self._o_size)
        g_radius = np.where(
            g_type == SPHERE, self._g_size[:, 0], np.linalg.norm(self._g_size, axis=1)
        )
        reach = np.einsum("kij,kj->ki", np.abs(o_rot), o_half)  # (o, 3) world half extents
        low, high = (o_pos - reach).min(axis=0), (o_pos + reach).max(axis=0)
        self._box_centre = (low + high) / 2
        self._box_limit = (high - low)[None, :] / 2 + g_radius[:, None] - self.threshold
        limit = o_half[None, :, :] + g_radius[:, None, None] - self.threshold  # (g, o, 3)
        limit[self._kind < 0] = -1.0  # never a candidate
        self._limit = np.ascontiguousarray(np.moveaxis(limit, 2, 0))  # (3, g, o)
        # Ranking of candidates: the broadphase margin relative to the pair's size.
        self._scale = 1.0 / (o_half.min(axis=1)[None, :] + g_radius[:, None])  # (g, o)
        # World point (x, y, z, 1) -> coordinate j in every object geom's frame: (3, 4, o).
        offset = np.einsum("kij,ki->jk", o_rot, o_pos)  # (3, o)
        self._to_object = np.concatenate([o_rot.transpose(2, 1, 0), -offset[:, None]], axis=1)

    @classmethod
    def from_scene(cls, scene: Scene, preshape: str, safety: float = 1e-3) -> OverlapFilter:
        """The filter of ``scene`` with the gripper open in ``preshape``.

        Parameters
        ----------
        scene : Scene
            A compiled scene. Its model's TCP body pose is used and restored; its ``data`` is
            left untouched (the kinematics run in a private ``MjData``).
        preshape : str
            The gripper preshape whose open joint positions the trial starts from.
        safety : float
            Depth (m) beyond ``scene.options.collision_tolerance`` a pair must penetrate to be
            flagged. Must be >= 0.

        Returns
        -------
        OverlapFilter
            The filter. It flags nothing where the model's contacts do not come from
            contype/conaffinity alone (explicit ``<pair>`` elements, contacts disabled, a
            contact-filter callback, sleeping); pairs of bodies in an ``<exclude>`` are skipped.
        """
        if not (np.isfinite(safety) and safety >= 0):
            raise SimulationError(f"overlap filter safety={safety!r} m; expected a number >= 0")
        m = scene.model
        qpos = initial_qpos(scene, scene.gripper.check_preshape(preshape))
        d = mujoco.MjData(m)
        tcp = scene.tcp_body
        saved_pos, saved_quat = m.body_pos[tcp].copy(), m.body_quat[tcp].copy()
        try:
            m.body_pos[tcp] = 0.0
            m.body_quat[tcp] = (1.0, 0.0, 0.0, 0.0)
            d.qpos[:] = qpos
            mujoco.mj_kinematics(m, d)
        finally:
            m.body_pos[tcp] = saved_pos
            m.body_quat[tcp] = saved_quat
        # With the TCP body at identity, its frame is its parent's: express all geoms in it.
        frame_pos, frame_rot = d.xpos[tcp].copy(), d.xmat[tcp].reshape(3, 3).copy()
        geom_pos = (d.geom_xpos - frame_pos) @ frame_rot
        geom_rot = frame_rot.T @ d.geom_xmat.reshape(-1, 3, 3)

        gripper = np.flatnonzero(scene.geom_role == GeomRole.GRIPPER)
        objects = np.flatnonzero(scene.geom_role == GeomRole.OBJECT)
        elements = np.flatnonzero(scene.geom_role == GeomRole.ENVIRONMENT)
        decides = dynamic_contacts_only(m)

        def can_touch(a: np.ndarray, b: np.ndarray) -> np.ndarray:
            """(len(a), len(b)) bool: which geom pairs MuJoCo's collision detection tests."""
            touch = np.zeros((len(a), len(b)), dtype=bool)
            for i, g in enumerate(a if decides else ()):
                for k, o in enumerate(b):
                    touch[i, k] = collidable(m, g, o) and not excluded(m, g, o)
            return touch

        threshold = scene.options.collision_tolerance + float(safety)
        to_object = can_touch(gripper, objects)
        in_tcp = dict(
            gripper_type=m.geom_type[gripper],
            gripper_pos=geom_pos[gripper],
            gripper_rot=geom_rot[gripper],
            gripper_size=m.geom_size[gripper],
        )
        environment = None
        if decides and len(elements):
            environment = _environment(
                threshold,
                in_tcp,
                element_type=m.geom_type[elements],
                element_pos=geom_pos[elements],
                element_rot=geom_rot[elements],
                element_size=m.geom_size[elements],
                to_element=can_touch(gripper, elements),
                clearance=_clearance(m, gripper, objects, geom_pos, geom_rot, to_object, safety),
            )
        return cls(
            threshold=threshold,
            **in_tcp,
            object_type=m.geom_type[objects],
            object_pos=geom_pos[objects],
            object_rot=geom_rot[objects],
            object_size=m.geom_size[objects],
            pairs=np.argwhere(to_object).astype(np.intp).reshape(-1, 2),
            environment=environment,
        )

    def sure_object_overlap(
        self, pos_world_tcp: np.ndarray, quat_world_tcp: np.ndarray
    ) -> np.ndarray:
        """(B,3) m and (B,4) wxyz world TCP poses -> (B,) bool: True only where the open gripper
        surely penetrates the object deeper than the collision tolerance.

        Parameters
        ----------
        pos_world_tcp : (B, 3) float
            TCP positions, m, as a trial sets them in ``model.body_pos`` of the TCP body.
        quat_world_tcp : (B, 4) float
            TCP orientations, wxyz; normalised here, as MuJoCo's kinematics does.

        Returns
        -------
        (B,) bool
            True where MuJoCo's check will report an object collision; False means undecided.
            Poses with non-finite values or a zero quaternion are never flagged.
        """
        pos, quat = check_poses(pos_world_tcp, quat_world_tcp)
        flags = np.zeros(len(pos), dtype=bool)
        if self.n_pairs == 0:
            return flags
        # Blocks of a fixed size keep the work arrays in cache whatever the batch size.
        for start in range(0, len(pos), _BLOCK):
            block = slice(start, start + _BLOCK)
            flags[block] = self._block(pos[block], quat[block])
        return flags

    def sure_environment_collision(
        self, pos_world_tcp: np.ndarray, quat_world_tcp: np.ndarray
    ) -> np.ndarray:
        """(B,3) m and (B,4) wxyz world TCP poses -> (B,) bool: True only where the open gripper
        surely penetrates an element of the context deeper than the collision tolerance and
        surely touches no object geom, so MuJoCo's check calls the pose a ``collision``.

        Shapes, units and bad values as :meth:`sure_object_overlap`; a pose it flags is never
        one that method flags. False means undecided.
        """
        pos, quat = check_poses(pos_world_tcp, quat_world_tcp)
        flags = np.zeros(len(pos), dtype=bool)
        if self._environment is None or self.n_environment_pairs == 0:
            return flags
        for start in range(0, len(pos), _BLOCK):
            block = slice(start, start + _BLOCK)
            flags[block] = self._environment.block(pos[block], quat[block])
        return flags

    def _block(self, pos: np.ndarray, quat: np.ndarray) -> np.ndarray:
        """:meth:`sure_object_overlap` of validated arrays (B, 3) and (B, 4)."""
        n = len(pos)
        flags = np.zeros(n, dtype=bool)
        n_g, n_o = self._kind.shape
        with np.errstate(invalid="ignore", divide="ignore"):
            rot = quat_to_matrix(quat / np.linalg.norm(quat, axis=1, keepdims=True))
            # Gripper geom centres in the frame of the poses, one (B, g) array per axis. Rows
            # (hypothesis, gripper geom) near the object's bounding box go on to the per-pair
            # broadphase.
            centre = [pos[:, j, None] + rot[:, j, :] @ self._g_pos.T for j in range(3)]
            away = np.abs(centre[0] - self._box_centre[0]) - self._box_limit[:, 0]
            for j in (1, 2):
                np.maximum(
                    away, np.abs(centre[j] - self._box_centre[j]) - self._box_limit[:, j], out=away
                )
            row_hyp, row_grip = np.nonzero(away < 0)
            if len(row_hyp) == 0:
                return flags
            # Each row's gripper geom axes in the frame of the poses.
            turn = rot[row_hyp] @ self._g_rot[row_grip]
            # Row centres in every object geom's frame, one (rows, o) array per axis.
            points = np.ones((len(row_hyp), 4))
            for j in range(3):
                points[:, j] = centre[j][row_hyp, row_grip]
            local = [points @ self._to_object[j] for j in range(3)]
            # Broadphase margin (rows, o): negative for candidates.
            margin = np.abs(local[0])
            margin -= self._limit[0][row_grip]
            excess = np.empty_like(margin)
            for j in (1, 2):
                np.abs(local[j], out=excess)
                excess -= self._limit[j][row_grip]
                np.maximum(margin, excess, out=margin)
            # One sure pair settles a hypothesis: first test each hypothesis's likeliest pair
            # (the deepest broadphase margin relative to the pair's size), then the others
            # of the hypotheses still undecided.
            np.multiply(margin, self._scale[row_grip], out=excess)
            row_best = np.argmin(excess, axis=1)
            row_score = excess[np.arange(len(row_hyp)), row_best]
            table = np.full((n, n_g), np.inf)
            table[row_hyp, row_grip] = row_score
            index = np.full((n, n_g), -1, dtype=np.intp)
            index[row_hyp, row_grip] = np.arange(len(row_hyp))
            best_grip = np.argmin(table, axis=1)
            hyp = np.flatnonzero(table[np.arange(n), best_grip] < 0)
            if len(hyp) == 0:
                return flags
            row = index[hyp, best_grip[hyp]]
            obj = row_best[row]
            flags[hyp[self._sure(local, turn, row_grip[row], obj, row)]] = True
            near = margin < 0
            near[row, obj] = False
            open_rows = np.flatnonzero(~flags[row_hyp])
            row, obj = np.nonzero(near[open_rows])
            if len(row):
                row = open_rows[row]
                hyp = row_hyp[row]
                flags[hyp[self._sure(local, turn, row_grip[row], obj, row)]] = True
        return flags

    def _sure(
        self,
        local: list[np.ndarray],
        turn: np.ndarray,
        grip: np.ndarray,
        obj: np.ndarray,
        row: np.ndarray,
    ) -> np.ndarray:
        """(n,) bool: candidate (row, object geom) surely penetrates deeper than the threshold.

        A row is a (hypothesis, gripper geom) pair: ``local`` holds its centre's coordinates in
        the object geom frames, (rows, o) for each axis, ``turn`` (rows, 3, 3) its axes in the
        frame of the poses; ``grip`` is each candidate's gripper geom.
        """
        kind = self._kind[grip, obj]
        centre = np.stack([c[row, obj] for c in local], axis=1)  # (n, 3)
        sure = np.zeros(len(row), dtype=bool)
        sel = np.flatnonzero(kind == _SPHERE_BOX)  # the gripper sphere's centre in the box
        if len(sel):
            depth = sphere_in_box(centre[sel], self._o_size[obj[sel]], self._g_size[grip[sel], 0])
            sure[sel] = depth > self.threshold
        sel = np.flatnonzero(kind != _SPHERE_BOX)
        if len(sel):
            g, o = grip[sel], obj[sel]
            # The gripper geom's axes in the object geom's frame.
            axes = self._o_rot_t[o] @ turn[row[sel]]
            box = kind[sel] == _BOX_BOX
            if box.all():
                sure[sel] = box_box_deeper(
                    centre[sel], axes, self._o_size[o], self._g_size[g], self.threshold
                )
            else:
                b, s = np.flatnonzero(box), np.flatnonzero(~box)
                sure[sel[b]] = box_box_deeper(
                    centre[sel[b]], axes[b], self._o_size[o[b]], self._g_size[g[b]], self.threshold
                )
                # The object sphere's centre in the gripper box's frame.
                inside = -np.einsum("nji,nj->ni", axes[s], centre[sel[s]])
                depth = sphere_in_box(inside, self._g_size[g[s]], self._o_size[o[s], 0])
                sure[sel[s]] = depth > self.threshold
        return sure


class _Environment:
    """The parts of :meth:`OverlapFilter.sure_environment_collision`: half-spaces, element
    boxes (an :class:`OverlapFilter` whose "object" geoms are the elements) and the object's
    clearance (an :class:`OverlapFilter` of the geoms' bounding boxes at a negative threshold:
    it flags every pose where some gripper geom may touch some object geom)."""

    def __init__(self, planes: HalfSpaces, boxes: OverlapFilter, clearance: OverlapFilter):
        self.planes, self.boxes, self.clearance = planes, boxes, clearance
        self.n_pairs: int = planes.n_pairs + boxes.n_pairs

    def block(self, pos: np.ndarray, quat: np.ndarray) -> np.ndarray:
        """(B,) bool of validated (B, 3) and (B, 4) arrays."""
        with np.errstate(invalid="ignore", divide="ignore"):
            rot = quat_to_matrix(quat / np.linalg.norm(quat, axis=1, keepdims=True))
            sure = self.planes.sure(pos, rot)
            if self.boxes.n_pairs:
                sure |= self.boxes._block(pos, quat)
            candidates = np.flatnonzero(sure)
            if len(candidates):
                near = self.clearance._block(pos[candidates], quat[candidates])
                sure[candidates] = ~near
        return sure


def _clearance(
    m: mujoco.MjModel,
    gripper: np.ndarray,
    objects: np.ndarray,
    geom_pos: np.ndarray,
    geom_rot: np.ndarray,
    touch: np.ndarray,
    safety: float,
) -> OverlapFilter:
    """A filter that flags every pose where a gripper geom's bounding box comes within
    ``safety`` of an object geom's (``touch``: the (g, o) pairs MuJoCo tests). Where it flags
    nothing, no gripper-object contact exists: each geom (a mesh as its convex hull, which
    MuJoCo collides) lies inside its box, and a separating axis separates them.

    Boxes are MuJoCo's ``geom_aabb`` (centre offset and half sizes in the geom frame).
    """

    def boxes(geoms: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Type, centre, rotation and half extents of the geoms' bounding boxes."""
        aabb, rot = m.geom_aabb[geoms], geom_rot[geoms]
        centre = geom_pos[geoms] + np.einsum("nij,nj->ni", rot, aabb[:, :3])
        return np.full(len(geoms), BOX), centre, rot, aabb[:, 3:]

    pairs = np.argwhere(touch).astype(np.intp).reshape(-1, 2)
    return OverlapFilter(-float(safety), *boxes(gripper), *boxes(objects), pairs=pairs)


def _environment(
    threshold: float,
    in_tcp: dict,
    *,
    element_type: np.ndarray,
    element_pos: np.ndarray,
    element_rot: np.ndarray,
    element_size: np.ndarray,
    to_element: np.ndarray,
    clearance: OverlapFilter,
) -> _Environment:
    """The environment test of a scene: planes as half-spaces, boxes by separating axes."""
    planes = np.flatnonzero(element_type == PLANE)
    normal = element_rot[planes, :, 2]  # the plane frame's z axis, (p, 3)
    offset = np.einsum("pi,pi->p", normal, element_pos[planes])
    pairs = np.argwhere(to_element[:, planes]).tolist()
    grip = [in_tcp[f"gripper_{k}"] for k in ("type", "pos", "rot", "size")]
    half_spaces = HalfSpaces(threshold, grip[0], grip[1], grip[2], grip[3], normal, offset, pairs)
    others = np.flatnonzero(element_type != PLANE)  # boxes decided, meshes left to MuJoCo
    boxes = OverlapFilter(
        threshold,
        **in_tcp,
        object_type=element_type[others],
        object_pos=element_pos[others],
        object_rot=element_rot[others],
        object_size=element_size[others],
        pairs=np.argwhere(to_element[:, others]).astype(np.intp).reshape(-1, 2),
    )
    return _Environment(half_spaces, boxes, clearance)
