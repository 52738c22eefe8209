"""Given grasp poses: CSV, Parquet, NPY and ACRONYM files read to the same poses, the TCP offset,
and one-line errors naming the file, the row and the value."""

from __future__ import annotations

import h5py
import numpy as np
import pandas as pd
import pytest
import trimesh
from numpy.testing import assert_allclose, assert_array_equal

from grasplens.errors import ConfigError
from grasplens.geometry.se3 import SE3, quat_canonical, quat_to_matrix
from grasplens.objects import load_object
from grasplens.sim.given import (
    POSE_COLUMNS,
    GivenPoses,
    GivenSampler,
    read_given_poses,
    tcp_offset_pose,
)

RNG = np.random.default_rng(5)
N = 6
POS = RNG.uniform(-0.1, 0.1, (N, 3))
QUAT = quat_canonical(RNG.normal(size=(N, 4)))


def _transforms(pos: np.ndarray = POS, quat: np.ndarray = QUAT) -> np.ndarray:
    t = np.tile(np.eye(4), (len(pos), 1, 1))
    t[:, :3, :3] = quat_to_matrix(quat)
    t[:, :3, 3] = pos
    return t


def _csv(path, ids=None, **columns):
    frame = pd.DataFrame(np.column_stack([POS, QUAT]), columns=list(POSE_COLUMNS))
    if ids is not None:
        frame.insert(0, "id", ids)
    for name, values in columns.items():
        frame[name] = values
    frame.to_csv(path, index=False)
    return path


def _acronym(path, transforms: np.ndarray):
    """A grasp file in ACRONYM's layout (the datasets grasplens reads and their neighbours)."""
    with h5py.File(path, "w") as f:
        f["grasps/transforms"] = transforms
        f["grasps/qualities/flex/object_in_gripper"] = np.ones(len(transforms))
        f["object/file"] = "meshes/Mug/abc.obj"
        f["object/scale"] = 0.01
    return path


def test_csv_parquet_npy_and_acronym_files_give_the_same_poses(tmp_path):
    csv = read_given_poses(_csv(tmp_path / "g.csv"))
    frame = pd.read_csv(tmp_path / "g.csv")
    frame.to_parquet(tmp_path / "g.parquet")
    parquet = read_given_poses(tmp_path / "g.parquet")
    np.save(tmp_path / "g.npy", _transforms())
    npy = read_given_poses(tmp_path / "g.npy")
    h5 = read_given_poses(_acronym(tmp_path / "g.h5", _transforms()))
    for given in (csv, parquet, npy, h5):
        assert_array_equal(given.ids, np.arange(N))
        assert_allclose(given.pos, POS, atol=1e-15)
        assert_allclose(given.quat, QUAT, atol=1e-12)
    assert_array_equal(csv.quat, QUAT)  # a CSV's numbers come back bit for bit
    assert csv.path == str((tmp_path / "g.csv").resolve())


def test_ids_come_from_the_id_column(tmp_path):
    given = read_given_poses(_csv(tmp_path / "g.csv", ids=[40, 3, 7, 0, 12, 99]))
    assert_array_equal(given.ids, [40, 3, 7, 0, 12, 99])
    mesh = load_object("box").mesh
    h = GivenSampler(given).sample(mesh, 0, np.array([7, 40]))
    assert_array_equal(h.ids, [7, 40])
    assert_array_equal(h.pos, POS[[2, 0]])
    assert_array_equal(h.quat, QUAT[[2, 0]])


def test_the_sampler_records_the_nearest_surface_point_and_the_offset_along_the_approach():
    mesh = load_object("box").mesh
    surface = mesh.vertices[:3] * 0.5 + mesh.vertices[3:6] * 0.5  # points on (or in) the box
    surface, _, _ = trimesh.proximity.closest_point(mesh, surface)
    approach = quat_to_matrix(QUAT[:3])[:, :, 2]
    pos = surface - 0.03 * approach  # eq. 2's form with d = 3 cm, small enough to stay nearest
    given = GivenPoses(np.arange(3), pos, QUAT[:3], "x.csv", "0")
    h = GivenSampler(given).sample(mesh, 123, np.arange(3))
    nearest, _, _ = trimesh.proximity.closest_point(mesh, pos)
    assert_allclose(h.surface, nearest, atol=1e-12)
    assert_allclose(h.offset, np.einsum("ij,ij->i", nearest - pos, approach), atol=1e-12)


