"""Every scripted Jacobian policy on the same seeded reach tasks.

``jacobian-ik evaluate`` (:mod:`jacobian_ik.train.commands.evaluate`) prints the table.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from ...models import RobotSpec
from ..common.defaults import DEFAULTS, reach_defaults
from .policy import JacobianPolicy
from .vector import ReachVectorEnv

__all__ = ["POLICIES", "EvalRow", "agent_episodes", "evaluate"]

#: The scripted policies compared: (method, alpha). The approximations use alpha_1 = 2 / tr M of
#: eq 21, the pessimistic value that keeps B positive semi-definite (a descent direction); with
#: a2, a3 and a5 the bounded-step policies stall on most PUMA and SCARA tasks.
POLICIES: tuple[tuple[str, str | None], ...] = (
    ("pinv", None),
    ("adjoint", None),
    ("levenberg", None),
    ("lm", None),
    ("transpose", None),
    ("mlm", None),
    ("approx1", "a1"),
    ("approx2", "a1"),
)


@dataclass(frozen=True)
class EvalRow:
    """Outcome of one scripted policy over the episodes.

    Attributes:
        policy: Method label, e.g. ``"approx1(a3)"``.
        success: Fraction of episodes that reached the goal within the episode limit.
        mean_steps: Mean steps of the successful episodes.
        median_steps: Median steps of the successful episodes.
        final_distance: Mean task distance at the end of the episodes [task units].
        us_per_step: Wall time per env step, policy + env, all episodes stepped as one batch
            (vector wall time / (vector steps * episodes)) [us].
    """

    policy: str
    success: float
    mean_steps: float
    median_steps: float
    final_distance: float
    us_per_step: float


def evaluate(
    robot: str | RobotSpec,
    method: str,
    alpha: str | None = None,
    episodes: int = 200,
    seed: int = 0,
    backend: str = "analytic",
    tolerance: str | float | None = None,
    max_episode_steps: int | None = None,
) -> EvalRow:
    """Run ``episodes`` episodes (task ``i`` from seed ``seed + i``) with one scripted policy
    (joint control; ``tolerance`` and ``max_episode_steps`` default to the robot's). ``robot``
    is a registered name or a spec (an arm loaded from a file, ``backend="mujoco"``)."""
    default = reach_defaults(robot).max_episode_steps
    limit = default if max_episode_steps is None else max_episode_steps
    env = ReachVectorEnv(
        episodes, max_episode_steps=limit, robot=robot, backend=backend, tolerance=tolerance
    )
    policy = JacobianPolicy(env, method, alpha=alpha)
    return _run(env, lambda obs: policy.predict(obs)[0], policy.label, episodes, seed, limit)


def agent_episodes(
    robot: str,
    model: Any,
    label: str,
    env_kwargs: dict[str, Any],
    episodes: int = 200,
    seed: int = 0,
    backend: str = "analytic",
) -> tuple[EvalRow, np.ndarray]:
    """Run ``episodes`` episodes with a trained agent (an SB3 model or a
    :class:`jacobian_ik.train.reach_training.ReachAgent`; deterministic actions) on the env it
    was trained on (``env_kwargs``: control, tolerance, episode length, ...): its row, and the
    success of each episode ``(episodes,)`` bool (for intervals over goals)."""
    kwargs = dict(env_kwargs)
    limit = int(kwargs.pop("max_episode_steps", DEFAULTS[robot].max_episode_steps))
    env = ReachVectorEnv(episodes, max_episode_steps=limit, robot=robot, backend=backend, **kwargs)

    def act(obs: Any) -> np.ndarray:
        return model.predict(obs, deterministic=True)[0]

    return _episodes(env, act, label, episodes, seed, limit)


def _run(
    env: ReachVectorEnv, act: Callable[[Any], np.ndarray], label: str, episodes: int, seed: int,
    limit: int,
) -> EvalRow:  # fmt: skip
    """The episodes of ``env`` (task ``i`` from seed ``seed + i``) under ``act``, one row."""
    return _episodes(env, act, label, episodes, seed, limit)[0]


def _episodes(
    env: ReachVectorEnv, act: Callable[[Any], np.ndarray], label: str, episodes: int, seed: int,
    limit: int,
) -> tuple[EvalRow, np.ndarray]:  # fmt: skip
    """The episodes of ``env`` (task ``i`` from seed ``seed + i``) under ``act``: one row and
    the success of each episode."""
    obs, info = env.reset(seed=seed)
    steps = np.zeros(episodes, dtype=int)
    success = np.zeros(episodes, dtype=bool)
    final = np.array(info["distance"], dtype=float)
    ended = np.zeros(episodes, dtype=bool)
    vector_steps = 0
    start = time.perf_counter()
    for t in range(limit):
        obs, _, term, trunc, info = env.step(act(obs))
        live = ~ended
        vector_steps += 1
        final[live] = info["distance"][live]
        steps[live & (term | trunc)] = t + 1
        success |= term & live
        ended |= term | trunc
        if ended.all():
            break
    seconds = time.perf_counter() - start
    ok = steps[success]
    row = EvalRow(
        policy=label,
        success=float(success.mean()),
        mean_steps=float(ok.mean()) if ok.size else float("nan"),
        median_steps=float(np.median(ok)) if ok.size else float("nan"),
        final_distance=float(final.mean()),
        us_per_step=1e6 * seconds / max(vector_steps * episodes, 1),
    )
    return row, success
