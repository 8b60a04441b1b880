"""The paper's four manipulators (and any robot registered beside them): MJCF models and
analytic / MuJoCo kinematics.

>>> from jacobian_ik.models import load, ROBOTS
>>> robot = load("puma")                      # analytic eq 20
>>> robot.fk(robot.home).shape, robot.jacobian(robot.home).shape
((3,), (3, 5))
"""

from __future__ import annotations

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


def load(name: str, backend: str = "analytic", *, task: str | None = None) -> Robot:
    """Load a registered robot.

    Args:
        name: A name of :data:`ROBOTS` (``"planar3"``, ``"planar4"``, ``"scara"``, ``"puma"``
            and any robot added with :func:`register`).
        backend: ``"analytic"`` (closed-form eqs 18-20, vectorised) or ``"mujoco"`` (the MJCF
            evaluated with ``mj_jacSite``).
        task: A task variant of the robot's spec (the SCARA: ``"xzphi"``, the default, eq 19;
            ``"xyphi"``, eq 23's coordinates); None for the default.

    Returns:
        A :class:`Robot` with ``fk``, ``jacobian`` and ``fk_jacobian``.

    Raises:
        InvalidInputError: unknown robot, backend or task, or a robot without analytic
            kinematics asked for ``backend="analytic"``.
    """
    robot = spec(name)
    if backend not in BACKENDS:
        raise InvalidInputError(f"unknown backend {backend!r}; known: {', '.join(BACKENDS)}")
    robot = robot.with_task(task)
    if backend == "analytic":
        if robot.analytic is None:
            raise InvalidInputError(f"{name!r} has no analytic kinematics; use backend='mujoco'")
        return robot.analytic(robot)
    from .mujoco_backend import MujocoRobot

    return MujocoRobot(robot)
