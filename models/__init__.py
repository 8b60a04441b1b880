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

from .arm_files import example_arms
from .checks import MAX_ABS, real_array
from .errors import InvalidInputError, JacobianIKError
from .registry import DEFAULT_ROBOT, ROBOTS, on_register, register, spec, unregister
from .robot import Robot
from .robot_spec import ReachDefaults, RobotSpec, SelectDefaults, TaskRow

__all__ = [
    "BACKENDS",
    "DEFAULT_ROBOT",
    "FILE_BACKENDS",
    "MAX_ABS",
    "ROBOTS",
    "InvalidInputError",
    "JacobianIKError",
    "ReachDefaults",
    "Robot",
    "RobotSpec",
    "SelectDefaults",
    "TaskRow",
    "example_arms",
    "load",
    "on_register",
    "real_array",
    "register",
    "spec",
    "unregister",
]

#: Kinematics backends of a registered robot: its closed forms (the default) and MuJoCo.
BACKENDS = ("analytic", "mujoco")

#: The backends of an arm from a model file: the compiled chain (its default) and MuJoCo.
FILE_BACKENDS = ("chain", "mujoco")


def load(
    name: str | os.PathLike[str],
    backend: str | None = None,
    *,
    task: str | None = None,
    site: str | None = None,
    joints: Sequence[str] | None = None,
    body: str | None = None,
    offset: Sequence[float] | None = None,
) -> Robot:
    """Load a registered robot, or any serial arm from an MJCF or URDF file.

    Args:
        name: A name of :data:`ROBOTS` (``"planar3"``, ``"planar4"``, ``"scara"``, ``"puma"``
            and any robot added with :func:`register`), or the path of an MJCF file
            (:func:`jacobian_ik.models.mjcf.load_mjcf`: the chain from the world to a site) or
            of a URDF file (``.urdf``; :func:`jacobian_ik.models.urdf.load_urdf`: the chain from
            the root link to ``body``, plus ``offset``).
        backend: ``"analytic"`` (closed-form eqs 18-20, vectorised; the default for a
            registered robot), ``"chain"`` (a file's default: the serial chain read once from
            the compiled model, :class:`~jacobian_ik.models.chain.ChainRobot`, whose compiled
            kinematics the solver's and the envs' kernels run) or ``"mujoco"`` (the model
            evaluated with ``mj_jacSite``, one configuration at a time: the cross-check).
        task: A task variant of the robot's spec (the SCARA: ``"xzphi"``, the default, eq 19;
            ``"xyphi"``, eq 23's coordinates); for a file ``"position"`` (default) or ``"pose"``.
        site: An MJCF file's end-effector site (None: its only site).
        joints: A file's moving joints (None: every joint on the chain to the end effector).
        body: A URDF file's end-effector link (required for URDF; MJCF files name a site).
        offset: The end effector's position in ``body``'s frame [m] (URDF; default 0).

    Returns:
        A :class:`Robot` with ``fk``, ``jacobian`` and ``fk_jacobian``.

    Raises:
        InvalidInputError: unknown robot, backend or task, a robot without analytic
            kinematics asked for ``backend="analytic"``, ``site``/``joints``/``body``/``offset``
            where they do not apply, or a file the loaders refuse.
    """
    if backend is not None and backend not in (*BACKENDS, *FILE_BACKENDS):
        raise InvalidInputError(
            f"unknown backend {backend!r}; known: {', '.join(BACKENDS)} (a registered robot), "
            f"{', '.join(FILE_BACKENDS)} (a model file)"
        )
    if not (isinstance(name, str) and name in ROBOTS) and _is_path(name):
        if backend == "analytic":
            raise InvalidInputError(
                "a model file has no analytic kinematics: backend='chain' (its default, the "
                "compiled chain) or 'mujoco'"
            )
        if str(name).lower().endswith(".urdf"):
            if site is not None or body is None:
                raise InvalidInputError(
                    "a URDF file names its end effector by `body` (a link) and `offset`, not "
                    "`site`: load(path, body='tool0', offset=(0, 0, 0))"
                )
            from .urdf import load_urdf

            return load_urdf(
                name, body, (0.0, 0.0, 0.0) if offset is None else offset, task=task,
                joints=joints, backend=backend,
            )  # fmt: skip
        if body is not None or offset is not None:
            raise InvalidInputError(
                "`body` and `offset` apply to a URDF file; an MJCF file names a `site`"
            )
        from .mjcf import load_mjcf

        return load_mjcf(name, site=site, task=task, joints=joints, backend=backend)
    if site is not None or joints is not None or body is not None or offset is not None:
        raise InvalidInputError(
            "`site`, `joints`, `body` and `offset` apply to a model file, not a registered robot"
        )
    if backend == "chain":
        raise InvalidInputError(
            "backend='chain' is a model file's; a registered robot has 'analytic' or 'mujoco'"
        )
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
    return isinstance(name, str) and (
        name.lower().endswith((".xml", ".urdf")) or os.sep in name or "/" in name
    )
