"""The robot registry: every robot of the package, by name.

A robot is one folder (``models/<name>/``: MJCF, ``scene.xml``, kinematics and its
:class:`~jacobian_ik.models.robot_spec.RobotSpec`) and one line of :data:`BUILTIN`. Everything else
derives from here: :data:`ROBOTS`, :func:`~jacobian_ik.models.load`, the env ids
(``jacobian_ik/Reach-<Name>-v0``, ``jacobian_ik/MethodSelect-<Name>-v2``), the command line's
robot choices, the compiled kinematics and the tests' robot parameters.

A robot defined outside the package (any importable package holding an MJCF and a spec) joins
with :func:`register`; listeners added with :func:`on_register` (the envs register their ids)
hear of every robot, the built-in ones and later ones alike.

>>> from jacobian_ik.models import ROBOTS
>>> list(ROBOTS)
['planar3', 'planar4', 'scara', 'puma']
"""

from __future__ import annotations

import importlib
from collections.abc import Callable

from .errors import InvalidInputError
from .robot_spec import RobotSpec

__all__ = ["BUILTIN", "DEFAULT_ROBOT", "ROBOTS", "on_register", "register", "spec", "unregister"]

#: The built-in robots, in the paper's order: the one line to edit when a folder is added.
BUILTIN = ("planar3", "planar4", "scara", "puma")

#: The robot the envs and the command line use when none is named (the paper's spatial arm).
DEFAULT_ROBOT = "puma"

#: Registry of the robots by name, in registration order.
ROBOTS: dict[str, RobotSpec] = {}

_LISTENERS: list[Callable[[RobotSpec], None]] = []


def register(robot: RobotSpec, *, replace: bool = False) -> RobotSpec:
    """Add a robot to the registry (and tell every :func:`on_register` listener).

    Args:
        robot: The robot's spec; its ``name`` must be a lower-case identifier.
        replace: Allow replacing a robot of the same name.

    Returns:
        ``robot``.

    Raises:
        InvalidInputError: not a spec, a malformed name, or the name is taken.
    """
    if not isinstance(robot, RobotSpec):
        raise InvalidInputError(f"`robot` must be a RobotSpec, got {type(robot).__name__}")
    name = robot.name
    if not (name.isidentifier() and name.islower()):
        raise InvalidInputError(f"a robot name must be a lower-case identifier, got {name!r}")
    if name in ROBOTS and not replace:
        raise InvalidInputError(f"robot {name!r} is already registered (pass replace=True)")
    ROBOTS[name] = robot
    for listener in _LISTENERS:
        listener(robot)
    return robot


def unregister(name: str) -> RobotSpec:
    """Remove robot ``name`` from the registry (its env ids stay registered with Gymnasium)."""
    found = spec(name)
    del ROBOTS[name]
    return found


def on_register(listener: Callable[[RobotSpec], None]) -> None:
    """Call ``listener(spec)`` for every registered robot now and for each one added later."""
    _LISTENERS.append(listener)
    for robot in list(ROBOTS.values()):
        listener(robot)


def spec(name: str) -> RobotSpec:
    """The :class:`RobotSpec` of robot ``name``, or InvalidInputError listing the known names."""
    try:
        return ROBOTS[name]
    except (KeyError, TypeError):
        raise InvalidInputError(f"unknown robot {name!r}; known: {', '.join(ROBOTS)}") from None


for _name in BUILTIN:
    register(importlib.import_module(f"{__package__}.{_name}").SPEC)
