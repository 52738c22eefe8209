"""ACRONYM grasp files: a file laid out as ACRONYM's own files reads back exactly; every
malformed file is one DatabaseError naming the file and the key; written files round trip."""

from __future__ import annotations

from pathlib import Path
from urllib.parse import unquote

import h5py
import numpy as np
import pytest
from numpy.testing import assert_allclose, assert_array_equal

from grasplens.database import open_run, read, write_batch
from grasplens.database.acronym import (
    OBJECT_IN_GRIPPER,
    TRANSFORMS,
    GrasplensExtra,
    read_acronym,
    write_acronym,
)
from grasplens.database.acronym_export import export_acronym, export_file_name
from grasplens.errors import DatabaseError
from grasplens.geometry.se3 import (
    matrix_to_quat,
    quat_canonical,
    quat_to_matrix,
    quaternions_from_uniforms,
)
from grasplens.outcomes import COLLISION_OUTCOMES, OUTCOMES

N = 12


def _transforms(n: int, seed: int = 0) -> np.ndarray:
    rng = np.random.default_rng(seed)
    t = np.tile(np.eye(4), (n, 1, 1))
    t[:, :3, :3] = quat_to_matrix(quaternions_from_uniforms(rng.uniform(size=(n, 3))))
    t[:, :3, 3] = rng.normal(scale=0.1, size=(n, 3))
    return t


def build_acronym_file(path: Path, n: int = N, **replace: object) -> dict[str, object]:
    """A file with the datasets, shapes and dtypes of ACRONYM's released grasp files (as its
    data/examples/grasps/*.h5 hold them); ``replace`` swaps (or with None, drops) a dataset."""
    rng = np.random.default_rng(1)
    data: dict[str, object] = {
        TRANSFORMS: _transforms(n),
        OBJECT_IN_GRIPPER: (rng.uniform(size=n) < 0.6).astype(np.int64),
        "grasps/qualities/flex/object_motion_during_closing_linear": rng.uniform(size=n),
        "grasps/qualities/flex/object_motion_during_shaking_angular": rng.uniform(size=n),
        "gripper/configuration": np.array([0.04]),
        "gripper/type": "panda",
        "object/com": np.array([0.0, -0.002, 0.09]),
        "object/density": np.float64(150.0),
        "object/file": "meshes/Mug/10f6e09036350e92b3f21f1137c3c347.obj",
        "object/friction": np.float64(1.0),
        "object/inertia": np.eye(3) * 1e-5,
        "object/mass": np.float64(0.0130879738),
        "object/scale": np.float64(0.0002682458),
        "object/volume": np.float64(8.7e-05),
    }
    data.update(replace)
    with h5py.File(path, "w") as f:
        for key, value in data.items():
            if value is not None:
                f[key] = value  # a str becomes a UTF-8 variable-length string, as in ACRONYM
    return data


@pytest.fixture
def acronym_file(tmp_path: Path) -> tuple[Path, dict[str, object]]:
    path = tmp_path / "Mug_10f6e09036350e92b3f21f1137c3c347_0.0002682457830986903.h5"
    return path, build_acronym_file(path)


def test_an_acronym_file_reads_back_exactly(acronym_file):
    path, data = acronym_file
    grasps = read_acronym(path)
    assert len(grasps) == N
    assert_array_equal(grasps.transforms, data[TRANSFORMS])
    assert grasps.transforms.dtype == np.float64
    assert grasps.success.dtype == bool
    assert_array_equal(grasps.success, np.asarray(data[OBJECT_IN_GRIPPER]) == 1)
    assert grasps.object_file == "meshes/Mug/10f6e09036350e92b3f21f1137c3c347.obj"
    assert grasps.scale == pytest.approx(0.0002682458)
    assert grasps.mass == pytest.approx(0.0130879738)
    assert grasps.friction == 1.0
    assert grasps.gripper == "panda"
    assert grasps.grasplens is None


