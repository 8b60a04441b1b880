"""The lockstep vector-env base: the autoreset bookkeeping both native vector envs share.

Both :class:`jacobian_ik.envs.ReachVectorEnv` and :class:`jacobian_ik.envs.MethodSelectVectorEnv`
step ``num_envs`` tasks of one batch core at once, with the semantics of
``SyncVectorEnv([TimeLimit(env)] * num_envs)`` and Gymnasium's default ``NEXT_STEP`` autoreset:
the step after an episode ends resets that sub-env and ignores its action. This class holds the
part of that which does not depend on the task: the checked constructor numbers, the batched
spaces, one generator per sub-env, the step counters, the autoreset flags and the checks of
``reset``'s arguments.
"""

from __future__ import annotations

from typing import Any, ClassVar

import gymnasium as gym
import numpy as np
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from ...models import InvalidInputError, Robot
from .checks import check_int, check_mask, check_options, check_seeds, check_task_options
from .engine import MAX_ENVS, VECTOR_RESET_OPTIONS
from .sampling import reseeded

__all__ = ["LockstepVectorEnv"]


class LockstepVectorEnv(VectorEnv):
    """``num_envs`` sub-envs stepped in lockstep with ``NEXT_STEP`` autoreset (a base class).

    A subclass calls ``super().__init__(num_envs, max_episode_steps)`` first (the numbers are
    checked before anything is built), then :meth:`_batch_spaces` with its template env, and
    sets ``robot``. In ``reset`` it calls :meth:`_check_reset` (everything validated before any
    sub-env changes) and :meth:`_reseeded`, draws the new tasks and then :meth:`_restarted`; in
    ``step`` it calls :meth:`_begin_step`, moves the sub-envs that are not resetting,
    :meth:`_count` and :meth:`_episode_ends`.

    Attributes:
        elapsed: Steps of each sub-env's current episode ``(num_envs,)``.
        max_episode_steps: Truncation after this many steps (None: never).
    """

    metadata: ClassVar[dict[str, Any]] = {  # type: ignore[misc]
        "render_modes": [],
        "autoreset_mode": AutoresetMode.NEXT_STEP,
    }
    robot: Robot

    def __init__(self, num_envs: int, max_episode_steps: int | None) -> None:
        self.num_envs = check_int("num_envs", num_envs, 1, MAX_ENVS)
        if max_episode_steps is not None:
            max_episode_steps = check_int("max_episode_steps", max_episode_steps, 1)
        self.max_episode_steps = max_episode_steps
        self.elapsed = np.zeros(self.num_envs, dtype=int)
        #: True where the sub-env's episode ended at the last step (reset at the next one).
        self._autoreset = np.zeros(self.num_envs, dtype=bool)
        #: One generator per sub-env (None until the first reset).
        self._rngs: list[np.random.Generator] | None = None

    def _batch_spaces(self, template: gym.Env) -> None:
        """The single and batched spaces of ``num_envs`` copies of ``template``."""
        self.single_observation_space = template.observation_space
        self.single_action_space = template.action_space
        self.observation_space = batch_space(template.observation_space, self.num_envs)
        self.action_space = batch_space(template.action_space, self.num_envs)

    def _check_reset(
        self, seed: Any, options: Any, task_high: np.ndarray
    ) -> tuple[np.ndarray, list[int | None], np.ndarray | None, np.ndarray | None]:
        """``reset``'s arguments checked: the reset mask, one seed per sub-env and the ``q0``
        and ``goal`` options (one row per sub-env, None where absent)."""
        opts = check_options(options, VECTOR_RESET_OPTIONS)
        mask = check_mask(opts.get("reset_mask"), self.num_envs)
        seeds = check_seeds(seed, self.num_envs)
        q0, goal = check_task_options(self.robot, task_high, opts, rows=self.num_envs)
        return mask, seeds, q0, goal

    def _reseeded(self, seeds: list[int | None], mask: np.ndarray) -> list[np.random.Generator]:
        """The generators after the reset (:func:`.sampling.reseeded`; nothing assigned)."""
        return reseeded(self._rngs, seeds, mask)

    def _restarted(self, rows: np.ndarray) -> None:
        """Sub-envs ``rows`` start a new episode: step counter zero, no autoreset pending."""
        self.elapsed[rows] = 0
        self._autoreset[rows] = False

    def _begin_step(self) -> tuple[np.ndarray, np.ndarray]:
        """``(resetting, moving)``: the sub-envs this step resets and those it moves."""
        if self._rngs is None:
            raise InvalidInputError("call reset() before step()")
        resetting = self._autoreset.copy()
        return resetting, ~resetting

    def _count(self, moving: np.ndarray) -> None:
        """One more step for the ``moving`` sub-envs."""
        self.elapsed[moving] += 1

    def _episode_ends(
        self, success: np.ndarray, moving: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray]:
        """``(terminated, truncated)`` of the moved sub-envs (success; the step limit), which
        the next step resets."""
        terminated = success & moving
        truncated = np.zeros(self.num_envs, dtype=bool)
        if self.max_episode_steps is not None:
            truncated = (self.elapsed >= self.max_episode_steps) & moving
        self._autoreset = terminated | truncated
        return terminated, truncated
