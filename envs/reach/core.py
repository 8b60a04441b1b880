"""The reach arithmetic, batch-first: ``N`` reach tasks stepped in lockstep (:class:`ReachCore`).

:class:`jacobian_ik.envs.ReachEnv` is the core at ``N = 1`` and
:class:`jacobian_ik.envs.ReachVectorEnv` the core at ``N = num_envs``, so the step (the action
rule, the kinematics, the observation and the task distance) is written once. The numpy code
here is the reference; :mod:`.kernel` runs the same step compiled where it applies and the tests
hold both to the same numbers.
"""

from __future__ import annotations

import copy
from dataclasses import dataclass
from typing import Any

import numpy as np

from ...models import Robot
from ..common.checks import check_action, check_goal_pair, real_copy
from ..common.engine import use_kernel
from ..common.rewards import distance_reward, goal_reward
from ..common.sampling import sample_goal, task_distance
from .kernel import StepKernel
from .layout import ObsLayout
from .policy import jacobian_step

__all__ = ["ReachCore", "ReachRules"]


@dataclass(frozen=True, eq=False)
class ReachRules:
    """What a reach task's step and episode follow (checked by :class:`ReachEnv`).

    Attributes:
        control: ``"joint"`` or ``"task"``.
        controller: ``control="task"``: the Jacobian method mapping ``dx`` to joint motion.
        step_size: Joint step bound per env step [rad or m].
        task_step: ``dx`` of a full task-space action ``(m,)``.
        tolerance: Success threshold on ``|e|``.
        reward_type: ``"dense"``, ``"sparse"`` or ``"log"``.
        goal_conditioned: Dict observations (HER).
        goal_mode: ``"random"`` or ``"fixed"``.
        goal_distance: ``(low, high)`` task distance of random goals from the start.
        goal_spread: Random goal configurations lie within this of the start per joint.

    (Compared by identity, as it holds an array: a core shares its env's rules.)
    """

    control: str
    controller: str
    step_size: float
    task_step: np.ndarray
    tolerance: float
    reward_type: str
    goal_conditioned: bool
    goal_mode: str
    goal_distance: tuple[float, float]
    goal_spread: float


