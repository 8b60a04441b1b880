"""A native vector version of the reach environment: one batched kinematics call per step."""

from __future__ import annotations

from collections import deque
from typing import Any, ClassVar

import numpy as np
from gymnasium.utils import seeding
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space
from numpy.typing import ArrayLike

from ..models import InvalidInputError
from .reach import ReachEnv
from .rewards import distance_reward, goal_reward
from .sampling import sample_goal, task_distance
from .trail import TRAIL_LENGTH
from .validation import check_action, check_task_options

__all__ = ["ReachVectorEnv"]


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
    and ``reset_mask`` ``(num_envs,)`` bool to reset only some sub-environments.

    ``infos`` hold ``distance``, ``is_success`` and ``q`` per sub-environment (each with its
    ``_key`` mask); :class:`jacobian_ik.envs.VectorRecordMethod` adds ``method``.

    ## Version History

    * v0: Initial version: the vector entry point of the ``jacobian_ik/Reach-*-v0`` ids, with the
      observations, rewards and resets of ``ReachEnv`` v0.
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
        if int(num_envs) < 1:
            raise InvalidInputError(f"`num_envs` must be >= 1, got {num_envs!r}")
        if render_mode not in (None, "rgb_array"):
            raise InvalidInputError(f"unknown render_mode {render_mode!r}; known: rgb_array")
        self.template = ReachEnv(**kwargs)
        t = self.template
        self.num_envs = int(num_envs)
        self.max_episode_steps = None if max_episode_steps is None else int(max_episode_steps)
        self.render_mode = render_mode
        self.robot, self.layout = t.robot, t.layout
        self.robot_name, self.backend = t.robot_name, t.backend
        self.step_size, self.tolerance = t.step_size, t.tolerance
        self.goal_mode, self.goal_distance = t.goal_mode, t.goal_distance
        self.goal_spread = t.goal_spread
        self.reward_type, self.goal_conditioned = t.reward_type, t.goal_conditioned
        self.single_observation_space = t.observation_space
        self.single_action_space = t.action_space
        self.observation_space = batch_space(t.observation_space, self.num_envs)
        self.action_space = batch_space(t.action_space, self.num_envs)
        #: The compiled step of the template, or None for the numpy path.
        self.kernel = t.kernel

        n, m, k = self.robot.n, self.robot.m, self.num_envs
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
        return goal_reward(
            achieved_goal, desired_goal, self.robot.angular_task, self.tolerance, self.reward_type
        )

    # -- helpers ------------------------------------------------------------------------------

    def _row(self, value: Any, i: int, size: int) -> Any:
        if value is None:
            return None
        arr = np.asarray(value, dtype=float)
        return arr[i] if arr.ndim == 2 and arr.shape == (self.num_envs, size) else arr

    def _reset_one(self, i: int, options: dict[str, Any]) -> None:
        assert self._rngs is not None
        opts = {
            "q0": self._row(options.get("q0"), i, self.robot.n),
            "goal": self._row(options.get("goal"), i, self.robot.m),
        }
        q0, goal = check_task_options(self.robot, self.layout.task_high, opts)
        rng = self._rngs[i]
        self.q[i] = self.robot.random_q(rng) if q0 is None else q0
        fk = self.robot.fk if self.kernel is None else self.kernel.fk
        self.x[i] = fk(self.q[i])
        if goal is not None:
            self.goal[i] = goal
        elif self.goal_mode == "random":
            self.goal[i] = sample_goal(
                self.robot, rng, self.q[i], self.x[i], self.goal_distance, self.goal_spread, fk=fk
            )
        elif np.any(np.isnan(self.goal[i])):
            raise InvalidInputError('goal_mode="fixed" needs reset(options={"goal": ...})')
        self.elapsed[i] = 0
        self._trails[i].clear()
        self._trails[i].append(self.q[i].copy())

    def _obs_info(
        self, obs: Any = None, dist: np.ndarray | None = None
    ) -> tuple[Any, dict[str, Any], np.ndarray]:
        if obs is None or dist is None:
            obs = self.layout.build(self.q, self.x, self.goal, self.goal_conditioned)
            dist = task_distance(self.x, self.goal, self.robot.angular_task)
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
        """Reset all (or ``options["reset_mask"]``) sub-environments."""
        options = dict(options or {})
        mask = np.asarray(options.pop("reset_mask", np.ones(self.num_envs, dtype=bool)), bool)
        if mask.shape != (self.num_envs,):
            raise InvalidInputError(f"`reset_mask` must have shape ({self.num_envs},)")
        if seed is None:
            seeds: list[int | None] = [None] * self.num_envs
        elif isinstance(seed, int):
            seeds = [seed + i for i in range(self.num_envs)]
        else:
            seeds = list(seed)
            if len(seeds) != self.num_envs:
                raise InvalidInputError(f"`seed` must be an int or {self.num_envs} seeds")
        if self._rngs is None:
            self._rngs = [seeding.np_random(s)[0] for s in seeds]
        else:
            for i, s in enumerate(seeds):
                if s is not None and mask[i]:
                    self._rngs[i] = seeding.np_random(s)[0]
        for j in np.flatnonzero(mask):
            self._reset_one(int(j), options)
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
            try:
                a = np.ascontiguousarray(actions, dtype=np.float64)
            except (TypeError, ValueError):
                a = None
            if a is None or a.shape != shape:
                check_action(actions, shape)  # raises the numpy path's error
            assert a is not None
            obs, self.x, dist, bad = kernel.batch(self.q, a, moving, self.step_size, self.goal)
            if bad >= 0:
                check_action(actions, shape)  # non-finite: the same error
        else:
            a = check_action(actions, (self.num_envs, self.robot.n))
            q_new = self.robot.clip(self.q + self.step_size * a)
            self.q[moving] = q_new[moving]
            self.x = self.robot.fk(self.q)  # one batched call
        self.elapsed[moving] += 1
        if self.render_mode is not None:
            for i in np.flatnonzero(moving):
                self._trails[i].append(self.q[i].copy())
        reset_rows = np.flatnonzero(resetting)
        for i in reset_rows:
            self._reset_one(int(i), {})
        if obs is not None and dist is not None and reset_rows.size:
            r = reset_rows
            obs[r] = self.layout.build(self.q[r], self.x[r], self.goal[r], False)
            dist[r] = task_distance(self.x[r], self.goal[r], self.robot.angular_task)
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

    def close_extras(self, **kwargs: Any) -> None:
        """Release the renderer."""
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None
