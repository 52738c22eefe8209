"""Point clouds of an object on a table, as a robot's camera sees them (seed 002).

Reading clouds, depth images and stereo pairs; the table plane, the object's cluster and its
minimum-area footprint rectangle; normals and curvature by local PCA; region growing into smooth
regions. Plain numpy arrays in metres, in the cloud's own frame.

Every name is imported from its module on first use (``_EXPORTS``; see
:mod:`grasplens`), so importing the package loads none of them.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

if TYPE_CHECKING:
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

#: Where each lazily imported name of ``__all__`` is defined.
_EXPORTS: dict[str, str] = {
    "CLOUD_READERS": "grasplens.perception.clouds",
    "DEPTH_PNG_SCALE": "grasplens.perception.depth",
    "DroppedPointsWarning": "grasplens.perception.clouds",
    "Intrinsics": "grasplens.perception.depth",
    "ObjectBox": "grasplens.perception.rectangle",
    "PerceptionError": "grasplens.perception.clouds",
    "Plane": "grasplens.perception.table",
    "SGBMParams": "grasplens.perception.stereo",
    "SGBM_MODES": "grasplens.perception.stereo",
    "StereoCalibration": "grasplens.perception.stereo",
    "TableFit": "grasplens.perception.table",
    "as_points": "grasplens.perception.clouds",
    "depth_to_cloud": "grasplens.perception.depth",
    "disparity_sgbm": "grasplens.perception.stereo",
    "disparity_to_depth": "grasplens.perception.stereo",
    "estimate_normals": "grasplens.perception.normals",
    "find_table_plane": "grasplens.perception.table",
    "grow_regions": "grasplens.perception.regions",
    "min_area_rectangle": "grasplens.perception.rectangle",
    "nearest_neighbors": "grasplens.perception.normals",
    "object_box": "grasplens.perception.rectangle",
    "object_cluster": "grasplens.perception.table",
    "palm_regions": "grasplens.perception.regions",
    "read_cloud": "grasplens.perception.clouds",
    "read_depth_png": "grasplens.perception.depth",
    "read_intrinsics": "grasplens.perception.depth",
    "read_npy": "grasplens.perception.clouds",
    "read_ply": "grasplens.perception.clouds",
    "read_stereo_calibration": "grasplens.perception.stereo",
    "read_stereo_pair": "grasplens.perception.stereo",
    "read_xyz": "grasplens.perception.clouds",
    "region_extents": "grasplens.perception.regions",
    "stereo_to_cloud": "grasplens.perception.stereo",
    "write_depth_png": "grasplens.perception.depth",
}

if not TYPE_CHECKING:  # type checkers see the imports above, not a catch-all __getattr__

    def __getattr__(name: str) -> object:
        from grasplens import _lazy_attribute

        return _lazy_attribute(__name__, _EXPORTS, name)

    def __dir__() -> list[str]:
        return sorted({*globals(), *__all__})
