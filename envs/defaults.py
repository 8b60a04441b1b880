"""Per-robot defaults of the environments: the one place where numbers are keyed by robot name.

Every other module of :mod:`jacobian_ik.envs` gets its defaults from here (through
:func:`reach_defaults` and :func:`select_defaults`), never by a robot-name literal, so moving these
numbers into each robot's spec touches this module only.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..models import ROBOTS, InvalidInputError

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

#: The robot of the env constructors when none is given.
DEFAULT_ROBOT = "puma"

#: The selector's default action set: action 0 is the transpose, action 1 mLM.
DEFAULT_METHODS: tuple[str, ...] = ("transpose", "mlm")


@dataclass(frozen=True)
class ReachDefaults:
    """Per-robot defaults of a reach task.

    Attributes:
        step_size: Joint step bound per env step [rad or m]; ``dq = step_size * action``.
        tolerance: Success when the task distance ``|e|`` is at most this [task units].
        goal_distance: Random goals lie at a task distance in ``[low, high]`` from the start.
        goal_spread: Random goal configurations lie within this of the start, per joint [rad, m].
        max_episode_steps: Episode limit (TimeLimit truncation).
        workspace: Bound on ``|x_i|`` of the positional task coordinates [m] (observation bounds).
    """

    step_size: float
    tolerance: float
    goal_distance: tuple[float, float]
    goal_spread: float
    max_episode_steps: int
    workspace: float


@dataclass(frozen=True)
class SelectDefaults:
    """Per-robot defaults of the selector env (task sampling is that of the reach env).

    Attributes:
        step: Bound ``h`` on the predicted task motion ``|xi u|`` per iteration [task units].
        tolerance: Success when ``|e| <= tolerance`` [task units].
        max_episode_steps: Iteration budget (TimeLimit truncation).
    """

    step: float
    tolerance: float
    max_episode_steps: int


#: Reach defaults by robot name (measured with ``jacobian-ik evaluate``: pinv reaches >= 99 %).
DEFAULTS: dict[str, ReachDefaults] = {
    "planar3": ReachDefaults(0.05, 1e-2, (0.5, 4.0), np.pi, 200, 6.5),
    "planar4": ReachDefaults(0.05, 1e-2, (0.5, 4.0), np.pi, 200, 9.5),
    "scara": ReachDefaults(0.05, 2e-3, (0.1, 1.0), np.pi, 200, 2.0),
    # uniform PUMA goals often need another arm branch than the start's: with the joint limits
    # a local method then ends at a limit (pinv 88 %); goals within 0.5 rad per joint: 99.5 %
    "puma": ReachDefaults(0.05, 2e-3, (0.05, 0.5), 0.5, 200, 1.2),
}

#: Selector defaults by robot name: goals 0.5-4 m away for the planar arms (reach 6 and 9 m) get
#: h = 0.2 m; the SCARA (goals 0.1-1 away) and the PUMA (0.05-0.5 m) get h = 0.05; tolerances as
#: the reach envs.
SELECT_DEFAULTS: dict[str, SelectDefaults] = {
    "planar3": SelectDefaults(0.2, 1e-2, 200),
    "planar4": SelectDefaults(0.2, 1e-2, 200),
    "scara": SelectDefaults(0.05, 2e-3, 200),
    "puma": SelectDefaults(0.05, 2e-3, 300),
}


def _check_robot(robot: object) -> str:
    if robot not in DEFAULTS:
        raise InvalidInputError(f"unknown robot {robot!r}; known: {', '.join(ROBOTS)}")
    return str(robot)


def reach_defaults(robot: str) -> ReachDefaults:
    """Reach defaults of ``robot``, or InvalidInputError listing the known robots."""
    return DEFAULTS[_check_robot(robot)]


def select_defaults(robot: str) -> SelectDefaults:
    """Selector defaults of ``robot``, or InvalidInputError listing the known robots."""
    return SELECT_DEFAULTS[_check_robot(robot)]
