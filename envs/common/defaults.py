"""Per-robot defaults of the environments, read from the robot registry.

The numbers live in each robot's spec (``RobotSpec.reach``, ``RobotSpec.select``, typed once in
the robot's folder); every module of :mod:`jacobian_ik.envs` gets them from here (through
:func:`reach_defaults` and :func:`select_defaults`, or the read-only views :data:`DEFAULTS` and
:data:`SELECT_DEFAULTS`), never by a robot-name literal.
"""

from __future__ import annotations

import os
from collections.abc import Callable, Iterator, Mapping
from typing import Any, Generic, TypeVar

from ...models import DEFAULT_ROBOT, ROBOTS, InvalidInputError, Robot, RobotSpec, load
from ...models import ReachDefaults as ReachDefaults
from ...models import SelectDefaults as SelectDefaults

__all__ = [
    "DEFAULTS",
    "DEFAULT_METHODS",
    "DEFAULT_ROBOT",
    "SELECT_DEFAULTS",
    "ReachDefaults",
    "SelectDefaults",
    "any_robot",
    "reach_defaults",
    "robot_of",
    "select_defaults",
]

#: The selector's default action set: action 0 is the transpose, action 1 mLM.
DEFAULT_METHODS: tuple[str, ...] = ("transpose", "mlm")

T = TypeVar("T")


class _SpecView(Mapping[str, T], Generic[T]):
    """A read-only ``{robot name: field of its spec}`` view of the registry (robots without
    that field are absent), always current: a robot registered later appears in it."""

    def __init__(self, read: Callable[[RobotSpec], T | None]) -> None:
        self._read = read

    def __getitem__(self, name: str) -> T:
        value = self._read(ROBOTS[name]) if name in ROBOTS else None
        if value is None:
            raise KeyError(name)
        return value

    def __iter__(self) -> Iterator[str]:
        return (name for name, spec in ROBOTS.items() if self._read(spec) is not None)

    def __len__(self) -> int:
        return sum(1 for _ in self)


#: Reach defaults by robot name (``RobotSpec.reach``).
DEFAULTS: Mapping[str, ReachDefaults] = _SpecView(lambda spec: spec.reach)

#: Selector defaults by robot name (``RobotSpec.select``).
SELECT_DEFAULTS: Mapping[str, SelectDefaults] = _SpecView(lambda spec: spec.select)


def _lookup(view: Mapping[str, T], robot: object, what: str) -> T:
    if isinstance(robot, RobotSpec):  # an arm loaded from a file, or a task variant
        value = view._read(robot) if isinstance(view, _SpecView) else None
        if value is None:
            raise InvalidInputError(f"robot {robot.name!r} has no {what} defaults")
        return value
    try:
        return view[robot]  # type: ignore[index]
    except (KeyError, TypeError):
        raise InvalidInputError(
            f"unknown robot {robot!r} for the {what} env; known: {', '.join(view)}"
        ) from None


def reach_defaults(robot: str | RobotSpec) -> ReachDefaults:
    """Reach defaults of ``robot`` (a registered name or a spec), or InvalidInputError listing
    the known robots."""
    return _lookup(DEFAULTS, robot, "reach")


def select_defaults(robot: str | RobotSpec) -> SelectDefaults:
    """Selector defaults of ``robot`` (a registered name or a spec), or InvalidInputError
    listing the known robots."""
    return _lookup(SELECT_DEFAULTS, robot, "selector")


def any_robot(
    robot: str | os.PathLike[str], site: str | None, task: str | None, joints: Any
) -> tuple[str | RobotSpec, str | None]:
    """What ``Reach-v1`` and ``MethodSelect-v2`` build their env on, and the backend they
    default to: a registered name as it is (None: the env's default backend), its task variant
    as a spec, or the spec of an arm of an MJCF file (``jacobian_ik.models.load``; the compiled
    chain, ``"chain"``, whose kinematics the env kernels run)."""
    if isinstance(robot, str) and robot in ROBOTS and site is None and joints is None:
        return (robot, None) if task is None else (ROBOTS[robot].with_task(task), None)
    return load(robot, site=site, task=task, joints=joints).spec, "chain"


def robot_of(robot: str | RobotSpec, backend: str) -> Robot:
    """The kinematics of an env: ``load(name, backend)``, or for the spec of an arm loaded from
    a file (position or full-pose task) its compiled chain (``backend="chain"``) or MuJoCo's
    (``"mujoco"``, the cross-check)."""
    if not isinstance(robot, RobotSpec):
        return load(robot, backend=backend)
    if robot.package:  # a registered robot's spec (a task variant): its own backends
        return load(robot.name, backend=backend, task=robot.task_name or None)
    if backend == "chain":
        from ...models.chain import ChainRobot

        return ChainRobot(robot)
    if backend != "mujoco":
        raise InvalidInputError(
            f"a robot loaded from a model file needs backend='chain' (its default) or "
            f"'mujoco', got {backend!r}"
        )
    from ...models.mujoco_backend import MujocoRobot

    return MujocoRobot(robot)
