"""The paper's four manipulators (and any robot registered beside them): MJCF models and
analytic / MuJoCo kinematics.

>>> from jacobian_ik.models import load, ROBOTS
>>> robot = load("puma")                      # analytic eq 20
>>> robot.fk(robot.home).shape, robot.jacobian(robot.home).shape
((3,), (3, 5))
"""

from __future__ import annotations

import os
from collections.abc import Sequence

from .checks import MAX_ABS, real_array
from .errors import InvalidInputError, JacobianIKError
from .registry import DEFAULT_ROBOT, ROBOTS, on_register, register, spec, unregister
from .robot import Robot
from .robot_spec import ReachDefaults, RobotSpec, SelectDefaults, TaskRow

__all__ = [
    "BACKENDS",
    "DEFAULT_ROBOT",
    "MAX_ABS",
    "ROBOTS",
    "InvalidInputError",
    "JacobianIKError",
    "ReachDefaults",
    "Robot",
    "RobotSpec",
    "SelectDefaults",
    "TaskRow",
    "load",
    "on_register",
    "real_array",
    "register",
    "spec",
    "unregister",
]

#: Kinematics backends accepted by :func:`load`.
BACKENDS = ("analytic", "mujoco")


def load(
    name: str | os.PathLike[str],
    backend: str | None = None,
    *,
    task: str | None = None,
    site: str | None = None,
    joints: Sequence[str] | None = None,
) -> Robot:
    """Load a registered robot, or any serial arm from an MJCF file.

    Args:
        name: A name of :data:`ROBOTS` (``"planar3"``, ``"planar4"``, ``"scara"``, ``"puma"``
            and any robot added with :func:`register`), or the path of an MJCF file
            (:func:`jacobian_ik.models.mjcf.load_mjcf`: MuJoCo kinematics of a site).
        backend: ``"analytic"`` (closed-form eqs 18-20, vectorised; the default for a
            registered robot) or ``"mujoco"`` (the MJCF evaluated with ``mj_jacSite``; the only
            backend of a file).
        task: A task variant of the robot's spec (the SCARA: ``"xzphi"``, the default, eq 19;
            ``"xyphi"``, eq 23's coordinates); for a file ``"position"``; None for the default.
        site: A file's end-effector site (None: its only site).
        joints: A file's moving joints (None: every joint on the chain to the site).

    Returns:
        A :class:`Robot` with ``fk``, ``jacobian`` and ``fk_jacobian``.

    Raises:
        InvalidInputError: unknown robot, backend or task, a robot without analytic
            kinematics asked for ``backend="analytic"``, ``site``/``joints`` for a registered
            robot, or a file :func:`~jacobian_ik.models.mjcf.load_mjcf` refuses.
    """
    if backend is not None and backend not in BACKENDS:
        raise InvalidInputError(f"unknown backend {backend!r}; known: {', '.join(BACKENDS)}")
    if not (isinstance(name, str) and name in ROBOTS) and _is_path(name):
        if backend == "analytic":
            raise InvalidInputError("an MJCF file has MuJoCo kinematics only: backend='mujoco'")
        from .mjcf import load_mjcf

        return load_mjcf(name, site=site, task=task, joints=joints)
    if site is not None or joints is not None:
        raise InvalidInputError("`site` and `joints` apply to an MJCF file, not a registered robot")
    robot = spec(str(name)).with_task(task)
    if backend in (None, "analytic"):
        if robot.analytic is None:
            raise InvalidInputError(f"{name!r} has no analytic kinematics; use backend='mujoco'")
        return robot.analytic(robot)
    from .mujoco_backend import MujocoRobot

    return MujocoRobot(robot)


def _is_path(name: object) -> bool:
    """A path rather than a robot name: a PathLike, or a string naming an XML file or holding
    a path separator."""
    if isinstance(name, os.PathLike):
        return True
    return isinstance(name, str) and (name.endswith(".xml") or os.sep in name or "/" in name)
