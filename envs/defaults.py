"""Per-robot defaults of the environments, read from the robot registry.

The numbers live in each robot's spec (``RobotSpec.reach``, ``RobotSpec.select``, typed once in
the robot's folder); every module of :mod:`jacobian_ik.envs` gets them from here (through
:func:`reach_defaults` and :func:`select_defaults`, or the read-only views :data:`DEFAULTS` and
:data:`SELECT_DEFAULTS`), never by a robot-name literal.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator, Mapping
from typing import Generic, TypeVar

from ..models import DEFAULT_ROBOT, ROBOTS, InvalidInputError, RobotSpec
from ..models import ReachDefaults as ReachDefaults
from ..models import SelectDefaults as SelectDefaults

__all__ = [
    "DEFAULTS",
    "DEFAULT_METHODS",
    "DEFAULT_ROBOT",
    "SELECT_DEFAULTS",
    "ReachDefaults",
    "SelectDefaults",
    "reach_defaults",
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
    try:
        return view[robot]  # type: ignore[index]
    except (KeyError, TypeError):
        raise InvalidInputError(
            f"unknown robot {robot!r} for the {what} env; known: {', '.join(view)}"
        ) from None


def reach_defaults(robot: str) -> ReachDefaults:
    """Reach defaults of ``robot``, or InvalidInputError listing the known robots."""
    return _lookup(DEFAULTS, robot, "reach")


def select_defaults(robot: str) -> SelectDefaults:
    """Selector defaults of ``robot``, or InvalidInputError listing the known robots."""
    return _lookup(SELECT_DEFAULTS, robot, "selector")
