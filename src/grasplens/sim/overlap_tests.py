"""The exact tests behind the overlap pre-filter (:mod:`grasplens.sim.prefilter`), on arrays.

Which geom pairs MuJoCo's collision detection tests in a compiled model (contype/conaffinity,
body filters, exclusions, features the filter does not model), and how deep two shapes
penetrate: box in box by separating axes, sphere in box, and box or sphere in a half-space as
MuJoCo's plane colliders report it. Every function works on whole arrays; none calls MuJoCo's
collision detection. Not for deciding a hypothesis (that is the pre-filter's job).
"""

from __future__ import annotations

import mujoco
import numpy as np

from grasplens.errors import SimulationError

__all__ = [
    "BOX",
    "PLANE",
    "SPHERE",
    "HalfSpaces",
    "box_box_deeper",
    "check_poses",
    "collidable",
    "dynamic_contacts_only",
    "excluded",
    "sphere_in_box",
]

BOX = int(mujoco.mjtGeom.mjGEOM_BOX)
SPHERE = int(mujoco.mjtGeom.mjGEOM_SPHERE)
PLANE = int(mujoco.mjtGeom.mjGEOM_PLANE)
# Corner k of a box has signs (bit 0: x, bit 1: y, bit 2: z), as MuJoCo's plane-box collider
# visits them: (3, 8).
_CORNER_SIGNS = np.array([[1 if k & (1 << j) else -1 for k in range(8)] for j in range(3)], float)
# A corner's height above a box's centre within this fraction of the box's size counts as "maybe
# on the plane's side" (rounding may put it on either side in MuJoCo).
_CORNER_TIE = 1e-9
# Edge-edge axes shorter than this (the sine of the angle between the edges) are skipped; the
# remaining axes then bound the depth to within about this fraction of the boxes' size.
_MIN_EDGE_AXIS = 1e-9


def collidable(m: mujoco.MjModel, g: int, o: int) -> bool:
    """Whether MuJoCo's dynamic collision detection may test geoms ``g`` and ``o``.

    The contype/conaffinity rule and the body filters (same weld body, parent-child welds).
    Explicit exclusions are handled by the caller.
    """
    if not (
        (m.geom_contype[g] & m.geom_conaffinity[o]) or (m.geom_contype[o] & m.geom_conaffinity[g])
    ):
        return False
    weld_g = int(m.body_weldid[m.geom_bodyid[g]])
    weld_o = int(m.body_weldid[m.geom_bodyid[o]])
    if weld_g == weld_o:
        return False
    parent_g = int(m.body_weldid[m.body_parentid[weld_g]])
    parent_o = int(m.body_weldid[m.body_parentid[weld_o]])
    filter_parent = not (m.opt.disableflags & mujoco.mjtDisableBit.mjDSBL_FILTERPARENT)
    if filter_parent and weld_g and weld_o and (weld_g == parent_o or weld_o == parent_g):
        return False
    return True


def excluded(m: mujoco.MjModel, g: int, o: int) -> bool:
    """Conservative: whether an ``<exclude>`` names the geoms' bodies or their weld bodies."""
    if m.nexclude == 0:
        return False
    signature = np.asarray(m.exclude_signature, dtype=np.int64)
    named = set(zip((signature >> 16).tolist(), (signature & 0xFFFF).tolist(), strict=True))
    bg, bo = int(m.geom_bodyid[g]), int(m.geom_bodyid[o])
    for a in (bg, int(m.body_weldid[bg])):
        for b in (bo, int(m.body_weldid[bo])):
            if (a, b) in named or (b, a) in named:
                return True
    return False


def dynamic_contacts_only(m: mujoco.MjModel) -> bool:
    """Whether contacts come only from contype/conaffinity pairs, as the filter assumes.

    False (the filter then decides nothing) with explicit ``<pair>`` elements, contacts
    disabled, a contact-filter callback installed, or sleeping or IPC enabled (features whose
    effect on which contacts exist the filter does not model).
    """
    disabled = mujoco.mjtDisableBit.mjDSBL_CONTACT | mujoco.mjtDisableBit.mjDSBL_CONSTRAINT
    enabled = mujoco.mjtEnableBit.mjENBL_SLEEP | mujoco.mjtEnableBit.mjENBL_IPC
    return not (
        m.npair
        or m.opt.disableflags & disabled
        or m.opt.enableflags & enabled
        or mujoco.get_mjcb_contactfilter() is not None
    )


