"""The paper's four manipulators: MJCF models and analytic / MuJoCo kinematics.

>>> from jacobian_ik.models import load, ROBOTS
>>> robot = load("puma")                      # analytic eq 20
>>> robot.fk(robot.home).shape, robot.jacobian(robot.home).shape
((3,), (3, 5))
"""

from __future__ import annotations

from collections.abc import Callable

from .errors import InvalidInputError, JacobianIKError
from .planar3 import SPEC as _PLANAR3
from .planar3 import Planar3
from .planar4 import SPEC as _PLANAR4
from .planar4 import Planar4
from .puma import SPEC as _PUMA
from .puma import Puma
from .robot import Robot, RobotSpec, TaskRow
from .scara import SPEC as _SCARA
from .scara import Scara, scara_spec

__all__ = [
    "BACKENDS",
    "ROBOTS",
    "InvalidInputError",
    "JacobianIKError",
    "Robot",
    "RobotSpec",
    "TaskRow",
    "load",
    "spec",
]

#: Registry of the robots by name, in the paper's order.
ROBOTS: dict[str, RobotSpec] = {s.name: s for s in (_PLANAR3, _PLANAR4, _SCARA, _PUMA)}

#: Kinematics backends accepted by :func:`load`.
BACKENDS = ("analytic", "mujoco")


def spec(name: str) -> RobotSpec:
    """The :class:`RobotSpec` of robot ``name``, or InvalidInputError listing the known names."""
    try:
        return ROBOTS[name]
    except (KeyError, TypeError):
        raise InvalidInputError(f"unknown robot {name!r}; known: {', '.join(ROBOTS)}") from None


def load(name: str, backend: str = "analytic", *, task: str | None = None) -> Robot:
    """Load a robot.

    Args:
        name: One of :data:`ROBOTS` (``"planar3"``, ``"planar4"``, ``"scara"``, ``"puma"``).
        backend: ``"analytic"`` (closed-form eqs 18-20, vectorised) or ``"mujoco"`` (the MJCF
            evaluated with ``mj_jacSite``).
        task: SCARA only: ``"xzphi"`` (default, eq 19) or ``"xyphi"`` (eq 23's coordinates).

    Returns:
        A :class:`Robot` with ``fk``, ``jacobian`` and ``fk_jacobian``.

    Raises:
        InvalidInputError: unknown robot, backend or task.
    """
    base = spec(name)
    if backend not in BACKENDS:
        raise InvalidInputError(f"unknown backend {backend!r}; known: {', '.join(BACKENDS)}")
    if task is not None and name != "scara":
        raise InvalidInputError(f"`task` is a SCARA option; {name!r} has one task ({base.task})")
    if backend == "analytic":
        if name == "scara":
            return Scara(task or "xzphi")
        analytic: dict[str, Callable[[], Robot]] = {
            "planar3": Planar3,
            "planar4": Planar4,
            "puma": Puma,
        }
        return analytic[name]()
    from .mujoco_backend import MujocoRobot

    return MujocoRobot(scara_spec(task or "xzphi") if name == "scara" else base)
