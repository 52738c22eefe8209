"""Reading PLY (ascii, binary little-endian), XYZ and NPY clouds, and every error they raise."""

from __future__ import annotations

import warnings
from pathlib import Path

import numpy as np
import pytest
from numpy.testing import assert_allclose

from grasplens.errors import GraspLensError
from grasplens.perception import (
    DroppedPointsWarning,
    PerceptionError,
    as_points,
    read_cloud,
    read_npy,
    read_ply,
    read_xyz,
)

POINTS = np.array([[0.1, -0.2, 0.3], [1.5, 2.25, -3.0], [0.0, 0.0, 0.001]])


def write_ply_binary(
    path: Path, points: np.ndarray, *, before: str = "", extra: bytes = b""
) -> Path:
    """A binary little-endian PLY with float x, y, z, a uchar colour and a double intensity."""
    header = (
        "ply\nformat binary_little_endian 1.0\ncomment made by a test\n"
        + before
        + f"element vertex {len(points)}\nproperty float x\nproperty float y\nproperty float z\n"
        "property uchar red\nproperty double intensity\n"
        "element face 1\nproperty list uchar int vertex_indices\nend_header\n"
    )
    table = np.zeros(
        len(points), dtype=[("x", "<f4"), ("y", "<f4"), ("z", "<f4"), ("r", "u1"), ("i", "<f8")]
    )
    table["x"], table["y"], table["z"] = points.T
    table["r"], table["i"] = 200, 7.5
    face = np.array([3], "u1").tobytes() + np.array([0, 1, 2], "<i4").tobytes()
    path.write_bytes(header.encode() + extra + table.tobytes() + face)
    return path


def write_ply_ascii(
    path: Path, rows: list[str], count: int | None = None, header: str = ""
) -> Path:
    n = len(rows) if count is None else count
    text = (
        "ply\nformat ascii 1.0\n" + header + f"element vertex {n}\n"
        "property double x\nproperty double y\nproperty double z\nproperty uchar red\n"
        "end_header\n" + "\n".join(rows) + "\n"
    )
    path.write_text(text)
    return path


def ascii_rows(points: np.ndarray) -> list[str]:
    return [f"{float(x)!r} {float(y)!r} {float(z)!r} 10" for x, y, z in points]


def test_binary_ply_reads_vertices_and_skips_other_properties(tmp_path: Path) -> None:
    got = read_cloud(write_ply_binary(tmp_path / "c.ply", POINTS))
    assert got.dtype == np.float64 and got.shape == (3, 3)
    assert_allclose(got, POINTS.astype(np.float32), rtol=0, atol=0)


def test_binary_ply_skips_a_fixed_size_element_before_the_vertices(tmp_path: Path) -> None:
    before = "element camera 1\nproperty float view_px\nproperty float view_py\n"
    extra = np.array([1.0, 2.0], "<f4").tobytes()
    got = read_ply(write_ply_binary(tmp_path / "c.ply", POINTS, before=before, extra=extra))
    assert_allclose(got, POINTS.astype(np.float32), rtol=0, atol=0)


def test_ascii_ply_reads_vertices_after_other_elements(tmp_path: Path) -> None:
    path = write_ply_ascii(
        tmp_path / "a.ply",
        ["9 9"] + ascii_rows(POINTS),
        count=3,
        header="element camera 1\nproperty float a\nproperty float b\n",
    )
    assert_allclose(read_cloud(path), POINTS, rtol=0, atol=0)


def test_xyz_reads_spaces_commas_comments_and_ignores_extra_columns(tmp_path: Path) -> None:
    path = tmp_path / "c.xyz"
    path.write_text("# x y z r g b\n\n0.1 -0.2 0.3 1 2 3\n1.5,2.25,-3.0\n  0 0 0.001\n")
    assert_allclose(read_cloud(path), POINTS, rtol=0, atol=0)


def test_npy_reads_float_and_integer_arrays(tmp_path: Path) -> None:
    np.save(tmp_path / "f.npy", POINTS.astype(np.float32))
    np.save(tmp_path / "i.npy", np.arange(6).reshape(2, 3))
    assert_allclose(read_cloud(tmp_path / "f.npy"), POINTS.astype(np.float32), rtol=0, atol=0)
    assert read_npy(tmp_path / "i.npy").dtype == np.float64


