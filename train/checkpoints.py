"""Validation during selector training: which snapshot of the policy is kept.

SB3's ``EvalCallback`` validates on a single env, one network call per step, and keeps the
snapshot with the best mean *return*. The selector's targets are success first and iterations
second, and its PPO snapshots differ a lot from one validation to the next (on the SCARA the
checkpoints of one run solved 85-95 % of the same 1000 validation tasks), so the kept snapshot
was a pick among noisy 200-episode estimates of the wrong quantity.

:class:`SelectionCallback` instead runs the current policy on many validation tasks at once with
``evaluate-selector``'s batched rollout (every task in lockstep, one network call per step for
all of them: about a second for 1000 tasks) and keeps the snapshot that solves the most, then the
one with the fewest mean iterations (failures count the budget), the rule ``evaluate-selector``
and the sweep's seed choice use. ``evaluations.npz`` holds ``timesteps``, ``success`` and
``mean_iterations`` of every validation; TensorBoard gets ``eval/success`` and
``eval/mean_iterations``.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
from stable_baselines3.common.callbacks import BaseCallback

from ..envs import SELECT_DEFAULTS, MethodSelectEnv
from ..models.atomic import atomic_path
from .rollout import held_out_tasks, rollout

__all__ = ["RULE", "SelectionCallback"]

#: How the kept snapshot is chosen, as ``config.json`` says it.
RULE = "highest validation success, then fewest mean iterations (failures: the budget)"


class SelectionCallback(BaseCallback):
    """Validate every ``every`` calls (env steps of the vector env) and keep the best snapshot.

    Args:
        robot: The selector env's robot (None: ``arms``).
        env_kwargs: The training env's options (the validation env is built alike).
        episodes: Validation tasks (per arm); task ``i`` is ``env.reset(seed=seed + i)``.
        seed: First validation seed (training uses ``seed + 10 000``).
        every: Validate when ``n_calls`` is a multiple of this (and once at the end of training).
        out: Directory of ``best_model.zip`` and ``evaluations.npz``.
        arms: A pool's training arms instead of ``robot`` (each arm's env options and episode
            budget): every arm's ``episodes`` tasks, success and mean iterations over all of
            them (each arm weighs alike).
    """

    def __init__(
        self,
        robot: str | None,
        env_kwargs: dict[str, Any],
        episodes: int,
        seed: int,
        every: int,
        out: str | Path,
        arms: Sequence[tuple[dict[str, Any], int]] = (),
    ) -> None:
        super().__init__(verbose=0)
        self.first_seed, self.episodes = int(seed), int(episodes)
        if robot is not None:
            arms = [({**env_kwargs, "robot": robot}, SELECT_DEFAULTS[robot].max_episode_steps)]
        self._arms = []
        for kwargs, limit in arms:
            env = MethodSelectEnv(**kwargs)
            tasks = held_out_tasks(env, self.episodes, self.first_seed)
            self._arms.append((env, tasks, int(limit)))
        self._every = max(int(every), 1)
        self._out = Path(out)
        self.best_index = -1  # of the kept snapshot, into the history
        self.history: dict[str, list[float]] = {
            "timesteps": [],
            "success": [],
            "mean_iterations": [],
        }

    def _on_step(self) -> bool:
        if self.n_calls % self._every == 0:
            self.validate()
        return True

    def _on_training_end(self) -> None:
        if self.history["timesteps"][-1:] != [self.num_timesteps]:  # the final policy too
            self.validate()

    def _key(self, index: int) -> tuple[float, float]:
        """What is maximised: success, then fewer mean iterations."""
        return self.history["success"][index], -self.history["mean_iterations"][index]

    def kept(self) -> dict[str, Any]:
        """The kept snapshot as ``config.json`` records it (its step, success, iterations)."""
        best = self.best_index
        return {
            "rule": RULE,
            "first_seed": self.first_seed,
            "episodes": self.episodes,
            "arms": len(self._arms),
            "kept_timesteps": int(self.history["timesteps"][best]),
            "success": self.history["success"][best],
            "mean_iterations": self.history["mean_iterations"][best],
        }

    def validate(self) -> tuple[float, float]:
        """Run the current policy on the validation tasks; save it if it is the best so far.

        Returns:
            Its success rate and mean iterations.
        """
        outs = [rollout(env, self.model, tasks, limit) for env, tasks, limit in self._arms]
        success = float(np.mean([out["success"] for out in outs]))
        mean_it = float(np.mean([out["iterations"] for out in outs]))
        for key, value in zip(self.history, (self.num_timesteps, success, mean_it), strict=True):
            self.history[key].append(value)
        self.logger.record("eval/success", success)
        self.logger.record("eval/mean_iterations", mean_it)
        self._out.mkdir(parents=True, exist_ok=True)
        with atomic_path(self._out / "evaluations.npz") as tmp:
            np.savez(
                tmp,
                timesteps=np.array(self.history["timesteps"], dtype=np.int64),
                success=np.array(self.history["success"]),
                mean_iterations=np.array(self.history["mean_iterations"]),
            )
        latest = len(self.history["success"]) - 1
        if self.best_index < 0 or self._key(latest) > self._key(self.best_index):
            self.best_index = latest
            with atomic_path(self._out / "best_model.zip") as tmp:
                self.model.save(str(tmp))
        return success, mean_it
