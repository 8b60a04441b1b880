"""A native vector version of the method-selector env: all tasks in one :class:`SelectCore`."""

from __future__ import annotations

from typing import Any, ClassVar

import numpy as np
from gymnasium.vector import AutoresetMode
from numpy.typing import ArrayLike

from ...models import InvalidInputError
from ..common.checks import check_indices
from ..common.rewards import select_reward
from ..common.sampling import rngs_rollback, sample_goals
from ..common.vector import LockstepVectorEnv
from .env import MethodSelectEnv

__all__ = ["MethodSelectVectorEnv"]

#: The step infos that only a step (not a reset) gives.
_STEP_INFOS = ("method", "ascended", "predicted_ascent", "ops")


class MethodSelectVectorEnv(LockstepVectorEnv):
    """``num_envs`` selector envs stepped in lockstep, with the semantics of
    ``SyncVectorEnv([TimeLimit(MethodSelectEnv(...))] * num_envs)``.

    One :class:`SelectCore` holds every task, so a step is one compiled call for all of them
    (``engine="auto"``, :mod:`jacobian_ik.envs.select.kernel`) plus a few numpy operations over
    the batch. Autoreset is ``NEXT_STEP`` (Gymnasium's default): the step after an episode ends
    resets that sub-env and ignores its action (reward 0, not terminated or truncated).
    ``reset(seed=s)`` seeds sub-env ``i`` with ``s + i``, so sub-env ``i`` replays exactly the
    episodes of ``gym.make(id)`` reset with seed ``s + i``; the tests require equality with
    ``SyncVectorEnv`` bit for bit.

    Args:
        num_envs: Number of sub-envs.
        max_episode_steps: Truncate episodes after this many steps (None: never).
        **kwargs: The keyword arguments of :class:`MethodSelectEnv` (``robot``, ``methods``,
            ``engine``, ...); ``render_mode`` is not supported here (render a single env).

    Reset options: ``q0`` ``(n,)`` or ``(num_envs, n)``, ``goal`` ``(m,)`` or ``(num_envs, m)``
    and ``reset_mask`` ``(num_envs,)`` bool; any other key raises. Everything is validated
    before any sub-env changes: a raise leaves the vector env as it was.

    ``infos`` hold ``distance``, ``is_success`` and ``q`` per sub-env and, after a step,
    ``method``, ``ascended``, ``predicted_ascent`` and ``ops`` (each with its ``_key`` mask,
    False on the sub-envs that were reset instead of stepped).

    ## Version History

    * v2: the ``observation`` option of :class:`MethodSelectEnv` (``"agnostic"``; the default
      ``"robot"`` unchanged), for the ``jacobian_ik/MethodSelect-*-v2`` ids.
    * v1: Initial version: the vector entry point of the ``jacobian_ik/MethodSelect-*-v1`` ids.
    """

    metadata: ClassVar[dict[str, Any]] = {  # type: ignore[misc]
        "render_modes": [],
        "autoreset_mode": AutoresetMode.NEXT_STEP,
    }

    def __init__(
        self, num_envs: int = 1, max_episode_steps: int | None = None, **kwargs: Any
    ) -> None:
        super().__init__(num_envs, max_episode_steps)
        num_envs = self.num_envs
        if kwargs.get("render_mode") is not None:
            raise InvalidInputError(
                "`render_mode`: the selector's vector env does not render; render a single env"
            )
        self.template = t = MethodSelectEnv(**kwargs)
        self.render_mode = None
        self.robot, self.methods, self.tolerance = t.robot, t.methods, t.tolerance
        self.robot_name, self.backend, self.engine = t.robot_name, t.backend, t.engine
        self._batch_spaces(t)
        self.core = t.core.like()
        self.layout = self.core.layout
        home = self.robot.home
        self.core.set_tasks(
            np.tile(home, (num_envs, 1)), self.robot.fk(np.tile(home, (num_envs, 1)))
        )
        self.step_costs, self.cost_weight = t.step_costs(), t.cost_weight
        self._names = np.array(self.methods, dtype=object)

    def _draw(
        self, rows: np.ndarray, rngs: list[np.random.Generator], q0: Any, goal: Any
    ) -> tuple[np.ndarray, np.ndarray]:
        """New tasks of ``rows``, drawn as :meth:`MethodSelectEnv.reset` does."""
        t, robot, fk = self.template, self.robot, self.core.fk
        qs = np.empty((rows.size, robot.n))
        for r, i in enumerate(rows):
            qs[r] = robot.random_q(rngs[i]) if q0 is None else q0[i]
        if goal is not None:
            return qs, goal[rows].copy()
        row_rngs = [rngs[i] for i in rows]
        args = (t.goal_distance, t.goal_spread)
        return qs, sample_goals(robot, row_rngs, qs, fk(qs), *args, fk=fk)

    def _info(
        self, stepped: np.ndarray | None = None, facts: Any = None, a: Any = None
    ) -> dict[str, Any]:
        core, k = self.core, self.num_envs
        info: dict[str, Any] = {
            "distance": core.dist.copy(),
            "is_success": core.dist <= self.tolerance,
            "q": core.q.copy(),
        }
        for key in list(info):
            info[f"_{key}"] = np.ones(k, dtype=bool)
        if stepped is not None and stepped.any():  # (no key at all if none was stepped)
            # the reset sub-envs have none of these: None / 0 / False, as SyncVectorEnv fills
            names = self._names[a]
            info["method"] = names if stepped.all() else np.where(stepped, names, None)
            info["ascended"] = facts["ascended"] & stepped
            info["predicted_ascent"] = facts["predicted_ascent"] & stepped
            info["ops"] = np.where(stepped, facts["ops"], 0)
            for key in _STEP_INFOS:
                info[f"_{key}"] = stepped.copy()
        return info

    def reset(
        self, *, seed: int | list[int | None] | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        """Reset all (or ``options["reset_mask"]``) sub-envs; a raise changes nothing."""
        mask, seeds, q0, goal = self._check_reset(seed, options, self.template.task_high)
        rngs = self._reseeded(seeds, mask)
        rows = np.flatnonzero(mask)
        with rngs_rollback(rngs):
            qs, goals = self._draw(rows, rngs, q0, goal)
        self._rngs = rngs
        self.core.reset_rows(rows, qs, goals)
        self._restarted(rows)
        return self.core.observe(), self._info()

    def step(
        self, actions: ArrayLike
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, dict[str, Any]]:
        """Step every sub-env (resetting those whose episode ended at the last step)."""
        resetting, moving = self._begin_step()
        a = check_indices(actions, self.core.k, (self.num_envs,))
        facts = self.core.step(a, moving)
        costs = self.step_costs[a]
        reward = np.where(moving, select_reward(facts["progress"], costs, self.cost_weight), 0.0)
        self._count(moving)
        rows = np.flatnonzero(resetting)
        if rows.size:
            assert self._rngs is not None
            qs, goals = self._draw(rows, self._rngs, None, None)
            self.core.reset_rows(rows, qs, goals)
            self._restarted(rows)
        info = self._info(moving, facts, a)
        terminated, truncated = self._episode_ends(info["is_success"], moving)
        return self.core.observe(), reward, terminated, truncated, info