def test_the_tcp_offset_is_applied_on_the_right(tmp_path):
    offset = SE3((0.01, -0.02, 0.1034), tuple(quat_canonical(np.array([0.9, 0.1, -0.3, 0.2]))))
    given = read_given_poses(_csv(tmp_path / "g.csv"), offset)
    for i in range(N):
        expected = SE3(tuple(POS[i]), tuple(QUAT[i])) @ offset
        assert_allclose(given.pos[i], expected.pos, atol=1e-15)
        assert_allclose(given.quat[i], expected.quat, atol=1e-15)


def test_quaternions_a_little_off_unit_are_normalised(tmp_path):
    quat = QUAT * (1 + 5e-7)
    frame = pd.DataFrame(np.column_stack([POS, quat]), columns=list(POSE_COLUMNS))
    frame.to_csv(tmp_path / "g.csv", index=False)
    assert_allclose(read_given_poses(tmp_path / "g.csv").quat, QUAT, atol=1e-15)


def test_an_unknown_id_is_refused_naming_the_file(tmp_path):
    given = read_given_poses(_csv(tmp_path / "g.csv", ids=[1, 2, 3, 4, 5, 6]))
    with pytest.raises(ConfigError, match=r"hypothesis id 0 is not in '.*g\.csv'.*ids 1 \.\. 6"):
        given.rows(np.array([0]))


# ------------------------------------------------------------------------------------- errors
def _bad_csv(tmp_path, row: int, column: str, value) -> str:
    frame = pd.DataFrame(np.column_stack([POS, QUAT]), columns=list(POSE_COLUMNS)).astype(object)
    frame.loc[row, column] = value
    path = tmp_path / "bad.csv"
    frame.to_csv(path, index=False)
    return str(path)


@pytest.mark.parametrize(
    ("column", "value", "message"),
    [
        ("y", np.nan, r"row 2 \(line 4\): y = nan; expected a finite number"),
        ("qx", "abc", r"row 2 \(line 4\): qx = 'abc'; expected a finite number"),
    ],
)
def test_a_value_that_is_not_a_number_names_the_row_and_column(tmp_path, column, value, message):
    with pytest.raises(ConfigError, match=r"hypotheses file '.*bad\.csv' " + message):
        read_given_poses(_bad_csv(tmp_path, 2, column, value))


def test_a_zero_quaternion_is_refused(tmp_path):
    path = tmp_path / "bad.csv"
    frame = pd.DataFrame(np.column_stack([POS, QUAT]), columns=list(POSE_COLUMNS))
    frame.loc[4, ["qw", "qx", "qy", "qz"]] = 0.0
    frame.to_csv(path, index=False)
    with pytest.raises(ConfigError, match=r"row 4 \(line 6\): quaternion .* = \(0, 0, 0, 0\) has "
                                          r"norm 0; expected a unit quaternion"):  # fmt: skip
        read_given_poses(path)


def test_a_pose_far_from_the_object_is_refused_naming_it(tmp_path):
    path = tmp_path / "mm.csv"
    frame = pd.DataFrame(np.column_stack([POS, QUAT]), columns=list(POSE_COLUMNS))
    frame.loc[3, "z"] = 120.0  # millimetres in a file of metres
    frame.to_csv(path, index=False)
    message = r"mm\.csv': pose 3 \(id 3\) puts the TCP at \(.*, 120\) m in the object frame; "
    with pytest.raises(ConfigError, match=message + "expected within ±10 m"):
        read_given_poses(path)


