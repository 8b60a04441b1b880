"""Shared pieces of the reach environments: defaults, task sampling, observation layout, reward.

Everything here is batch-first numpy, so the single environment (:mod:`.reach`) and the native
vector environment (:mod:`.vector`) run exactly the same arithmetic.

Angular task coordinates (the planar4's Theta, the SCARA's phi) are compared modulo 2 pi: the
task error ``goal - k(q)`` is wrapped into ``[-pi, pi)`` on those rows, and the task position
and goal are reported wrapped. The joint configuration itself is kept unwrapped.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable
from dataclasses import dataclass
from typing import Any, cast

import gymnasium as gym
import numpy as np
from gymnasium import spaces
from numpy.typing import ArrayLike

from ..models import ROBOTS, InvalidInputError, Robot

__all__ = [
    "DEFAULTS",
    "GOAL_MODES",
    "REWARD_TYPES",
    "ObsLayout",
    "ReachDefaults",
    "TrailRendering",
    "sample_goal",
    "task_distance",
    "task_error",
]

GOAL_MODES = ("random", "fixed")
REWARD_TYPES = ("dense", "sparse")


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


#: Defaults by robot name (measured with ``jacobian-ik evaluate``: pinv reaches >= 99 %).
DEFAULTS: dict[str, ReachDefaults] = {
    "planar3": ReachDefaults(0.05, 1e-2, (0.5, 4.0), np.pi, 200, 6.5),
    "planar4": ReachDefaults(0.05, 1e-2, (0.5, 4.0), np.pi, 200, 9.5),
    "scara": ReachDefaults(0.05, 2e-3, (0.1, 1.0), np.pi, 200, 2.0),
    # uniform PUMA goals often need another arm branch than the start's: with the joint limits
    # a local method then ends at a limit (pinv 88 %); goals within 0.5 rad per joint: 99.5 %
    "puma": ReachDefaults(0.05, 2e-3, (0.05, 0.5), 0.5, 200, 1.2),
}


def wrap_angle(a: np.ndarray) -> np.ndarray:
    """Angles wrapped into ``[-pi, pi)`` [rad]."""
    return np.remainder(a + np.pi, 2.0 * np.pi) - np.pi


def task_error(x: np.ndarray, goal: np.ndarray, angular: np.ndarray) -> np.ndarray:
    """``goal - x`` ``(..., m)`` with the angular rows wrapped into ``[-pi, pi)``."""
    e = goal - x
    return np.where(angular, wrap_angle(e), e)


def task_distance(x: np.ndarray, goal: np.ndarray, angular: np.ndarray) -> np.ndarray:
    """``|goal - x|`` ``(...)`` with the angular rows wrapped (one formula for every batch size)."""
    e = task_error(x, goal, angular)
    return np.sqrt(np.sum(e * e, axis=-1))


def wrap_task(x: np.ndarray, angular: np.ndarray) -> np.ndarray:
    """Task positions ``(..., m)`` with the angular rows wrapped into ``[-pi, pi)``."""
    return np.where(angular, wrap_angle(x), x)


def sample_goal(
    robot: Robot,
    rng: np.random.Generator,
    q0: np.ndarray,
    x0: np.ndarray,
    distance: tuple[float, float],
    spread: float,
    batch: int = 16,
    max_batches: int = 1000,
    fk: Callable[[np.ndarray], np.ndarray] | None = None,
) -> np.ndarray:
    """A reachable goal ``k(q_g)`` at a task distance in ``distance`` from ``x0 = k(q0)``.

    ``q_g`` is drawn uniformly from the box ``[q0 - spread, q0 + spread]`` intersected with the
    joint limits (``spread = pi`` makes the free joints uniform on the circle, so the goal is
    the image of a configuration uniform within the limits). Candidates are drawn ``batch`` at a
    time from ``rng``; the first whose task distance (angular rows wrapped) lies in
    ``[low, high]`` is returned, angles wrapped.

    ``fk`` replaces ``robot.fk`` (the compiled kinematics of the env's fast path).

    Raises:
        RuntimeError: no candidate in ``batch * max_batches`` draws (a range that is too narrow).
    """
    low, high = distance
    lo = np.where(robot.limited, np.maximum(robot.lower, q0 - spread), q0 - spread)
    hi = np.where(robot.limited, np.minimum(robot.upper, q0 + spread), q0 + spread)
    for _ in range(max_batches):
        qg = rng.uniform(lo, hi, size=(batch, robot.n))
        xg = robot.fk(qg) if fk is None else fk(qg)  # (batch, m)
        dist = task_distance(x0, xg, robot.angular_task)
        hit = np.flatnonzero((dist >= low) & (dist <= high))
        if hit.size:
            return wrap_task(xg[hit[0]], robot.angular_task)
    raise RuntimeError(f"no goal at a distance in {distance} found for {robot.name!r}")


class ObsLayout:
    """The observation vector of a reach env and how to read it back.

    Flat layout (``goal_conditioned=False``), ``n_r`` revolute joints, ``n_l`` limited joints:

    ==========================  =========  =================================
    slice                       size       content
    ==========================  =========  =================================
    ``cos``                     n_r        cos q of the revolute joints
    ``sin``                     n_r        sin q of the revolute joints
    ``raw``                     n_l        q of the limited joints [rad, m]
    ``x``                       m          task position k(q) (angles wrapped)
    ``goal``                    m          goal x_f (angles wrapped)
    ``error``                   m          x_f - k(q) (angles wrapped)
    ==========================  =========  =================================

    Goal-conditioned: ``observation`` is the first three blocks, ``achieved_goal`` is ``x``,
    ``desired_goal`` is ``goal``.
    """

    def __init__(self, robot: Robot, workspace: float) -> None:
        self.robot = robot
        self.rev = np.flatnonzero(robot.revolute)
        self.lim = np.flatnonzero(robot.limited)
        if np.any(~robot.revolute & ~robot.limited):
            raise InvalidInputError("unlimited prismatic joints have no bounded observation")
        self.n_joint = 2 * self.rev.size + self.lim.size
        m = robot.m
        ang = robot.angular_task
        self.task_high = np.where(ang, np.pi, workspace)
        joint_low = np.concatenate([-np.ones(2 * self.rev.size), robot.lower[self.lim]])
        joint_high = np.concatenate([np.ones(2 * self.rev.size), robot.upper[self.lim]])
        self.joint_space = spaces.Box(
            joint_low.astype(np.float32), joint_high.astype(np.float32), dtype=np.float32
        )
        self.task_space = spaces.Box(
            -self.task_high.astype(np.float32), self.task_high.astype(np.float32), dtype=np.float32
        )
        err_high = np.where(ang, np.pi, 2.0 * workspace)
        flat_high = np.concatenate([joint_high, self.task_high, self.task_high, err_high])
        flat_low = np.concatenate([joint_low, -self.task_high, -self.task_high, -err_high])
        self.flat_space = spaces.Box(
            flat_low.astype(np.float32), flat_high.astype(np.float32), dtype=np.float32
        )
        self.size = self.n_joint + 3 * m

    def space(self, goal_conditioned: bool) -> spaces.Space:
        """The single-env observation space."""
        if not goal_conditioned:
            return self.flat_space
        return spaces.Dict(
            {
                "observation": self.joint_space,
                "achieved_goal": self.task_space,
                "desired_goal": self.task_space,
            }
        )

    def joint_features(self, q: np.ndarray) -> np.ndarray:
        """cos, sin of the revolute joints and the raw limited joints, ``(..., n_joint)``."""
        qr = q[..., self.rev]
        return np.concatenate([np.cos(qr), np.sin(qr), q[..., self.lim]], axis=-1)

    def build(
        self, q: np.ndarray, x: np.ndarray, goal: np.ndarray, goal_conditioned: bool
    ) -> np.ndarray | dict[str, np.ndarray]:
        """Observation(s) for ``q (..., n)``, ``x (..., m)``, ``goal (..., m)`` as float32."""
        ang = self.robot.angular_task
        xw = wrap_task(x, ang)
        joint = self.joint_features(q)
        if goal_conditioned:
            return {
                "observation": joint.astype(np.float32),
                "achieved_goal": xw.astype(np.float32),
                "desired_goal": goal.astype(np.float32),
            }
        err = task_error(x, goal, ang)
        return np.concatenate([joint, xw, goal, err], axis=-1).astype(np.float32)

    def decode(self, obs: ArrayLike | dict[str, ArrayLike]) -> tuple[np.ndarray, np.ndarray]:
        """Joint configuration ``q (..., n)`` and task error ``e (..., m)`` from observations.

        Unlimited revolute joints come back in ``(-pi, pi]`` (enough for J, which is periodic);
        limited joints are read raw. Works for flat and dict observations, batched or not.
        """
        if isinstance(obs, dict):
            joint = np.asarray(obs["observation"], dtype=float)
            ach = np.asarray(obs["achieved_goal"], dtype=float)
            des = np.asarray(obs["desired_goal"], dtype=float)
            e = task_error(ach, des, self.robot.angular_task)
        else:
            flat = np.asarray(obs, dtype=float)
            if flat.shape[-1] != self.size:
                raise InvalidInputError(
                    f"`obs` must have shape (..., {self.size}) for {self.robot.name!r}, "
                    f"got {flat.shape}"
                )
            joint = flat[..., : self.n_joint]
            e = flat[..., self.size - self.robot.m :]
        k = self.rev.size
        q = np.zeros((*joint.shape[:-1], self.robot.n))
        q[..., self.rev] = np.arctan2(joint[..., k : 2 * k], joint[..., :k])
        q[..., self.lim] = joint[..., 2 * k :]
        return q, e


def distance_reward(dist: np.ndarray, tolerance: float, reward_type: str) -> np.ndarray:
    """Reward for task distances ``(...)``: dense ``-|e|``, sparse ``-1`` until within tolerance."""
    if reward_type == "dense":
        return -dist
    return -(dist > tolerance).astype(np.float64)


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


def robot_defaults(robot: str) -> ReachDefaults:
    """Defaults of ``robot``, or InvalidInputError listing the known robots."""
    if robot not in DEFAULTS:
        raise InvalidInputError(f"unknown robot {robot!r}; known: {', '.join(ROBOTS)}")
    return DEFAULTS[robot]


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


def check_distance(value: ArrayLike) -> tuple[float, float]:
    """A goal distance range ``(low, high)`` with ``0 <= low < high``."""
    try:
        low, high = (float(v) for v in cast("Iterable[Any]", value))
    except (TypeError, ValueError):
        raise InvalidInputError(f"`goal_distance` must be (low, high), got {value!r}") from None
    if not (np.isfinite(low) and np.isfinite(high) and 0 <= low < high):
        raise InvalidInputError(f"`goal_distance` must satisfy 0 <= low < high, got {value!r}")
    return low, high


class TrailRendering:
    """``render``/``close``/pickling for an env drawn by :class:`.rendering.ReachRenderer`.

    The env provides ``render_mode``, ``width``, ``height``, ``robot``, ``_renderer`` (None until
    the first frame) and :meth:`_render_state`; the renderer is created lazily (it imports
    MuJoCo's GL context) and never pickled.
    """

    render_mode: str | None
    width: int
    height: int
    robot: Robot
    _renderer: Any

    def _render_state(self) -> tuple[np.ndarray, np.ndarray, Any]:
        """The configuration ``(n,)``, goal ``(m,)`` and trail to draw."""
        raise NotImplementedError

    def render(self) -> np.ndarray | None:
        """An RGB frame ``(height, width, 3)`` uint8 (``"rgb_array"``) or a viewer update."""
        if self.render_mode is None:
            gym.logger.warn("render() called with render_mode=None")
            return None
        if self._renderer is None:
            from .rendering import ReachRenderer

            self._renderer = ReachRenderer(self.robot, self.render_mode, self.width, self.height)
        return self._renderer.render(*self._render_state())

    def close(self) -> None:
        """Release the renderer or viewer."""
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None

    def __getstate__(self) -> dict[str, Any]:
        state = self.__dict__.copy()
        state["_renderer"] = None
        return state
