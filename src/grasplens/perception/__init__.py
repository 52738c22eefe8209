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
from grasplens.perception.depth import (
    DEPTH_PNG_SCALE,
    Intrinsics,
    depth_to_cloud,
    read_depth_png,
    read_intrinsics,
    write_depth_png,
)
from grasplens.perception.normals import estimate_normals, nearest_neighbors
from grasplens.perception.rectangle import ObjectBox, min_area_rectangle, object_box
from grasplens.perception.regions import grow_regions, palm_regions, region_extents
from grasplens.perception.stereo import (
    SGBM_MODES,
    SGBMParams,
    StereoCalibration,
    disparity_sgbm,
    disparity_to_depth,
    read_stereo_calibration,
    read_stereo_pair,
    stereo_to_cloud,
)
from grasplens.perception.table import Plane, TableFit, find_table_plane, object_cluster

__all__ = [
    "CLOUD_READERS",
    "DEPTH_PNG_SCALE",
    "DroppedPointsWarning",
    "Intrinsics",
    "ObjectBox",
    "PerceptionError",
    "Plane",
    "SGBMParams",
    "SGBM_MODES",
    "StereoCalibration",
    "TableFit",
    "as_points",
    "depth_to_cloud",
    "disparity_sgbm",
    "disparity_to_depth",
    "estimate_normals",
    "find_table_plane",
    "grow_regions",
    "min_area_rectangle",
    "nearest_neighbors",
    "object_box",
    "object_cluster",
    "palm_regions",
    "read_cloud",
    "read_depth_png",
    "read_intrinsics",
    "read_npy",
    "read_ply",
    "read_stereo_calibration",
    "read_stereo_pair",
    "read_xyz",
    "region_extents",
    "stereo_to_cloud",
    "write_depth_png",
]