@pytest.mark.parametrize("suffix", [".ply", ".xyz", ".npy"])
def test_non_finite_rows_are_dropped_with_their_count(tmp_path: Path, suffix: str) -> None:
    pts = np.vstack([POINTS, [[np.nan, 0, 0], [0, np.inf, 0]]])
    path = tmp_path / f"c{suffix}"
    if suffix == ".ply":
        write_ply_ascii(path, [f"{x} {y} {z} 1" for x, y, z in pts])
    elif suffix == ".xyz":
        path.write_text("\n".join(f"{x} {y} {z}" for x, y, z in pts))
    else:
        np.save(path, pts)
    with pytest.warns(DroppedPointsWarning, match=r"dropped 2 of 5 points with NaN or inf"):
        got = read_cloud(path)
    assert_allclose(got, POINTS, rtol=0, atol=0)


def test_a_clean_cloud_gives_no_warning(tmp_path: Path) -> None:
    np.save(tmp_path / "c.npy", POINTS)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        read_cloud(tmp_path / "c.npy")


def test_errors_are_grasplens_errors_and_value_errors() -> None:
    assert issubclass(PerceptionError, GraspLensError)
    assert issubclass(PerceptionError, ValueError)


def test_all_non_finite_is_an_error_and_no_warning(tmp_path: Path) -> None:
    """One error line: no warning that all the points were dropped before it."""
    np.save(tmp_path / "c.npy", np.full((2, 3), np.nan))
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        with pytest.raises(PerceptionError, match=r"c\.npy' has no points with finite .*all 2"):
            read_cloud(tmp_path / "c.npy")


def test_unknown_suffix_and_missing_file(tmp_path: Path) -> None:
    with pytest.raises(PerceptionError, match=r"suffix '\.pcd'; expected one of"):
        read_cloud(tmp_path / "c.pcd")
    with pytest.raises(PerceptionError, match=r"missing\.ply' does not exist"):
        read_cloud(tmp_path / "missing.ply")


@pytest.mark.parametrize("reader", [read_ply, read_xyz, read_npy])
def test_unreadable_file_names_it(tmp_path: Path, reader) -> None:  # noqa: ANN001
    with pytest.raises(PerceptionError, match=r"gone\.x' cannot be read"):
        reader(tmp_path / "gone.x")


PLY_HEADER_ERRORS = [
    (b"PK\x03\x04 zip archive", r"starts with b'PK.*; expected a PLY file starting with 'ply'"),
    (b"ply\nformat ascii 1.0\nelement vertex 1\n", r"no 'end_header' line"),
    (b"ply\nformat binary_big_endian 1.0\nend_header\n", r"format 'binary_big_endian'; expected"),
    (b"ply\nformat ascii 1.0\nelement vertex many\nend_header\n", r"element count 'many'"),
    (b"ply\nformat ascii 1.0\nelement vertex 1\nproperty x\nend_header\n", r"not a PLY property"),
    (
        b"ply\nformat ascii 1.0\nelement vertex 1\nproperty\nend_header\n",
        r"'property' is not a PLY",
    ),
    (b"ply\nformat ascii 1.0\nelement vertex 1\nproperty quad x\nend_header\n", r"type 'quad'"),
    (b"ply\nformat ascii 1.0\nelemnt vertex 1\nend_header\n", r"line 3: 'elemnt vertex 1' is not"),
    (b"ply\nelement vertex 0\nend_header\n", r"no 'format' line"),
    (b"ply\nformat ascii 1.0\nelement face 0\nend_header\n", r"elements \['face'\]; expected a"),
    (
        b"ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\n"
        b"end_header\n",
        r"vertex properties are \['x', 'y'\]; expected x, y and z",
    ),
    (
        b"ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\n"
        b"property float z\nproperty list uchar int n\nend_header\n",
        r"list property in its vertex element",
    ),
]


@pytest.mark.parametrize(("content", "message"), PLY_HEADER_ERRORS)
def test_ply_header_errors(tmp_path: Path, content: bytes, message: str) -> None:
    path = tmp_path / "bad.ply"
    path.write_bytes(content)
    with pytest.raises(PerceptionError, match=r"bad\.ply"):
        read_ply(path)
    with pytest.raises(PerceptionError, match=message):
        read_ply(path)


def test_ascii_ply_truncated_short_line_and_non_number(tmp_path: Path) -> None:
    with pytest.raises(PerceptionError, match=r"ends after 3 of 5 vertex lines"):
        read_ply(write_ply_ascii(tmp_path / "a.ply", ascii_rows(POINTS), count=5))
    with pytest.raises(
        PerceptionError, match=r"vertex 1 is '1 2'; expected 4 values \(x y z red\)"
    ):
        read_ply(write_ply_ascii(tmp_path / "b.ply", ["1 2 3 4", "1 2"]))
    with pytest.raises(PerceptionError, match=r"vertex 0 is '1 two 3 4'; expected numbers"):
        read_ply(write_ply_ascii(tmp_path / "c.ply", ["1 two 3 4"]))