def box_box_deeper(
    centre: np.ndarray,
    axes: np.ndarray,
    half_1: np.ndarray,
    half_2: np.ndarray,
    threshold: float,
) -> np.ndarray:
    """(n,) bool: box 2 penetrates box 1 deeper than ``threshold`` (m; separating axes).

    Box 1 is axis-aligned at the origin with half extents ``half_1`` (n, 3); box 2 has
    centre ``centre`` (n, 3), axes the columns of ``axes`` (n, 3, 3) and ``half_2``.
    """
    # Structure of arrays: rows of n values, with index 3 and 4 repeating 0 and 1 so that
    # cyclic shifts of the axes are slices (views), not copies: r[i, j] for i, j < 5.
    n = len(centre)
    r = np.empty((5, 5, n))
    r[:3, :3] = np.moveaxis(axes, 0, -1)
    r[3:, :3] = r[:2, :3]
    r[:, 3:] = r[:, :2]
    vectors = np.empty((3, 5, n))
    vectors[0, :3], vectors[1, :3], vectors[2, :3] = centre.T, half_1.T, half_2.T
    vectors[:, 3:] = vectors[:, :2]
    t, h1, h2 = vectors
    abs_r = np.abs(r)
    r3, abs_r3 = r[:3, :3], abs_r[:3, :3]
    # Face normals of box 1, then of box 2: overlap = radius 1 + radius 2 - centre distance.
    face_1 = h1[:3] + (abs_r3 * h2[None, :3]).sum(axis=1) - np.abs(t[:3])
    face_2 = (abs_r3 * h1[:3, None]).sum(axis=0) - np.abs((r3 * t[:3, None]).sum(axis=0))
    face_2 += h2[:3]
    sure = (face_1.min(axis=0) > threshold) & (face_2.min(axis=0) > threshold)
    keep = np.flatnonzero(sure)
    if len(keep) == 0:
        return sure
    if len(keep) < n:
        r, abs_r, t, h1, h2 = (
            r[..., keep],
            abs_r[..., keep],
            t[:, keep],
            h1[:, keep],
            h2[:, keep],
        )
    # Edge axes L[i, j] = e_i x B_j (box 1 axis i, box 2 axis j). With k = i + 1 and
    # m = i + 2 (mod 3), L_k = -r[m, j] and L_m = r[k, j]; its projection on B_l follows
    # from B_j x B_(j+1) = B_(j+2), as r is a rotation.
    r_k, r_m = r[1:4, :3], r[2:5, :3]  # r[i + 1, j], r[i + 2, j]
    length = np.sqrt(r_k * r_k + r_m * r_m)
    radius = h1[1:4, None] * abs_r[2:5, :3] + h1[2:5, None] * abs_r[1:4, :3]
    radius += h2[None, 1:4] * abs_r[:3, 2:5] + h2[None, 2:5] * abs_r[:3, 1:4]
    radius -= np.abs(t[2:5, None] * r_k - t[1:4, None] * r_m)
    radius -= threshold * length
    # Nearly parallel edges: the other axes already bound the depth (see _MIN_EDGE_AXIS).
    ok = (radius > 0) | (length <= _MIN_EDGE_AXIS)
    sure[keep] = ok.all(axis=(0, 1))
    return sure