def test_mass_friction_and_gripper_are_optional(tmp_path):
    path = tmp_path / "g.h5"
    build_acronym_file(path, **{"object/mass": None, "object/friction": None, "gripper/type": None})
    grasps = read_acronym(path)
    assert (grasps.mass, grasps.friction, grasps.gripper) == (None, None, None)


def test_fixed_length_byte_strings_are_read(tmp_path):
    path = tmp_path / "g.h5"
    build_acronym_file(path, **{"object/file": np.bytes_(b"meshes/a.obj")})
    assert read_acronym(path).object_file == "meshes/a.obj"


def _error(path: Path) -> str:
    with pytest.raises(DatabaseError) as info:
        read_acronym(path)
    message = str(info.value)
    assert str(path) in message
    return message


@pytest.mark.parametrize("key", [TRANSFORMS, OBJECT_IN_GRIPPER, "object/file", "object/scale"])
def test_a_missing_required_dataset_is_named(tmp_path, key):
    path = tmp_path / "g.h5"
    build_acronym_file(path, **{key: None})
    message = _error(path)
    assert f"{key!r} is missing" in message


@pytest.mark.parametrize(
    ("key", "value", "expected"),
    [
        (TRANSFORMS, np.zeros((N, 3, 4)), "expected (N, 4, 4) floats"),
        (TRANSFORMS, np.zeros((N, 4, 4), dtype=np.int64), "expected (N, 4, 4) floats"),
        (OBJECT_IN_GRIPPER, np.zeros(N + 1, dtype=np.int64), f"expected ({N},) integers"),
        (OBJECT_IN_GRIPPER, np.full(N, b"x"), f"expected ({N},) integers"),
        ("object/file", np.float64(1.0), "expected a string"),
        ("object/scale", "big", "expected a number"),
        ("object/scale", np.float64(-1.0), "expected a number > 0"),
        ("object/mass", np.array([1.0, 2.0]), "expected a number"),
        ("object/friction", np.float64(np.nan), "expected a finite number"),
    ],
)
def test_a_wrong_shape_or_dtype_is_named(tmp_path, key, value, expected):
    path = tmp_path / "g.h5"
    build_acronym_file(path, **{key: value})
    message = _error(path)
    assert repr(key) in message
    assert expected in message


def test_a_label_other_than_0_or_1_names_its_row(tmp_path):
    path = tmp_path / "g.h5"
    labels = np.zeros(N, dtype=np.int64)
    labels[5] = 2
    build_acronym_file(path, **{OBJECT_IN_GRIPPER: labels})
    assert "row 5 is 2; expected 0 or 1" in _error(path)


def test_a_transform_that_is_not_rigid_names_its_row(tmp_path):
    path = tmp_path / "g.h5"
    transforms = _transforms(N)
    transforms[3, :3, :3] *= 2.0
    build_acronym_file(path, **{TRANSFORMS: transforms})
    message = _error(path)
    assert "row 3 (of 1 bad) is not a rigid transform" in message


def test_a_group_where_a_dataset_belongs_is_named(tmp_path):
    path = tmp_path / "g.h5"
    build_acronym_file(path, **{"object/scale": None})
    with h5py.File(path, "a") as f:
        f.create_group("object/scale")
    assert "is a group, not a dataset" in _error(path)


def test_a_missing_file_and_a_file_that_is_not_hdf5_are_named(tmp_path):
    assert "does not exist" in _error(tmp_path / "none.h5")
    text = tmp_path / "grasps.h5"
    text.write_text("not hdf5")
    assert "not a readable HDF5 file" in _error(text)


def test_the_same_labels_as_acronym_s_loader_reads(acronym_file):
    # acronym_tools.load_grasps returns np.array of the two datasets; success is label == 1.
    path, _ = acronym_file
    with h5py.File(path, "r") as f:
        t = np.array(f["grasps/transforms"])
        s = np.array(f["grasps/qualities/flex/object_in_gripper"])
    grasps = read_acronym(path)
    assert_allclose(grasps.transforms, t, rtol=0, atol=0)
    assert_array_equal(grasps.success, s == 1)


