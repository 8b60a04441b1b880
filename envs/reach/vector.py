"""A native vector version of the reach environment: one :class:`ReachCore` for every task."""

from __future__ import annotations

from collections import deque
from typing import Any, ClassVar

import numpy as np
from gymnasium.vector import AutoresetMode
from numpy.typing import ArrayLike

from ...models import InvalidInputError
from ..common.checks import check_choice
from ..common.sampling import rngs_rollback
from ..common.trail import TRAIL_LENGTH
from ..common.vector import LockstepVectorEnv
from .env import ReachEnv

__all__ = ["ReachVectorEnv"]


class ReachVectorEnv(LockstepVectorEnv):
    """``num_envs`` reach environments stepped in lockstep, with the semantics of
    ``SyncVectorEnv([TimeLimit(ReachEnv(...))] * num_envs)``.

    All sub-environments share one robot and one :class:`jacobian_ik.envs.ReachCore`: each
    step applies the actions and evaluates ``k(q)`` for all of them in one batched call.
    Autoreset is ``NEXT_STEP`` (Gymnasium's default): the step after an episode ends resets that
    sub-environment and ignores its action. ``reset(seed=s)`` seeds sub-environment ``i`` with
    ``s + i``, so sub-environment ``i`` replays exactly the episodes of ``gym.make(id)`` reset
    with seed ``s + i``.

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
      ``task_step`` and ``tolerance`` presets too). With the same behaviour for valid input
      (so still v0): a reset whose options fail in one row raises before any row is reset;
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
        super().__init__(num_envs, max_episode_steps)
        if render_mode is not None:
            check_choice("render_mode", render_mode, tuple(self.metadata["render_modes"]))
        self.template = t = ReachEnv(**kwargs)
        self.render_mode = render_mode
        self.robot, self.layout = t.robot, t.layout
        self.robot_name, self.backend = t.robot_name, t.backend
        self.step_size, self.tolerance = t.step_size, t.tolerance
        self.goal_mode, self.goal_distance = t.goal_mode, t.goal_distance
        self.goal_spread = t.goal_spread
        self.reward_type, self.goal_conditioned = t.reward_type, t.goal_conditioned
        self.control, self.controller, self.task_step = t.control, t.controller, t.task_step
        self._batch_spaces(t)
        #: The batch core of the ``num_envs`` tasks (the template's rules and kernel).
        self.core = t.core.like(self.num_envs)
        self._trails: list[deque[np.ndarray]] = [
            deque(maxlen=TRAIL_LENGTH) for _ in range(self.num_envs)
        ]
        self._renderer: Any = None

    @property
    def kernel(self) -> Any:
        """The template's compiled step (the core's), or None for the numpy path (read-only:
        the ``engine`` argument chooses it)."""
        return self.core.kernel

    @property
    def q(self) -> np.ndarray:
        """The joint configurations ``(num_envs, n)`` (read-only: ``reset(options={"q0":
        ...})`` sets them)."""
        return self.core.q

    @property
    def x(self) -> np.ndarray:
        """The task positions ``(num_envs, goal_dim)``."""
        return self.core.x

    @property
    def goal(self) -> np.ndarray:
        """The goals ``(num_envs, goal_dim)`` (NaN before a sub-env's first goal)."""
        return self.core.goal

    def compute_reward(
        self, achieved_goal: ArrayLike, desired_goal: ArrayLike, info: Any
    ) -> np.ndarray:
        """Vectorised reward for goals ``(..., m)`` (as :meth:`ReachEnv.compute_reward`)."""
        return self.core.goal_reward(achieved_goal, desired_goal)

    # -- helpers ------------------------------------------------------------------------------

    def _start_rows(self, rows: np.ndarray) -> None:
        """Restart the episodes (step counters, autoreset flags, trails) of ``rows``."""
        self._restarted(rows)
        for i in rows:
            self._trails[i].clear()
            self._trails[i].append(self.core.q[i].copy())

    def _obs_info(
        self, obs: Any = None, dist: np.ndarray | None = None
    ) -> tuple[Any, dict[str, Any], np.ndarray]:
        if obs is None or dist is None:
            obs, dist = self.core.observe()
        success = dist <= self.tolerance
        info: dict[str, Any] = {"distance": dist, "is_success": success, "q": self.core.q.copy()}
        reward = self.core.rewards(obs, dist)
        for key in list(info):
            info[f"_{key}"] = np.ones(self.num_envs, dtype=bool)
        return obs, info, reward

    # -- gymnasium API ------------------------------------------------------------------------

    def reset(
        self, *, seed: int | list[int | None] | None = None, options: dict[str, Any] | None = None
    ) -> tuple[Any, dict[str, Any]]:
        """Reset all (or ``options["reset_mask"]``) sub-environments; a raise changes nothing."""
        core = self.core
        mask, seeds, q0, goal = self._check_reset(seed, options, self.layout.task_high)
        if goal is None and core.missing_goal(mask):
            raise InvalidInputError('goal_mode="fixed" needs reset(options={"goal": ...})')
        rngs = self._reseeded(seeds, mask)
        out = (core.q.copy(), core.x.copy(), core.goal.copy())
        rows = np.flatnonzero(mask)
        with rngs_rollback(rngs):
            for j in rows:
                core.draw_row(int(j), rngs[j], q0, goal, out)
        self._rngs = rngs
        core.q, core.x, core.goal = out
        self._start_rows(rows)
        obs, info, _ = self._obs_info()
        return obs, info

    def step(self, actions: ArrayLike) -> tuple[Any, np.ndarray, np.ndarray, np.ndarray, dict]:
        """Step every sub-environment (resetting those whose episode ended at the last step)."""
        resetting, moving = self._begin_step()
        core = self.core
        stepped = core.step(actions, (self.num_envs, self.template.action_dim), moving)
        self._count(moving)
        if self.render_mode is not None:
            for i in np.flatnonzero(moving):
                self._trails[i].append(core.q[i].copy())
        reset_rows = np.flatnonzero(resetting)
        assert self._rngs is not None
        for i in reset_rows:
            core.draw_row(int(i), self._rngs[i], None, None, (core.q, core.x, core.goal))
        self._start_rows(reset_rows)
        obs = dist = None
        if stepped is not None:
            obs, dist = stepped
            if reset_rows.size:
                core.refresh(obs, dist, reset_rows)
        obs, info, reward = self._obs_info(obs, dist)
        terminated, truncated = self._episode_ends(info["is_success"], moving)
        reward = np.where(resetting, 0.0, reward)
        return obs, reward, terminated, truncated, info

    def render(self) -> tuple[np.ndarray, ...] | None:
        """One RGB frame per sub-environment (``render_mode="rgb_array"``)."""
        if self.render_mode is None:
            return None
        if self._renderer is None:
            from ..common.rendering import ReachRenderer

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
