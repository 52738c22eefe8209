"""The limits on untrusted model files (grasplens.learn.limits): the scan of a JSON text and the
check of a zip archive's members hold for crafted inputs, in time and in memory."""

from __future__ import annotations

import struct
import zipfile
import zlib

import pytest

from grasplens.errors import LearnError
from grasplens.learn.limits import check_zip_members
from grasplens.learn.persistence import load_model


def _lying_zip(path, name, real, declared):
    """A zip archive whose one deflated member ``name`` declares ``len(declared)`` bytes (and
    their CRC) but holds ``real`` deflated."""
    deflater = zlib.compressobj(9, zlib.DEFLATED, -zlib.MAX_WBITS)
    data = deflater.compress(real) + deflater.flush()
    crc, size, raw = zlib.crc32(declared), len(declared), name.encode()
    local = struct.pack("<4s5H3I2H", b"PK\x03\x04", 20, 0, 8, 0, 0, crc, len(data), size,
                        len(raw), 0) + raw  # fmt: skip
    central = struct.pack("<4s6H3I5H2I", b"PK\x01\x02", 20, 20, 0, 8, 0, 0, crc, len(data),
                          size, len(raw), 0, 0, 0, 0, 0, 0) + raw  # fmt: skip
    end = struct.pack("<4s4H2IH", b"PK\x05\x06", 0, 0, 1, 1, len(central),
                      len(local) + len(data), 0)  # fmt: skip
    path.write_bytes(local + data + central + end)
    return path


def test_a_member_that_inflates_beyond_its_declared_size_is_refused_uninflated(tmp_path):
    # 64 MiB of {} deflated to 64 KiB, declared as 100 bytes (CRC of those 100): zipfile's
    # read would inflate all 64 MiB in one call before cutting it to 100 bytes.
    real = b"{}" * (32 * 1024**2)
    path = _lying_zip(tmp_path / "lies.skops", "schema.json", real, declared=real[:100])
    assert path.stat().st_size < 200_000
    with pytest.raises(LearnError) as err:
        load_model(path)
    message = str(err.value)
    assert f"model file '{path}'" in message and "member 'schema.json'" in message
    assert "declares 100 bytes uncompressed but inflates to more" in message


def test_a_member_whose_declared_size_is_true_passes(tmp_path):
    real = b"[" + b"1," * 10_000 + b"1]"
    path = _lying_zip(tmp_path / "honest.zip", "a.json", real, declared=real)
    with zipfile.ZipFile(path) as archive:
        check_zip_members(path, archive)
        assert archive.read("a.json") == real


def test_a_member_compressed_with_bzip2_is_refused(tmp_path):
    path = tmp_path / "bz.skops"
    with zipfile.ZipFile(path, "w", compression=zipfile.ZIP_BZIP2) as archive:
        archive.writestr("schema.json", b"{}" * 1000)
    with pytest.raises(LearnError, match=r"member 'schema\.json' is method 12; expected stored"):
        load_model(path)
