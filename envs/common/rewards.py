"""The rewards of the envs: the reach distance reward and the selector's progress-minus-cost.

Each rule is written here once; the single env, the native vector env, ``compute_reward`` (HER)
and the selector's batched core all call these functions.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from ...models import Robot
from .sampling import task_distance

__all__ = [
    "COSTS",
    "REWARD_TYPES",
    "action_costs",
    "distance_reward",
    "goal_reward",
    "log_progress",
    "select_reward",
    "step_reward",
]

#: Reward types of the reach envs.
REWARD_TYPES = ("dense", "sparse", "log")

#: Per-step cost models of the selector's reward.
COSTS = ("iterations", "flops")


def distance_reward(dist: np.ndarray, tolerance: float, reward_type: str) -> np.ndarray:
    """Reward for task distances ``(...)``: dense ``-|e|``, sparse ``-1`` until within tolerance,
    log ``-log(max(|e|, tolerance) / tolerance)`` (0 within tolerance; every halving of the
    distance is worth the same, so the last millimetres count as much as the first decimetres:
    the shaping for IK-precision tolerances)."""
    if reward_type == "dense":
        return -dist
    if reward_type == "log":
        return -np.log(np.maximum(dist, tolerance) / tolerance)
    return -(dist > tolerance).astype(np.float64)


def step_reward(dist: float, tolerance: float, reward_type: str) -> float:
    """:func:`distance_reward` of one distance, as a Python float (the single env's step)."""
    if reward_type == "dense":
        return -dist
    if reward_type == "log":
        return -math.log(max(dist, tolerance) / tolerance)
    return -float(dist > tolerance)


def goal_reward(
    achieved_goal: ArrayLike,
    desired_goal: ArrayLike,
    robot: Robot,
    tolerance: float,
    reward_type: str,
) -> np.ndarray:
    """:func:`distance_reward` of (relabelled) goals ``(..., m)`` -> ``(...)`` (HER's rule)."""
    dist = task_distance(
        np.asarray(achieved_goal, dtype=float), np.asarray(desired_goal, dtype=float), robot
    )
    return distance_reward(dist, tolerance, reward_type)


def log_progress(prev: np.ndarray, dist: np.ndarray, tolerance: float) -> np.ndarray:
    """``log(|e_prev| / |e|)`` with both distances clamped at ``tolerance / 10``.

    A potential-based shaping term: its sum over a successful episode is nearly fixed, so it
    guides learning without changing which policy is best.
    """
    floor = 0.1 * tolerance
    return np.log(np.maximum(prev, floor) / np.maximum(dist, floor))


def action_costs(cost: str, ops: np.ndarray) -> np.ndarray:
    """Cost of each action ``(k,)``: 1 (``"iterations"``) or ``ops`` over the cheapest's."""
    if cost == "iterations":
        return np.ones(len(ops))
    return ops / float(ops.min())


def select_reward(progress: Any, cost: Any, cost_weight: float) -> Any:
    """The selector's reward: ``progress - cost_weight * cost`` (floats or arrays alike)."""
    return progress - cost_weight * cost
