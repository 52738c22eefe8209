"""Hand-placed grasps shared by the simulation tests."""

from __future__ import annotations

import numpy as np
import pytest

from grasplens.geometry import SE3
from grasplens.sim.scene import Scene


def _top_grasp(scene: Scene, obj, depth: float = 0.02) -> SE3:
    """TCP pose (object frame) for a grasp from straight above, closing across the object's
    thinnest horizontal extent, the pads' centre ``depth`` below the object's top."""
    world = scene.pose_world_obj
    verts = world.apply(obj.mesh.vertices)
    lo, hi = verts.min(axis=0), verts.max(axis=0)
    centre = (lo + hi) / 2
    thin = int(np.argmin((hi - lo)[:2]))
    x_axis = np.eye(3)[thin]
    z_axis = np.array([0.0, 0.0, -1.0])
    rot = np.column_stack([x_axis, np.cross(z_axis, x_axis), z_axis])
    pose_world_tcp = SE3.from_matrix(
        np.block([[rot, np.array([centre[0], centre[1], hi[2] - depth])[:, None]], [0, 0, 0, 1]])
    )
    return world.inverse() @ pose_world_tcp


@pytest.fixture(scope="session")
def top_grasp():
    """``top_grasp(scene, obj, depth=0.02)``: the TCP pose of a grasp from straight above."""
    return _top_grasp