def test_a_tcp_offset_that_moves_a_pose_far_away_is_refused(tmp_path):
    path = tmp_path / "ok.csv"
    pd.DataFrame(np.column_stack([POS, QUAT]), columns=list(POSE_COLUMNS)).to_csv(path, index=False)
    with pytest.raises(ConfigError, match=r"pose 0 \(id 0\) puts the TCP at"):
        read_given_poses(path, SE3((0.0, 0.0, 20.0)))  # >= 11.5 m on some axis, any rotation


def test_a_non_unit_quaternion_is_refused(tmp_path):
    path = tmp_path / "bad.csv"
    frame = pd.DataFrame(np.column_stack([POS, QUAT * 1.01]), columns=list(POSE_COLUMNS))
    frame.to_csv(path, index=False)
    with pytest.raises(ConfigError, match=r"row 0 \(line 2\): quaternion .* has norm 1\.01;"):
        read_given_poses(path)


def test_a_missing_column_is_named(tmp_path):
    path = tmp_path / "bad.csv"
    pd.DataFrame(np.column_stack([POS, QUAT[:, :3]]), columns=list(POSE_COLUMNS[:6])).to_csv(
        path, index=False
    )
    with pytest.raises(ConfigError, match=r"bad\.csv' has no column qz; expected columns x y z"):
        read_given_poses(path)


@pytest.mark.parametrize(
    ("ids", "message"),
    [
        ([0, 1, 2, 1, 4, 5], r"row 3 \(line 5\): id = 1 repeats row 1's; expected each id once"),
        ([0, 1, -2, 3, 4, 5], r"row 2 \(line 4\): id = -2; expected an integer >= 0"),
        ([0, 1.5, 2, 3, 4, 5], r"row 1 \(line 3\): id = 1.5; expected an integer >= 0"),
    ],
)
def test_bad_ids_are_refused_naming_the_row(tmp_path, ids, message):
    with pytest.raises(ConfigError, match=message):
        read_given_poses(_csv(tmp_path / "g.csv", ids=ids))


def test_a_file_without_poses_is_refused(tmp_path):
    path = tmp_path / "empty.csv"
    path.write_text(",".join(POSE_COLUMNS) + "\n")
    with pytest.raises(ConfigError, match=r"empty\.csv' holds no poses; expected at least one"):
        read_given_poses(path)


def test_an_unknown_suffix_is_refused_listing_the_formats(tmp_path):
    path = tmp_path / "grasps.txt"
    path.write_text("x")
    with pytest.raises(ConfigError, match=r"suffix '\.txt'; expected one of \.csv, \.parquet"):
        read_given_poses(path)


def test_an_unreadable_file_is_refused(tmp_path):
    with pytest.raises(ConfigError, match=r"cannot read hypotheses file '.*nowhere\.csv'"):
        read_given_poses(tmp_path / "nowhere.csv")


def test_a_broken_parquet_file_is_refused(tmp_path):
    path = tmp_path / "g.parquet"
    path.write_bytes(b"not parquet at all")
    with pytest.raises(ConfigError, match=r"g\.parquet' is not a readable Parquet table"):
        read_given_poses(path)


def test_a_broken_csv_file_is_refused(tmp_path):
    path = tmp_path / "g.csv"
    path.write_text('x,y,z,qw,qx,qy,qz\n"1,2\n')  # an unterminated quote
    with pytest.raises(ConfigError, match=r"g\.csv' is not a readable CSV table"):
        read_given_poses(path)


def test_an_npy_of_objects_is_refused_without_unpickling(tmp_path):
    path = tmp_path / "g.npy"
    np.save(path, np.array([{"a": 1}], dtype=object), allow_pickle=True)
    with pytest.raises(ConfigError, match=r"g\.npy' is not a readable NPY array of numbers"):
        read_given_poses(path)


def test_an_npy_of_the_wrong_shape_is_refused(tmp_path):
    np.save(tmp_path / "g.npy", np.zeros((3, 7)))
    with pytest.raises(ConfigError, match=r"transform has shape \(3, 7\) \(float64\); expected "
                                          r"\(N, 4, 4\)"):  # fmt: skip
        read_given_poses(tmp_path / "g.npy")


