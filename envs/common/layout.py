"""Layout helpers both env families use: which joints an observation encodes, the bounds of
the task coordinates and of the task error, float32 boxes."""

from __future__ import annotations

import numpy as np
from gymnasium import spaces

from ...models import InvalidInputError, Robot

__all__ = ["error_bounds", "float32_box", "joint_indices", "task_bounds"]


def joint_indices(robot: Robot) -> tuple[np.ndarray, np.ndarray]:
    """Indices of the revolute and of the limited joints: the joints an observation encodes.

    Raises:
        InvalidInputError: an unlimited prismatic joint (no bounded observation of it exists).
    """
    if np.any(~robot.revolute & ~robot.limited):
        raise InvalidInputError("unlimited prismatic joints have no bounded observation")
    return np.flatnonzero(robot.revolute), np.flatnonzero(robot.limited)


def task_bounds(robot: Robot, workspace: float) -> np.ndarray:
    """Bound on ``|x_i|`` per task coordinate ``(goal_dim,)``: pi on angular rows, else
    ``workspace`` (a pose: ``workspace`` on the position, 1 on the quaternion)."""
    if robot.pose:
        return np.concatenate([np.full(3, float(workspace)), np.ones(4)])
    return np.where(robot.angular_task, np.pi, workspace)


def error_bounds(robot: Robot, workspace: float) -> np.ndarray:
    """Bound on ``|e_i|`` per task-error row ``(m,)``: pi on angular rows (and a pose's
    rotation vector), else twice ``workspace``."""
    angular = robot.angular_task | np.array([row.kind == "rotvec" for row in robot.spec.task])
    return np.where(angular, np.pi, 2.0 * workspace)


def float32_box(low: np.ndarray, high: np.ndarray) -> spaces.Box:
    """A float32 Box with the given float64 bounds."""
    return spaces.Box(low.astype(np.float32), high.astype(np.float32), dtype=np.float32)