def test_binary_ply_truncated_and_list_element_first(tmp_path: Path) -> None:
    path = write_ply_binary(tmp_path / "t.ply", POINTS)
    path.write_bytes(path.read_bytes()[:-23])  # the face (13 bytes) and half a vertex (21)
    with pytest.raises(PerceptionError, match=r"holds 2 of 3 vertices; expected 3 \(21 bytes"):
        read_ply(path)
    before = "element face 1\nproperty list uchar int vertex_indices\n"
    with pytest.raises(PerceptionError, match=r"element 'face' with a list property before"):
        read_ply(write_ply_binary(tmp_path / "l.ply", POINTS, before=before))


def test_xyz_errors(tmp_path: Path) -> None:
    path = tmp_path / "c.xyz"
    path.write_text("1 2 3\n4 5\n")
    with pytest.raises(PerceptionError, match=r"c\.xyz' line 2 is '4 5'; expected 'x y z'"):
        read_xyz(path)
    path.write_text("1 2 3\n4 five 6\n")
    with pytest.raises(PerceptionError, match=r"line 2 is '4 five 6'; expected 'x y z' numbers"):
        read_xyz(path)
    path.write_text("# only a comment\n\n")
    with pytest.raises(PerceptionError, match=r"c\.xyz' has no points"):
        read_xyz(path)


def test_npy_errors(tmp_path: Path) -> None:
    np.save(tmp_path / "obj.npy", np.array([{"a": 1}], dtype=object), allow_pickle=True)
    with pytest.raises(PerceptionError, match=r"obj\.npy' is not a plain numeric \.npy array"):
        read_npy(tmp_path / "obj.npy")
    np.save(tmp_path / "shape.npy", np.zeros((4, 2)))
    with pytest.raises(PerceptionError, match=r"holds shape \(4, 2\); expected \(n, 3\)"):
        read_npy(tmp_path / "shape.npy")
    np.save(tmp_path / "str.npy", np.array([["a", "b", "c"]]))
    with pytest.raises(PerceptionError, match=r"holds dtype <U1; expected float or integer"):
        read_npy(tmp_path / "str.npy")
    np.save(tmp_path / "empty.npy", np.zeros((0, 3)))
    with pytest.raises(PerceptionError, match=r"empty\.npy' has no points"):
        read_npy(tmp_path / "empty.npy")


def test_as_points_errors() -> None:
    assert as_points([[1, 2, 3]]).dtype == np.float64
    with pytest.raises(PerceptionError, match=r"cloud cannot be read as numbers"):
        as_points([["a", "b", "c"]], "cloud")
    with pytest.raises(PerceptionError, match=r"cloud has shape \(3,\); expected \(n, 3\)"):
        as_points([1, 2, 3], "cloud")
    with pytest.raises(PerceptionError, match=r"has 2 points; expected at least 3"):
        as_points(np.zeros((2, 3)), min_points=3)
    with pytest.raises(PerceptionError, match=r"1 rows with NaN or inf \(first: row 1"):
        as_points([[0, 0, 0], [0, np.nan, 0]])


def test_reads_the_binary_ply_trimesh_writes(tmp_path: Path) -> None:
    trimesh = pytest.importorskip("trimesh")
    pts = np.random.default_rng(0).uniform(-1, 1, size=(50, 3))
    path = tmp_path / "t.ply"
    path.write_bytes(trimesh.PointCloud(pts).export(file_type="ply"))
    assert path.read_bytes().startswith(b"ply\nformat binary_little_endian")
    assert_allclose(read_cloud(path), pts, rtol=0, atol=1e-6)


def test_npy_files_that_are_not_one_array_name_the_file(tmp_path: Path) -> None:
    # before: EOFError, zipfile.BadZipFile and "holds shape NpzFile" leaked out
    (tmp_path / "empty.npy").write_bytes(b"")
    with pytest.raises(PerceptionError, match=r"empty\.npy' is not a plain numeric \.npy"):
        read_npy(tmp_path / "empty.npy")
    (tmp_path / "zip.npy").write_bytes(b"PK\x03\x04 not really a zip")
    with pytest.raises(PerceptionError, match=r"zip\.npy' is not a plain numeric \.npy"):
        read_npy(tmp_path / "zip.npy")
    with open(tmp_path / "arch.npy", "wb") as file:
        np.savez(file, points=POINTS)
    with pytest.raises(PerceptionError, match=r"arch\.npy' is an \.npz archive; expected one"):
        read_npy(tmp_path / "arch.npy")