@pytest.mark.parametrize(
    ("edit", "message"),
    [
        (lambda t: t.__setitem__((1, 0, 3), np.inf), r"transform 1: holds inf; expected finite"),
        (
            lambda t: t.__setitem__((2, 3, 0), 0.5),
            r"transform 2: last row is \[0\.5, 0\.0, 0\.0, "
            r"1\.0\]; expected \[0, 0, 0, 1\]",
        ),
        (
            lambda t: t.__setitem__((3, 0, 0), t[3, 0, 0] * 1.001),
            r"transform 3: rotation .* is "
            "not orthonormal with det",
        ),
        (lambda t: t.__setitem__((4, slice(0, 3), 0), -t[4, :3, 0]), r"transform 4: rotation"),
    ],
)
def test_a_transform_that_is_not_rigid_is_refused_naming_it(tmp_path, edit, message):
    transforms = _transforms()
    edit(transforms)
    np.save(tmp_path / "g.npy", transforms)
    with pytest.raises(ConfigError, match=r"hypotheses file '.*g\.npy' " + message):
        read_given_poses(tmp_path / "g.npy")


def test_an_acronym_file_without_transforms_is_refused(tmp_path):
    with h5py.File(tmp_path / "g.h5", "w") as f:
        f["object/scale"] = 1.0
    with pytest.raises(ConfigError, match=r"g\.h5': 'grasps/transforms' is missing"):
        read_given_poses(tmp_path / "g.h5")


def test_an_acronym_transform_that_is_not_rigid_is_named(tmp_path):
    transforms = _transforms()
    transforms[5, 3, 3] = 2.0
    with pytest.raises(ConfigError, match=r"g\.h5': 'grasps/transforms' row 5 .* is not a rigid"):
        read_given_poses(_acronym(tmp_path / "g.h5", transforms))


def test_a_grasplens_export_keeps_its_hypothesis_ids(tmp_path):
    from grasplens.database.acronym import GrasplensExtra, write_acronym

    ids = np.array([40, 3, 7, 0, 12, 99])
    extra = GrasplensExtra(
        context="table:0",
        gripper="parallel_jaw",
        hypothesis_id=ids,
        preshape=np.array(["default"] * N, dtype=object),
        outcome=np.array(["success"] * N, dtype=object),
        reason=np.array([""] * N, dtype=object),
        n_contacts=np.zeros(N, dtype=np.int32),
    )
    write_acronym(
        tmp_path / "g.h5", _transforms(), np.ones(N, bool), object_file="box", extra=extra
    )
    given = read_given_poses(tmp_path / "g.h5")
    assert_array_equal(given.ids, ids)
    assert_allclose(given.pos, POS, atol=1e-15)


def test_a_file_that_is_not_hdf5_is_refused(tmp_path):
    path = tmp_path / "g.h5"
    path.write_bytes(b"plain text")
    with pytest.raises(ConfigError, match=r"g\.h5' as an ACRONYM grasp file: not a readable HDF5"):
        read_given_poses(path)


@pytest.mark.parametrize(
    ("values", "message"),
    [
        ((0.0, 0.1), r"tcp offset \[0\.0, 0\.1\]; expected x,y,z or x,y,z,qw,qx,qy,qz"),
        ((0, 0, 0.1, 2, 0, 0, 0), r"tcp offset quaternion \[2\.0, 0\.0, 0\.0, 0\.0\] has norm 2"),
        ((0, 0, np.nan), r"tcp offset \[0, 0, nan\]; expected"),
        ((0, 0, 1e6), r"tcp offset \[0, 0, 1000000\.0\]; expected a position within ±10 m"),
    ],
)
def test_a_bad_tcp_offset_is_refused(values, message):
    with pytest.raises(ConfigError, match=message):
        tcp_offset_pose(values)


def test_a_tcp_offset_of_three_numbers_is_a_translation():
    assert tcp_offset_pose((0, 0, 0.1034)) == SE3((0.0, 0.0, 0.1034))