class ReachCore:
    """Batched state and step of ``N`` reach tasks of one robot.

    Args:
        robot: Kinematics.
        layout: The observation layout.
        rules: The step and episode rules.
        engine: ``"auto"``, ``"numpy"`` or ``"numba"`` (the compiled step of :mod:`.kernel`:
            compiled kinematics, flat observations, joint control).
        n_tasks: ``N``.

    State (arrays over the ``N`` tasks): ``q (N, n)``, ``x (N, goal_dim)`` and
    ``goal (N, goal_dim)`` (NaN until a task has a goal).
    """

    def __init__(
        self,
        robot: Robot,
        layout: ObsLayout,
        rules: ReachRules,
        engine: str = "auto",
        n_tasks: int = 1,
    ) -> None:
        self.robot, self.layout, self.rules, self.engine = robot, layout, rules, engine
        kernel = StepKernel(robot, layout)
        missing = [] if kernel.ok else ["compiled kinematics"]
        missing += ["goal_conditioned=False"] if rules.goal_conditioned else []
        missing += ["control='joint'"] if rules.control != "joint" else []
        refusal = (
            "engine='numba' needs numba, the analytic backend, goal_conditioned=False and "
            "control='joint'"
        )
        #: The compiled step, or None for the numpy path.
        self.kernel = kernel if use_kernel(engine, missing, refusal) else None
        self._start(n_tasks)

    def _start(self, n_tasks: int) -> None:
        """``n_tasks`` tasks at the home configuration, without goals."""
        self.n_tasks = n_tasks
        self.q = np.tile(self.robot.home, (n_tasks, 1))
        self.x = self.robot.fk(self.q)
        self.goal = np.full((n_tasks, self.robot.goal_dim), np.nan)

    def like(self, n_tasks: int) -> ReachCore:
        """A core of ``n_tasks`` tasks with this one's robot, layout, rules and kernel (its own
        state)."""
        core = copy.copy(self)
        core._start(n_tasks)
        return core

    def fk(self, q: np.ndarray) -> np.ndarray:
        """``k(q)``: the kernel's compiled kinematics where it runs, else the robot's."""
        return self.robot.fk(q) if self.kernel is None else self.kernel.fk(q)

    def move(self, q: np.ndarray, action: np.ndarray) -> np.ndarray:
        """The configurations ``(N, n)`` after the checked, clipped actions ``(N, n or m)`` from
        ``q`` (``control``'s rule; limited joints clipped into their range)."""
        rules = self.rules
        if rules.control == "joint":
            return self.robot.clip(q + rules.step_size * action)
        dx = rules.task_step * action
        joint = jacobian_step(self.robot, q, dx, rules.controller, rules.step_size)
        return self.robot.clip(q + rules.step_size * joint)

    def missing_goal(self, rows: Any) -> bool:
        """True where ``goal_mode="fixed"`` and a task of ``rows`` has no goal to keep."""
        return self.rules.goal_mode == "fixed" and bool(np.isnan(self.goal[rows]).any())

    def draw_row(
        self,
        i: int,
        rng: np.random.Generator,
        q0: np.ndarray | None,
        goal: np.ndarray | None,
        out: tuple[np.ndarray, np.ndarray, np.ndarray],
    ) -> None:
        """Task ``i``'s new start, its ``k(q)`` and goal into row ``i`` of ``out = (q, x,
        goal)``: ``q0[i]`` or a uniform draw, ``goal[i]``, a random reachable goal or (fixed
        mode) the goal already there."""
        q, x, g = out
        rules = self.rules
        q[i] = self.robot.random_q(rng) if q0 is None else q0[i]
        fk = self.robot.fk if self.kernel is None else self.kernel.fk
        x[i] = fk(q[i])
        if goal is not None:
            g[i] = goal[i]
        elif rules.goal_mode == "random":
            g[i] = sample_goal(
                self.robot, rng, q[i], x[i], rules.goal_distance, rules.goal_spread, fk=fk
            )

    def step(
        self, action: Any, shape: tuple[int, ...], moving: np.ndarray | None = None
    ) -> tuple[Any, Any] | None:
        """Apply the actions to the tasks (only where ``moving``; all if None) and update ``q``
        and ``x``.

        Args:
            action: ``(N, n or m)``, or ``(n or m,)`` for the one task of a core at ``N = 1``
                (``shape`` says which; anything else raises).
            shape: The shape the actions must have.
            moving: ``(N,)`` bool, or None for every task.

        Returns:
            The compiled step's observations ``(N, size)`` float32 and distances ``(N,)``
            (unbatched, ``(size,)`` and a float, for an unbatched action), or None on the numpy
            path (then :meth:`observe`). A bad action raises
            :class:`jacobian_ik.models.InvalidInputError` naming ``action`` before any task
            moves.
        """
        if self.kernel is None:
            a = check_action(action, shape).reshape(self.n_tasks, -1)
            q_new = self.move(self.q, a)
            if moving is None:
                self.q = q_new
            else:
                self.q[moving] = q_new[moving]
            self.x = self.robot.fk(self.q)  # one batched call
            return None
        a = real_copy("action", action)
        if a.shape != shape:
            check_action(action, shape)  # raises the numpy path's error
        step, goal = self.rules.step_size, self.goal
        if len(shape) == 1:  # the one task of a core at N = 1: the kernel's serial entry
            obs, x, dist = self.kernel.single(self.q[0], a, step, goal[0])
            if dist < 0.0:  # non-finite: the same error (q untouched; x is not assigned)
                check_action(action, shape)
            self.x = x[None]
            return obs, dist
        on = np.ones(self.n_tasks, dtype=bool) if moving is None else moving
        obs, x, dists, bad = self.kernel.batch(self.q, a, on, step, goal)
        if bad >= 0:  # non-finite: the same error (no task moved; x is not assigned)
            check_action(action, shape)
        self.x = x
        return obs, dists

    def observe(self) -> tuple[Any, np.ndarray]:
        """The observations (flat ``(N, size)`` float32, or a dict of batches) and the task
        distances ``(N,)`` of the numpy path."""
        obs = self.layout.build(self.q, self.x, self.goal, self.rules.goal_conditioned)
        return obs, task_distance(self.x, self.goal, self.robot)

    def refresh(self, obs: np.ndarray, dist: np.ndarray, rows: np.ndarray) -> None:
        """Rewrite the flat observations and distances of ``rows`` (new tasks) in place."""
        q, x, goal = self.q[rows], self.x[rows], self.goal[rows]
        obs[rows] = self.layout.build(q, x, goal, False)
        dist[rows] = task_distance(x, goal, self.robot)

    def rewards(self, obs: Any, dist: np.ndarray) -> np.ndarray:
        """The rewards ``(N,)`` of the observations and distances."""
        rules = self.rules
        if rules.goal_conditioned:
            return self.goal_reward(obs["achieved_goal"], obs["desired_goal"])
        return distance_reward(dist, rules.tolerance, rules.reward_type)

    def goal_reward(self, achieved_goal: Any, desired_goal: Any) -> np.ndarray:
        """The reward of (relabelled) goals ``(..., m)`` -> ``(...)`` (checked: finite, within
        ``+-1e9``, broadcasting)."""
        ach, des = check_goal_pair(achieved_goal, desired_goal, self.robot.goal_dim)
        return goal_reward(ach, des, self.robot, self.rules.tolerance, self.rules.reward_type)
