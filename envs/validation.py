"""Validators of the envs' arguments, actions and reset options.

Each takes the values it checks (never an env) and raises :class:`InvalidInputError` at once,
naming the parameter and what was expected.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from typing import Any, cast

import numpy as np
from numpy.typing import ArrayLike

from ..models import InvalidInputError, Robot
from ..solvers import ALPHAS, METHODS
from .sampling import wrap_task

__all__ = [
    "check_action",
    "check_alpha",
    "check_choice",
    "check_distance",
    "check_goal",
    "check_index",
    "check_methods",
    "check_nonnegative",
    "check_positive",
    "check_q0",
    "check_task_options",
]


def check_choice(name: str, value: object, choices: tuple[str, ...]) -> str:
    """``value`` if it is one of ``choices``, else InvalidInputError listing them."""
    if value not in choices:
        raise InvalidInputError(f"unknown {name} {value!r}; known: {', '.join(choices)}")
    return str(value)


def check_positive(name: str, value: float) -> float:
    """``value`` as a float if finite and positive, else InvalidInputError."""
    try:
        out = float(value)
    except (TypeError, ValueError):
        raise InvalidInputError(f"`{name}` must be a positive number, got {value!r}") from None
    if not np.isfinite(out) or out <= 0:
        raise InvalidInputError(f"`{name}` must be a positive number, got {value!r}")
    return out


def check_nonnegative(name: str, value: float) -> float:
    """``value`` as a float if finite and ``>= 0``, else InvalidInputError."""
    out = float(value)
    if not np.isfinite(out) or out < 0:
        raise InvalidInputError(f"`{name}` must be >= 0, got {value!r}")
    return out


def check_alpha(alpha: str | float) -> str | float:
    """An alpha of approx1/approx2: a name of :data:`jacobian_ik.solvers.ALPHAS` or a number > 0."""
    if isinstance(alpha, str):
        return check_choice("alpha", alpha, ALPHAS)
    return check_positive("alpha", alpha)


def check_methods(methods: str | Sequence[str]) -> tuple[str, ...]:
    """An action set: distinct names of :data:`jacobian_ik.solvers.METHODS` (one name allowed)."""
    out = tuple(methods) if not isinstance(methods, str) else (methods,)
    if not out or len(set(out)) != len(out):
        raise InvalidInputError(f"`methods` must be distinct method names, got {out!r}")
    for name in out:
        check_choice("method", name, tuple(METHODS))
    return out


def check_action(action: ArrayLike, shape: tuple[int, ...]) -> np.ndarray:
    """``action`` as float64 of exactly ``shape``, clipped to [-1, 1]; ValueError if malformed."""
    try:
        arr = np.asarray(action, dtype=float)
    except (TypeError, ValueError):
        raise InvalidInputError(
            f"`action` must be numeric of shape {shape}, got {action!r}"
        ) from None
    if arr.shape != shape:
        raise InvalidInputError(f"`action` must have shape {shape}, got {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise InvalidInputError(f"`action` must be finite, got {arr!r}")
    return np.clip(arr, -1.0, 1.0)


def check_index(action: Any, k: int) -> int:
    """A discrete ``action`` as an int in ``[0, k)``, else InvalidInputError."""
    try:
        a = int(np.asarray(action).reshape(()))
    except (TypeError, ValueError):
        raise InvalidInputError(f"`action` must be an integer, got {action!r}") from None
    if not 0 <= a < k:
        raise InvalidInputError(f"`action` must be in [0, {k}), got {action!r}")
    return a


def check_distance(value: ArrayLike) -> tuple[float, float]:
    """A goal distance range ``(low, high)`` with ``0 <= low < high``."""
    try:
        low, high = (float(v) for v in cast("Iterable[Any]", value))
    except (TypeError, ValueError):
        raise InvalidInputError(f"`goal_distance` must be (low, high), got {value!r}") from None
    if not (np.isfinite(low) and np.isfinite(high) and 0 <= low < high):
        raise InvalidInputError(f"`goal_distance` must satisfy 0 <= low < high, got {value!r}")
    return low, high


def check_q0(robot: Robot, q0: ArrayLike) -> np.ndarray:
    """A start configuration ``(n,)`` within the joint limits of ``robot``."""
    q = robot.check_q(q0, "q0")
    if q.shape != (robot.n,) or not robot.within_limits(q, atol=1e-12):
        raise InvalidInputError(
            f"`q0` must have shape ({robot.n},) and lie within the joint limits of "
            f"{robot.name!r} (lower {np.round(robot.lower, 4).tolist()}, "
            f"upper {np.round(robot.upper, 4).tolist()}), got {q.tolist()}"
        )
    return q


def check_goal(robot: Robot, goal: ArrayLike, task_high: np.ndarray) -> np.ndarray:
    """A goal ``(m,)`` of ``robot``, angles wrapped, within the bounds ``+-task_high``."""
    x = robot.check_x(goal, "goal")
    if x.shape != (robot.m,):
        raise InvalidInputError(
            f"`goal` must have shape ({robot.m},) ({', '.join(robot.task_names)}) for "
            f"{robot.name!r}, got {x.shape}"
        )
    x = wrap_task(x, robot.angular_task)
    if np.any(np.abs(x) > task_high):
        raise InvalidInputError(
            f"`goal` must lie within the observation bounds +-{task_high.tolist()}"
        )
    return x


def check_task_options(
    robot: Robot, task_high: np.ndarray, options: dict[str, Any] | None
) -> tuple[np.ndarray | None, np.ndarray | None]:
    """Validated ``q0 (n,)`` and ``goal (m,)`` from reset options (None where absent).

    Args:
        robot: The env's robot.
        task_high: Bound on ``|goal_i|`` ``(m,)`` (:func:`jacobian_ik.envs.layout.task_bounds`).
        options: The ``options`` of ``reset``; ``q0`` and ``goal`` are read, others ignored.
    """
    options = options or {}
    q0 = options.get("q0")
    goal = options.get("goal")
    return (
        None if q0 is None else check_q0(robot, q0),
        None if goal is None else check_goal(robot, goal, task_high),
    )