# ------------------------------------------------------------------------ writing and exporting
def test_a_written_file_reads_back_with_its_extra_group(tmp_path):
    transforms = _transforms(5, seed=3)
    success = np.array([True, False, True, True, False])
    extra = GrasplensExtra(
        context="table:0",
        gripper="parallel_jaw",
        hypothesis_id=np.arange(5) * 2,
        preshape=np.array(["c0"] * 5, dtype=object),
        outcome=np.array(["success", "slip", "success", "success", "collision"], dtype=object),
        reason=np.array(["", "", "", "", "open gripper overlaps the object"], dtype=object),
        n_contacts=np.array([2, 1, 3, 2, -1]),
    )
    path = write_acronym(
        tmp_path / "o.h5", transforms, success, object_file="meshes/o.obj", scale=0.5,
        mass=0.2, friction=0.8, gripper="parallel_jaw", extra=extra,
    )  # fmt: skip
    grasps = read_acronym(path)
    assert_array_equal(grasps.transforms, transforms)
    assert_array_equal(grasps.success, success)
    assert (grasps.object_file, grasps.scale, grasps.mass, grasps.friction) == (
        "meshes/o.obj", 0.5, 0.2, 0.8
    )  # fmt: skip
    assert grasps.grasplens is not None
    assert_array_equal(grasps.grasplens.outcome, extra.outcome)
    assert_array_equal(grasps.grasplens.reason, extra.reason)
    assert_array_equal(grasps.grasplens.n_contacts, extra.n_contacts)
    assert_array_equal(grasps.grasplens.hypothesis_id, extra.hypothesis_id)
    assert grasps.grasplens.context == "table:0"
    # The datasets and dtypes ACRONYM's own files have, so ACRONYM's tools read it.
    with h5py.File(path, "r") as f:
        assert f[TRANSFORMS].dtype == np.float64
        assert f[OBJECT_IN_GRIPPER].dtype == np.int64
        assert h5py.check_string_dtype(f["object/file"].dtype).encoding == "utf-8"
        assert f["object/scale"].shape == ()
    assert not [p.name for p in tmp_path.iterdir() if p.name != "o.h5"]  # no temp file left


def test_writing_refuses_arrays_of_the_wrong_shape(tmp_path):
    with pytest.raises(DatabaseError, match=r"have shape \(3, 3\); expected \(N, 4, 4\)"):
        write_acronym(tmp_path / "a.h5", np.eye(3), np.ones(3), object_file="a")
    with pytest.raises(DatabaseError, match=r"has shape \(2,\); expected \(3,\)"):
        write_acronym(tmp_path / "a.h5", _transforms(3), np.ones(2), object_file="a")
    assert not list(tmp_path.iterdir())


def test_writing_into_a_missing_folder_is_named(tmp_path):
    with pytest.raises(DatabaseError, match="cannot write ACRONYM file .*nowhere"):
        write_acronym(tmp_path / "nowhere" / "a.h5", _transforms(2), np.ones(2), object_file="a")


@pytest.fixture
def database(tmp_path, config, make_row) -> Path:
    out = tmp_path / "db"
    open_run(out, config)
    rows = [make_row(i, context=c) for c in ("free_float", "table:0") for i in range(16)]
    write_batch(out, rows)
    return out


def test_export_round_trips_poses_and_labels(database, tmp_path):
    (path,) = export_acronym(database, "table:0", tmp_path / "acronym")
    assert path.name == "mug_table-0.h5"
    stored = read(database, filters=[("context", "=", "table:0")])
    grasps = read_acronym(path)
    assert len(grasps) == len(stored) == 16
    assert_allclose(grasps.transforms[:, :3, 3], stored[["pos_x", "pos_y", "pos_z"]], atol=1e-9)
    quat = np.stack([matrix_to_quat(t[:3, :3]) for t in grasps.transforms])
    expected = quat_canonical(stored[["quat_w", "quat_x", "quat_y", "quat_z"]].to_numpy())
    assert_allclose(quat_canonical(quat), expected, atol=1e-9)
    assert_array_equal(grasps.success, stored["outcome"] == "success")
    assert grasps.success.any() and not grasps.success.all()
    extra = grasps.grasplens
    assert extra is not None and extra.context == "table:0"
    assert_array_equal(extra.outcome, stored["outcome"])
    assert_array_equal(extra.hypothesis_id, stored["hypothesis_id"])
    assert_array_equal(extra.n_contacts, stored["n_contacts"])
    assert_array_equal(extra.reason, stored["reason"].fillna(""))
    assert grasps.object_file == "mug"  # no plan: the object's name
    assert grasps.scale == 1.0


