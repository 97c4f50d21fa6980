"""The robot models: the registry (names, DH tables, limits), and Robots built from it with Pinocchio.

- ``registry``: every named arm, its DH table, speed and position limits, where its URDF is. Standard
  library only: the scenario models and ``urvel schema`` import this and nothing heavier.
- ``dh``: the Pinocchio chain of a DH-built arm.
- ``urdf_text``: the URDF of a DH-built arm, and a URDF rewritten with a run's limits.
- ``urdf_model``: Pinocchio's model of checked URDF text.
- ``load``: ``Robot``, ``load_robot`` (a registry name), ``load_urdf_robot`` (a URDF file).

``from urvel.robots import X`` works for every public name below; the submodule that holds X (and so
Pinocchio, for the models) is imported only when X is first used.
"""

from __future__ import annotations

from importlib import import_module
from typing import Any

_HOMES = {
    "registry": (
        "DH",
        "DH_ALPHA_RAD",
        "Entry",
        "JOINT_NAMES",
        "LINK_NAMES",
        "POSITION_LIMIT_RAD",
        "REGISTRY",
        "lookup",
        "package_share_dir",
        "position_limits_rad",
        "robot_names",
        "ur_description_dir",
    ),
    "dh": ("build_dh_model",),
    "urdf_text": ("dh_urdf", "urdf_with_limits"),
    "urdf_model": ("as_revolute", "captured_fd2", "model_from_urdf"),
    "load": ("Robot", "load_robot", "load_urdf_robot", "with_frames"),
}
_ERRORS = ("FrameNotFound", "UnknownRobot", "UrdfModelError")
_HOME_OF = {name: f"urvel.robots.{module}" for module, names in _HOMES.items() for name in names}
_HOME_OF.update(dict.fromkeys(_ERRORS, "urvel.errors"))

__all__ = sorted(_HOME_OF)


def __getattr__(name: str) -> Any:
    home = _HOME_OF.get(name)
    if home is None:
        raise AttributeError(f"module 'urvel.robots' has no attribute {name!r}")
    value = getattr(import_module(home), name)
    globals()[name] = value  # found once; later look-ups skip this function
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(__all__))
