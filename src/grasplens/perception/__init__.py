"""Point clouds of an object on a table, as a robot's camera sees them (seed 002).

Reading clouds, depth images and stereo pairs; the table plane, the object's cluster and its
minimum-area footprint rectangle; normals and curvature by local PCA; region growing into smooth
regions. Plain numpy arrays in metres, in the cloud's own frame.
"""

from grasplens.perception.clouds import (
    CLOUD_READERS,
    DroppedPointsWarning,
    PerceptionError,
    as_points,
    read_cloud,
    read_npy,
    read_ply,
    read_xyz,
)
from grasplens.perception.normals import estimate_normals, nearest_neighbors
from grasplens.perception.rectangle import ObjectBox, min_area_rectangle, object_box
from grasplens.perception.regions import grow_regions, palm_regions, region_extents
from grasplens.perception.table import Plane, TableFit, find_table_plane, object_cluster

__all__ = [
    "CLOUD_READERS",
    "DroppedPointsWarning",
    "ObjectBox",
    "PerceptionError",
    "Plane",
    "TableFit",
    "as_points",
    "estimate_normals",
    "find_table_plane",
    "grow_regions",
    "min_area_rectangle",
    "nearest_neighbors",
    "object_box",
    "object_cluster",
    "palm_regions",
    "read_cloud",
    "read_npy",
    "read_ply",
    "read_xyz",
    "region_extents",
]