def test_export_can_leave_out_grasps_that_started_in_collision(database, tmp_path):
    (path,) = export_acronym(database, "table:0", tmp_path, collisions="exclude")
    extra = read_acronym(path).grasplens
    assert extra is not None
    assert not set(extra.outcome) & set(COLLISION_OUTCOMES)
    assert len(extra.outcome) == 16 - sum(
        OUTCOMES[i % len(OUTCOMES)] in COLLISION_OUTCOMES for i in range(16)
    )


def test_export_of_a_context_the_database_lacks_lists_its_contexts(database, tmp_path):
    with pytest.raises(DatabaseError, match=r"no trials of context 'bin:0'; its contexts: "):
        export_acronym(database, "bin:0", tmp_path)


def test_export_of_an_unknown_object_or_collision_choice_is_refused(database, tmp_path):
    with pytest.raises(DatabaseError, match=r"no trials of object\(s\) \['cup'\]"):
        export_acronym(database, "table:0", tmp_path, objects=["cup"])
    with pytest.raises(DatabaseError, match="collisions='drop'; expected one of mark, exclude"):
        export_acronym(database, "table:0", tmp_path, collisions="drop")  # type: ignore[arg-type]


def test_export_into_an_uncreatable_folder_is_named(database, tmp_path):
    blocker = tmp_path / "file"
    blocker.write_text("")
    with pytest.raises(DatabaseError, match="cannot create export folder"):
        export_acronym(database, "table:0", blocker / "sub")


@pytest.mark.parametrize(
    ("name", "file"),
    [("mug", "mug_table-0.h5"), ("YcbTomatoSoupCan", "YcbTomatoSoupCan_table-0.h5"),
     ("a-b", "a-b_table-0.h5"), ("a b", "a%20b_table-0.h5"), ("a:b", "a%3Ab_table-0.h5"),
     ("a%3Ab", "a%253Ab_table-0.h5"), ("a/b", "a%2Fb_table-0.h5"),
     ("tête", "t%C3%AAte_table-0.h5")],
)  # fmt: skip
def test_export_file_names_keep_safe_names_and_encode_the_rest(name, file):
    assert export_file_name(name, "table:0") == file
    assert unquote(file.rsplit("_table-0.h5", 1)[0]) == name  # the name comes back


def test_export_file_names_are_distinct_for_distinct_objects():
    names = ["a b", "a-b", "a:b", "a_b", "a.b", "a%20b", "a~b", "a+b", "a/b", "a\\b"]
    assert len({export_file_name(n, "free_float") for n in names}) == len(names)


def _database_of(tmp_path: Path, config: dict, make_row, objects: list[str]) -> Path:
    out = tmp_path / "db"
    open_run(out, config)
    write_batch(out, [make_row(i, object=o) for o in objects for i in range(4)])
    return out


def test_objects_whose_files_differ_only_in_case_are_refused_before_writing(
    tmp_path, config, make_row
):
    db = _database_of(tmp_path, config, make_row, ["Mug", "mug"])
    with pytest.raises(DatabaseError) as info:
        export_acronym(db, "table:0", tmp_path / "x")
    assert str(info.value) == (
        "objects 'Mug' and 'mug' would be exported to one file 'mug_table-0.h5' on a file "
        "system that ignores case; export them to separate --out folders (pass one object at "
        "a time)"
    )
    assert not (tmp_path / "x").exists()