def check_poses(
    pos_world_tcp: np.ndarray, quat_world_tcp: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """The (B, 3) and (B, 4) float arrays of a batch of TCP poses, or SimulationError."""
    pos = np.asarray(pos_world_tcp, dtype=float)
    quat = np.asarray(quat_world_tcp, dtype=float)
    if pos.ndim != 2 or pos.shape[1] != 3:
        raise SimulationError(f"pos_world_tcp has shape {pos.shape}; expected (B, 3)")
    if quat.ndim != 2 or quat.shape[1] != 4:
        raise SimulationError(f"quat_world_tcp has shape {quat.shape}; expected (B, 4)")
    if len(pos) != len(quat):
        raise SimulationError(
            f"pos_world_tcp has {len(pos)} rows and quat_world_tcp {len(quat)}; "
            "expected (B, 3) and (B, 4) with the same B"
        )
    return pos, quat


class HalfSpaces:
    """Gripper boxes and spheres against plane elements (solid below the plane).

    threshold : m; a pair counts where its depth exceeds it.
    gripper_type, gripper_pos, gripper_rot, gripper_size : (g,), (g, 3), (g, 3, 3), (g, 3):
        MuJoCo type, centre (m), rotation and MuJoCo size of the gripper geoms, TCP frame.
    normal, offset : (p, 3), (p,): the planes in the frame of the TCP poses, a point x inside
        where normal . x <= offset (m). pairs : (gripper index, plane index) pairs to test;
        those whose gripper geom is neither a box nor a sphere are dropped.
    """

    def __init__(
        self,
        threshold: float,
        gripper_type: np.ndarray,
        gripper_pos: np.ndarray,
        gripper_rot: np.ndarray,
        gripper_size: np.ndarray,
        normal: np.ndarray,
        offset: np.ndarray,
        pairs: list[list[int]] | list[tuple[int, int]],
    ) -> None:
        decided = [(g, p) for g, p in pairs if gripper_type[g] in (BOX, SPHERE)]
        self.n_pairs: int = len(decided)
        grip = np.array([g for g, _ in decided], dtype=np.intp)
        plane = np.array([p for _, p in decided], dtype=np.intp)
        self.threshold = threshold
        self._pos, self._rot = gripper_pos[grip], gripper_rot[grip]  # (n, 3), (n, 3, 3)
        self._size = gripper_size[grip]  # (n, 3)
        self._sphere = gripper_type[grip] == SPHERE  # (n,)
        self._normal, self._offset = normal[plane], offset[plane]  # (n, 3), (n,)
        self._tie = _CORNER_TIE * self._size.sum(axis=1)  # (n,)

    def sure(self, pos: np.ndarray, rot: np.ndarray) -> np.ndarray:
        """(B,) bool: some pair surely deeper than the threshold. pos (B, 3), rot (B, 3, 3)."""
        if self.n_pairs == 0:
            return np.zeros(len(pos), dtype=bool)
        centre = pos[:, None, :] + np.einsum("bij,nj->bni", rot, self._pos)  # (B, n, 3)
        height = np.einsum("bni,ni->bn", centre, self._normal) - self._offset  # of the centre
        # A box corner's height above the centre: the sum over the box's axes of sign x half
        # extent x (normal . axis), as MuJoCo's plane-box collider computes it.
        along = np.einsum("ni,bik,nkj->bnj", self._normal, rot, self._rot) * self._size
        corner = along @ _CORNER_SIGNS  # (B, n, 8)
        # MuJoCo reports at most 4 corners, those at or below the centre, in corner order: with
        # exactly 4 such corners (no near-tie) the deepest is among them; otherwise trust only
        # the centre's depth, which every corner it reports exceeds.
        exact = (corner <= self._tie[None, :, None]).sum(axis=2) == 4
        box_depth = np.where(exact, -(height + corner.min(axis=2)), -height)
        depth = np.where(self._sphere[None, :], self._size[None, :, 0] - height, box_depth)
        return (depth > self.threshold).any(axis=1)


def sphere_in_box(centre: np.ndarray, half: np.ndarray, radius: np.ndarray) -> np.ndarray:
    """(n,) depth of spheres in boxes: radius minus the signed distance from the sphere's
    centre (n, 3), in the box frame, to the surface of the box (half extents (n, 3))."""
    outside = np.abs(centre) - half
    distance = np.sqrt(np.square(np.maximum(outside, 0.0)).sum(axis=1))
    inside = np.minimum(outside.max(axis=1), 0.0)  # minus the distance to the nearest face
    return radius - distance - inside
