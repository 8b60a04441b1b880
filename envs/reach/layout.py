"""The reach envs' observation vector and how to read it back (:class:`ObsLayout`)."""

from __future__ import annotations

import numpy as np
from gymnasium import spaces
from numpy.typing import ArrayLike

from ...models import InvalidInputError, Robot
from ..common.layout import error_bounds, float32_box, joint_indices, task_bounds
from ..common.sampling import task_error, wrap_task

__all__ = ["ObsLayout"]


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

    Args:
        robot: The env's robot.
        workspace: Bound on the positional task coordinates [m]
            (:attr:`jacobian_ik.envs.common.defaults.ReachDefaults.workspace`).
    """

    def __init__(self, robot: Robot, workspace: float) -> None:
        self.robot = robot
        self.rev, self.lim = joint_indices(robot)
        self.n_joint = 2 * self.rev.size + self.lim.size
        self.task_high = task_bounds(robot, workspace)
        joint_low = np.concatenate([-np.ones(2 * self.rev.size), robot.lower[self.lim]])
        joint_high = np.concatenate([np.ones(2 * self.rev.size), robot.upper[self.lim]])
        self.joint_space = float32_box(joint_low, joint_high)
        self.task_space = float32_box(-self.task_high, self.task_high)
        err_high = error_bounds(robot, workspace)
        flat_high = np.concatenate([joint_high, self.task_high, self.task_high, err_high])
        flat_low = np.concatenate([joint_low, -self.task_high, -self.task_high, -err_high])
        self.flat_space = float32_box(flat_low, flat_high)
        self.size = self.n_joint + 2 * robot.goal_dim + robot.m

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
        xw = wrap_task(x, self.robot)
        joint = self.joint_features(q)
        if goal_conditioned:
            return {
                "observation": joint.astype(np.float32),
                "achieved_goal": xw.astype(np.float32),
                "desired_goal": goal.astype(np.float32),
            }
        err = task_error(x, goal, self.robot)
        return np.concatenate([joint, xw, goal, err], axis=-1).astype(np.float32)

    def decode(self, obs: ArrayLike | dict[str, ArrayLike]) -> tuple[np.ndarray, np.ndarray]:
        """Joint configuration ``q (..., n)`` and task error ``e (..., m)`` from observations.

        Unlimited revolute joints come back in ``(-pi, pi]`` (enough for J, which is periodic);
        limited joints are read raw. Works for flat and dict observations, batched or not.
        """
        joint, e = self._joint_and_error(obs)
        k = self.rev.size
        q = np.zeros((*joint.shape[:-1], self.robot.n))
        q[..., self.rev] = np.arctan2(joint[..., k : 2 * k], joint[..., :k])
        q[..., self.lim] = joint[..., 2 * k :]
        return q, e

    def _joint_and_error(
        self, obs: ArrayLike | dict[str, ArrayLike]
    ) -> tuple[np.ndarray, np.ndarray]:
        """The joint features and the task error of flat or dict observations, as float64."""
        if isinstance(obs, dict):
            joint = np.asarray(obs["observation"], dtype=float)
            ach = np.asarray(obs["achieved_goal"], dtype=float)
            des = np.asarray(obs["desired_goal"], dtype=float)
            return joint, task_error(ach, des, self.robot)
        flat = np.asarray(obs, dtype=float)
        if flat.shape[-1] != self.size:
            raise InvalidInputError(
                f"`obs` must have shape (..., {self.size}) for {self.robot.name!r}, "
                f"got {flat.shape}"
            )
        return flat[..., : self.n_joint], flat[..., self.size - self.robot.m :]