def test_an_object_name_too_long_for_a_file_is_refused_before_writing(tmp_path, config, make_row):
    # 245 bytes fit a database folder name (object=...), not a file name with _table-0.h5.
    db = _database_of(tmp_path, config, make_row, ["mug", "n" * 245])
    with pytest.raises(DatabaseError, match=r"would be exported to a file name of 256 bytes"):
        export_acronym(db, "table:0", tmp_path / "x")
    assert not (tmp_path / "x").exists()


def test_export_into_a_file_says_it_is_a_file(database, tmp_path):
    blocker = tmp_path / "file"
    blocker.write_text("")
    with pytest.raises(DatabaseError, match=r"export folder '.*file' is a file; expected a folder"):
        export_acronym(database, "table:0", blocker)


@pytest.mark.parametrize(
    ("context", "part"),
    [("free_float", "free_float"), ("table:0", "table-0"), ("bin:12", "bin-12"),
     ("shelf:1", "shelf-1"), ("beside_box", "beside_box"), ("table-0", "table%2D0"),
     ("a b", "a%20b"), ("a%2Db", "a%252Db"), ("tête", "t%C3%AAte")],
)  # fmt: skip
def test_export_file_names_keep_built_in_contexts_readable_and_encode_the_rest(context, part):
    name = export_file_name("mug", context)
    assert name == f"mug_{part}.h5"
    assert unquote(name.removeprefix("mug_").removesuffix(".h5").replace("-", ":")) == context


def test_export_file_names_are_distinct_for_distinct_contexts():
    contexts = ["table:0", "table-0", "table%2D0", "table%3A0", "table_0", "table 0", "table.0"]
    assert len({export_file_name("mug", c) for c in contexts}) == len(contexts)


def test_a_built_in_context_and_a_context_file_of_its_spelling_export_side_by_side(
    tmp_path, config, make_row
):
    out = tmp_path / "db"
    open_run(out, {**config, "contexts": ["table:0", "table-0"]})
    write_batch(out, [make_row(i, context="table:0") for i in range(4)])
    write_batch(out, [make_row(i, context="table-0") for i in range(4, 7)])
    (built_in,) = export_acronym(out, "table:0", tmp_path / "acronym")
    (from_file,) = export_acronym(out, "table-0", tmp_path / "acronym")
    assert (built_in.name, from_file.name) == ("mug_table-0.h5", "mug_table%2D0.h5")
    for path, context, ids in ((built_in, "table:0", [0, 1, 2, 3]),
                               (from_file, "table-0", [4, 5, 6])):  # fmt: skip
        extra = read_acronym(path).grasplens
        assert extra is not None and extra.context == context
        assert extra.hypothesis_id.tolist() == ids


def test_an_export_that_would_replace_another_context_s_file_is_refused(tmp_path, config, make_row):
    # '_' joins object and context and may be in either: both files are x_free_float.h5.
    out = tmp_path / "db"
    open_run(out, {**config, "contexts": ["free_float", "float"]})
    write_batch(out, [make_row(i, context="free_float", object="x") for i in range(3)])
    write_batch(out, [make_row(i, context="float", object="x_free") for i in range(3, 5)])
    (path,) = export_acronym(out, "free_float", tmp_path / "acronym")
    before = path.read_bytes()
    with pytest.raises(DatabaseError) as info:
        export_acronym(out, "float", tmp_path / "acronym")
    assert str(info.value) == (
        f"cannot export object 'x_free' of context 'float' to {str(path)!r}: that file holds an "
        "export of context 'free_float', which it would replace; export to another --out folder"
    )
    assert path.read_bytes() == before
    assert [p.name for p in (tmp_path / "acronym").iterdir()] == ["x_free_float.h5"]
    (again,) = export_acronym(out, "free_float", tmp_path / "acronym")  # its own file: replaced
    assert again == path


def test_an_export_file_name_taken_by_a_folder_is_refused_before_writing(database, tmp_path):
    (tmp_path / "acronym" / "mug_table-0.h5").mkdir(parents=True)
    with pytest.raises(DatabaseError, match=r"mug_table-0.h5': it is a folder; expected a file"):
        export_acronym(database, "table:0", tmp_path / "acronym")
