"""The checks of a run's configuration as ``run.json`` stores it, before it becomes a RunConfig.

:func:`check_config_dict` refuses a stored configuration whose keys or value types are not
what :meth:`grasplens.runner.config.RunConfig.to_dict` writes, with a message naming the key,
so a damaged or hand-edited ``run.json`` is one ``ConfigError`` and not a ``TypeError`` deep in
a run. Not for the values' ranges: ``RunConfig`` checks those as it is made.
"""

from __future__ import annotations

import dataclasses
from typing import Any

from grasplens.errors import ConfigError
from grasplens.sim.scene import SimOptions

__all__ = ["check_config_dict"]


def _kind(value: Any) -> str:
    return "a list" if isinstance(value, list) else type(value).__name__


_NUMBER = (int, float)
# The type of every key a run.json configuration holds (a tuple: any of them; None: may be null).
_CONFIG_TYPES: dict[str, tuple] = {
    "objects": (list,),
    "contexts": (list,),
    "hypotheses": (int,),
    "seed": (int,),
    "gripper": (str,),
    "preshapes": (list,),
    "gripper_params": (dict,),
    "friction": _NUMBER,
    "table_friction": _NUMBER,
    "mass": (*_NUMBER, type(None)),
    "density": _NUMBER,
    "decomposition": (str,),
    "sim": (dict,),
    "neighbourhood": (dict, type(None)),
    "sampler": (str,),
}
_OPTIONAL_TYPES: dict[str, tuple] = {"max_faces": (int,), "hypotheses_from": (str,),
                                     "tcp_offset": (list,)}  # fmt: skip
_ITEM_TYPES = {"objects": str, "contexts": str, "preshapes": str}


def check_config_dict(d: Any) -> None:
    """Refuse a stored configuration whose keys or value types are not what to_dict writes."""
    if not isinstance(d, dict):
        raise ConfigError(f"run configuration is {_kind(d)}; expected an object of settings")
    for key, types in _CONFIG_TYPES.items():
        if key not in d:
            raise ConfigError(f"run configuration has no {key!r}; expected every RunConfig key")
        value = d[key]
        if isinstance(value, bool) or not isinstance(value, types):
            expected = " or ".join("null" if t is type(None) else t.__name__ for t in types)
            raise ConfigError(
                f"run configuration key {key!r} is {value!r} ({_kind(value)}); expected {expected}"
            )
        item = _ITEM_TYPES.get(key)
        if item is not None and not all(isinstance(v, item) for v in value):
            raise ConfigError(
                f"run configuration key {key!r} is {value!r}; expected a list of names"
            )
    known = {f.name for f in dataclasses.fields(SimOptions)}
    for key, value in d["sim"].items():
        if key not in known:
            raise ConfigError(
                f"run configuration key 'sim.{key}' is unknown; expected {', '.join(sorted(known))}"
            )
        if isinstance(value, bool) or not isinstance(value, _NUMBER):
            raise ConfigError(f"run configuration key 'sim.{key}' is {value!r}; expected a number")
    for key, types in _OPTIONAL_TYPES.items():  # keys to_dict writes only when not default
        if key in d and (isinstance(d[key], bool) or not isinstance(d[key], types)):
            raise ConfigError(
                f"run configuration key {key!r} is {d[key]!r}; expected {types[0].__name__}"
            )
    unknown = set(d) - set(_CONFIG_TYPES) - set(_OPTIONAL_TYPES)
    unknown -= {"sampler_version", "trial_version", "physics"}
    if unknown:
        raise ConfigError(
            f"run configuration has unknown keys {sorted(unknown)}; expected only RunConfig keys"
        )
