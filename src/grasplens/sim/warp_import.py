"""MuJoCo Warp and NVIDIA Warp, imported only when the warp backend is used (the optional extra
``grasplens[gpu]``), with the check that the installed mujoco and mujoco-warp go together.

Not for running trials: that is :mod:`grasplens.sim.warp_trials`.
"""

from __future__ import annotations

from typing import Any

from grasplens.errors import ConfigError

__all__ = ["check_pair", "import_warp", "warp_versions"]

_INSTALL = "pip install 'grasplens[gpu]' (MuJoCo Warp and NVIDIA Warp)"
# MuJoCo Warp reads MuJoCo's model structs field by field, so each mujoco-warp release series goes
# with the mujoco series of the same number (mujoco-warp 4.0 with mujoco 4.2 fails on a renamed
# field, nefm0dof). The pair grasplens[gpu] installs; a user with another pair is told this one.
_PAIR = "pip install 'mujoco>=4.0,<4.1' 'mujoco-warp>=4.0,<4.1'"


def import_warp() -> tuple[Any, Any]:
    """(warp, mujoco_warp), imported quietly; a ConfigError saying how to install them."""
    try:
        import warp as wp

        wp.config.quiet = True  # before anything initialises Warp: no banner on stdout
        wp.config.log_level = wp.LOG_WARNING  # nor a line per compiled or cached module
        import mujoco_warp as mjw
    except ImportError as exc:
        raise ConfigError(f"the warp backend needs MuJoCo Warp ({exc}); {_INSTALL}") from exc
    import mujoco

    check_pair(str(mujoco.__version__), str(mjw.__version__))
    return wp, mjw


def check_pair(mujoco_version: str, mujoco_warp_version: str) -> None:
    """A ConfigError unless mujoco and mujoco-warp are of one release series (``4.0.x`` with
    ``4.0.y``), saying which versions to install; checked before any model reaches Warp."""

    def series(version: str) -> tuple[str, ...]:
        return tuple(version.split(".")[:2])

    if series(mujoco_version) != series(mujoco_warp_version):
        raise ConfigError(
            f"the warp backend needs mujoco and mujoco-warp of one release series; installed are "
            f"mujoco {mujoco_version} and mujoco-warp {mujoco_warp_version}. Install the pair "
            f"grasplens[gpu] is tested with: {_PAIR}"
        )


def warp_versions() -> dict[str, str]:
    """The versions a database made with MuJoCo Warp records."""
    wp, mjw = import_warp()
    return {"mujoco_warp": str(mjw.__version__), "warp": str(wp.config.version)}
