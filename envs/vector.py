"""A native vector version of the reach environment: one batched kinematics call per step."""

from __future__ import annotations

from collections import deque
from typing import Any, ClassVar

import numpy as np
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space
from numpy.typing import ArrayLike

from ..models import InvalidInputError
from .reach import RESET_OPTIONS, ReachEnv
from .rewards import distance_reward, goal_reward
from .sampling import reseeded, rngs_rollback, sample_goal, task_distance
from .trail import TRAIL_LENGTH
from .validation import (
    check_action,
    check_choice,
    check_goal_pair,
    check_int,
    check_mask,
    check_options,
    check_seeds,
    check_task_options,
    real_array,
)

__all__ = ["MAX_ENVS", "VECTOR_RESET_OPTIONS", "ReachVectorEnv"]

#: The keys ``reset(options=...)`` of the vector env accepts.
VECTOR_RESET_OPTIONS = (*RESET_OPTIONS, "reset_mask")

#: Largest accepted ``num_envs``.
MAX_ENVS = 10_000_000


class ReachVectorEnv(VectorEnv):
    """``num_envs`` reach environments stepped in lockstep, with the semantics of
    ``SyncVectorEnv([TimeLimit(ReachEnv(...))] * num_envs)``.

    All sub-environments share one robot: each step applies the actions and evaluates
    ``k(q)`` for all of them in one batched call. Autoreset is ``NEXT_STEP`` (Gymnasium's
    default): the step after an episode ends resets that sub-environment and ignores its action.
    ``reset(seed=s)`` seeds sub-environment ``i`` with ``s + i``, so sub-environment ``i``
    replays exactly the episodes of ``gym.make(id)`` reset with seed ``s + i``.

    Args:
        num_envs: Number of sub-environments.
        max_episode_steps: Truncate episodes after this many steps (None: never).
        render_mode: None or ``"rgb_array"`` (one frame per sub-environment).
        **kwargs: The keyword arguments of :class:`ReachEnv` (``robot``, ``backend``, ...).

    Reset options: ``q0`` ``(n,)`` or ``(num_envs, n)``, ``goal`` ``(m,)`` or ``(num_envs, m)``,
    and ``reset_mask`` ``(num_envs,)`` bool to reset only some sub-environments; any other key
    raises. Every row is validated before any sub-environment changes: a raise leaves the whole
    vector env (configurations, goals, step counters, generators, trails) as it was.

    ``infos`` hold ``distance``, ``is_success`` and ``q`` per sub-environment (each with its
    ``_key`` mask); :class:`jacobian_ik.envs.VectorRecordMethod` adds ``method``.

    ## Version History

    * v0: Initial version: the vector entry point of the ``jacobian_ik/Reach-*-v0`` ids, with the
      observations, rewards and resets of ``ReachEnv`` v0 (its ``control``, ``controller``,
      ``task_step`` and ``tolerance`` presets too, since issue 15).
      Since issue 11 (same behaviour for valid input, so still v0): a reset whose options fail
      in one row raises before any row is reset (rows before it used to be reset already);
      rejected as in ``ReachEnv`` v0, plus a non-bool ``reset_mask`` and a non-integer
      ``num_envs`` or ``max_episode_steps``. The env pickles after ``render()`` (the renderer
      is dropped and made again on the next frame).
    """

    metadata: ClassVar[dict[str, Any]] = {  # type: ignore[misc]
        "render_modes": ["rgb_array"],
        "render_fps": 30,
        "autoreset_mode": AutoresetMode.NEXT_STEP,
    }

    def __init__(
        self,
        num_envs: int = 1,
        max_episode_steps: int | None = None,
        render_mode: str | None = None,
        **kwargs: Any,
    ) -> None:
        num_envs = check_int("num_envs", num_envs, 1, MAX_ENVS)
        if max_episode_steps is not None:
            max_episode_steps = check_int("max_episode_steps", max_episode_steps, 1)
        if render_mode is not None:
            check_choice("render_mode", render_mode, tuple(self.metadata["render_modes"]))
        self.template = ReachEnv(**kwargs)
        t = self.template
        self.num_envs = num_envs
        self.max_episode_steps = max_episode_steps
        self.render_mode = render_mode
        self.robot, self.layout = t.robot, t.layout
        self.robot_name, self.backend = t.robot_name, t.backend
        self.step_size, self.tolerance = t.step_size, t.tolerance
        self.goal_mode, self.goal_distance = t.goal_mode, t.goal_distance
        self.goal_spread = t.goal_spread
        self.reward_type, self.goal_conditioned = t.reward_type, t.goal_conditioned
        self.control, self.controller, self.task_step = t.control, t.controller, t.task_step
        self.single_observation_space = t.observation_space
        self.single_action_space = t.action_space
        self.observation_space = batch_space(t.observation_space, self.num_envs)
        self.action_space = batch_space(t.action_space, self.num_envs)
        #: The compiled step of the template, or None for the numpy path.
        self.kernel = t.kernel

        n, m, k = self.robot.n, self.robot.goal_dim, self.num_envs
        self.q = np.tile(self.robot.home, (k, 1))
        self.x = self.robot.fk(self.q)
        self.goal = np.full((k, m), np.nan)
        self.elapsed = np.zeros(k, dtype=int)
        self._autoreset = np.zeros(k, dtype=bool)
        self._rngs: list[np.random.Generator] | None = None
        self._trails: list[deque[np.ndarray]] = [deque(maxlen=TRAIL_LENGTH) for _ in range(k)]
        self._renderer: Any = None
        assert self.q.shape == (k, n)

    def compute_reward(
        self, achieved_goal: ArrayLike, desired_goal: ArrayLike, info: Any
    ) -> np.ndarray:
        """Vectorised reward for goals ``(..., m)`` (as :meth:`ReachEnv.compute_reward`)."""
        ach, des = check_goal_pair(achieved_goal, desired_goal, self.robot.goal_dim)
        return goal_reward(ach, des, self.robot, self.tolerance, self.reward_type)

    # -- helpers ------------------------------------------------------------------------------

    def _draw_row(
        self,
        i: int,
        rng: np.random.Generator,
        q0: np.ndarray | None,
        goal: np.ndarray | None,
        out: tuple[np.ndarray, np.ndarray, np.ndarray],
    ) -> None:
        """Draw sub-env ``i``'s new task into row ``i`` of ``out = (q, x, goal)``."""
        q, x, g = out
        q[i] = self.robot.random_q(rng) if q0 is None else q0[i]
        fk = self.robot.fk if self.kernel is None else self.kernel.fk
        x[i] = fk(q[i])
        if goal is not None:
            g[i] = goal[i]
        elif self.goal_mode == "random":
            g[i] = sample_goal(
                self.robot, rng, q[i], x[i], self.goal_distance, self.goal_spread, fk=fk
            )

    def _start_rows(self, rows: np.ndarray) -> None:
        """Zero the step counters and restart the trails of ``rows``."""
        self.elapsed[rows] = 0
        for i in rows:
            self._trails[i].clear()
            self._trails[i].append(self.q[i].copy())

    def _obs_info(
        self, obs: Any = None, dist: np.ndarray | None = None
    ) -> tuple[Any, dict[str, Any], np.ndarray]:
        if obs is None or dist is None:
            obs = self.layout.build(self.q, self.x, self.goal, self.goal_conditioned)
            dist = task_distance(self.x, self.goal, self.robot)
        success = dist <= self.tolerance
        info: dict[str, Any] = {"distance": dist, "is_success": success, "q": self.q.copy()}
        if self.goal_conditioned:
            reward = self.compute_reward(obs["achieved_goal"], obs["desired_goal"], info)
        else:
            reward = distance_reward(dist, self.tolerance, self.reward_type)
        for key in list(info):
            info[f"_{key}"] = np.ones(self.num_envs, dtype=bool)
        return obs, info, reward

    # -- gymnasium API ------------------------------------------------------------------------

    def reset(
        self, *, seed: int | list[int | None] | None = None, options: dict[str, Any] | None = None
    ) -> tuple[Any, dict[str, Any]]:
        """Reset all (or ``options["reset_mask"]``) sub-environments; a raise changes nothing."""
        opts = check_options(options, VECTOR_RESET_OPTIONS)
        mask = check_mask(opts.get("reset_mask"), self.num_envs)
        seeds = check_seeds(seed, self.num_envs)
        k, robot = self.num_envs, self.robot
        q0, goal = check_task_options(robot, self.layout.task_high, opts, rows=k)
        if goal is None and self.goal_mode == "fixed" and np.isnan(self.goal[mask]).any():
            raise InvalidInputError('goal_mode="fixed" needs reset(options={"goal": ...})')
        rngs = reseeded(self._rngs, seeds, mask)
        out = (self.q.copy(), self.x.copy(), self.goal.copy())
        rows = np.flatnonzero(mask)
        with rngs_rollback(rngs):
            for j in rows:
                self._draw_row(int(j), rngs[j], q0, goal, out)
        self._rngs = rngs
        self.q, self.x, self.goal = out
        self._start_rows(rows)
        self._autoreset[mask] = False
        obs, info, _ = self._obs_info()
        return obs, info

    def step(self, actions: ArrayLike) -> tuple[Any, np.ndarray, np.ndarray, np.ndarray, dict]:
        """Step every sub-environment (resetting those whose episode ended at the last step)."""
        if self._rngs is None:
            raise InvalidInputError("call reset() before step()")
        resetting = self._autoreset.copy()
        moving = ~resetting
        kernel = self.kernel
        obs = dist = None
        if kernel is not None:
            shape = (self.num_envs, self.robot.n)
            a = real_array("action", actions)
            if a.shape != shape:
                check_action(actions, shape)  # raises the numpy path's error
            obs, x, dist, bad = kernel.batch(self.q, a, moving, self.step_size, self.goal)
            if bad >= 0:  # non-finite: the same error (no row moved; x is not assigned)
                check_action(actions, shape)
            self.x = x
        else:
            a = check_action(actions, (self.num_envs, self.template.action_dim))
            q_new = self.template.move(self.q, a)
            self.q[moving] = q_new[moving]
            self.x = self.robot.fk(self.q)  # one batched call
        self.elapsed[moving] += 1
        if self.render_mode is not None:
            for i in np.flatnonzero(moving):
                self._trails[i].append(self.q[i].copy())
        reset_rows = np.flatnonzero(resetting)
        assert self._rngs is not None
        for i in reset_rows:
            self._draw_row(int(i), self._rngs[i], None, None, (self.q, self.x, self.goal))
        self._start_rows(reset_rows)
        if obs is not None and dist is not None and reset_rows.size:
            r = reset_rows
            obs[r] = self.layout.build(self.q[r], self.x[r], self.goal[r], False)
            dist[r] = task_distance(self.x[r], self.goal[r], self.robot)
        obs, info, reward = self._obs_info(obs, dist)
        terminated = info["is_success"] & moving
        truncated = np.zeros(self.num_envs, dtype=bool)
        if self.max_episode_steps is not None:
            truncated = (self.elapsed >= self.max_episode_steps) & moving
        reward = np.where(resetting, 0.0, reward)
        self._autoreset = terminated | truncated
        return obs, reward, terminated, truncated, info

    def render(self) -> tuple[np.ndarray, ...] | None:
        """One RGB frame per sub-environment (``render_mode="rgb_array"``)."""
        if self.render_mode is None:
            return None
        if self._renderer is None:
            from .rendering import ReachRenderer

            t = self.template
            self._renderer = ReachRenderer(self.robot, "rgb_array", t.width, t.height)
        return tuple(
            self._renderer.render(self.q[i], self.goal[i], self._trails[i])
            for i in range(self.num_envs)
        )

    def __getstate__(self) -> dict[str, Any]:
        state = self.__dict__.copy()
        state["_renderer"] = None  # a GL context does not pickle; render() makes a new one
        return state

    def close_extras(self, **kwargs: Any) -> None:
        """Release the renderer."""
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None
