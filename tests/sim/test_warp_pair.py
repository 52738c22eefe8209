"""The mujoco / mujoco-warp pair the warp backend checks before it starts (no Warp needed, but the
last test imports it when installed)."""

from __future__ import annotations

import pytest

from grasplens.errors import ConfigError
from grasplens.sim import warp_import


@pytest.mark.parametrize("mujoco_version, warp_version", [("4.0.1", "4.0.0"), ("4.2.0", "4.2.0")])
def test_a_matching_mujoco_and_mujoco_warp_pass(mujoco_version, warp_version):
    warp_import.check_pair(mujoco_version, warp_version)  # no error


@pytest.mark.parametrize("mujoco_version, warp_version", [("4.2.0", "4.0.1"), ("3.17.0", "4.0.0")])
def test_a_mismatched_mujoco_and_mujoco_warp_say_which_to_install(mujoco_version, warp_version):
    with pytest.raises(ConfigError) as info:
        warp_import.check_pair(mujoco_version, warp_version)
    message = str(info.value)
    assert f"mujoco {mujoco_version} and mujoco-warp {warp_version}" in message
    assert "pip install 'mujoco>=4.0,<4.1' 'mujoco-warp>=4.0,<4.1'" in message


def test_the_installed_pair_is_checked_when_warp_is_imported(monkeypatch):
    import mujoco

    pytest.importorskip("mujoco_warp", reason="needs 'pip install grasplens[gpu]'")

    monkeypatch.setattr(mujoco, "__version__", "4.2.0")
    with pytest.raises(ConfigError, match=r"installed are mujoco 4\.2\.0 and mujoco-warp"):
        warp_import.import_warp()
