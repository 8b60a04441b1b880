"""The selector's RL algorithms: their names, their SB3 classes and the settings they train with.

Shared by training (:mod:`jacobian_ik.train.training`), loading (:mod:`jacobian_ik.train.rollout`)
and the configs' command lines (:mod:`jacobian_ik.train.configs`); it imports nothing of train/.
"""

from __future__ import annotations

from typing import Any, Protocol

from ..models import InvalidInputError

__all__ = [
    "ALGOS",
    "DQN_KWARGS",
    "PPO_KWARGS",
    "VEC_ENVS",
    "SelectorRun",
    "algo_class",
    "algo_kwargs",
]

#: The algorithms of ``train``.
ALGOS = ("ppo", "dqn")

#: How the training envs are vectorised: the native vector env (default) or SB3's DummyVecEnv.
VEC_ENVS = ("native", "dummy")

#: PPO settings used for the shipped models (SB3 defaults except where noted).
PPO_KWARGS: dict[str, Any] = {
    "n_steps": 256,  # x 8 envs = 2048 per update, SB3's default batch of experience
    "batch_size": 256,
    "gamma": 0.995,  # episodes last 10-300 steps; a per-step cost needs a long horizon
    "ent_coef": 0.01,
    # chosen per robot on the common validation tasks (docs/selector.md); a robot's own is its
    # SelectDefaults.learning_rate
    "learning_rate": 1e-4,
    "policy_kwargs": {"net_arch": [64, 64]},
}

DQN_KWARGS: dict[str, Any] = {
    "learning_starts": 2_000,
    "buffer_size": 100_000,
    "exploration_fraction": 0.2,
    "gamma": 0.995,
    "target_update_interval": 2_000,
    "train_freq": 4,
    "policy_kwargs": {"net_arch": [64, 64]},
}


def algo_class(algo: str) -> Any:
    """The SB3 (or sb3-contrib, for TQC) class of an algorithm name of ``train`` or
    ``train-reach``; InvalidInputError for another name."""
    import stable_baselines3 as sb3

    if algo == "tqc":
        from sb3_contrib import TQC

        return TQC
    classes = {"ppo": sb3.PPO, "dqn": sb3.DQN, "sac": sb3.SAC, "td3": sb3.TD3}
    if algo not in classes:
        known = ", ".join([*classes, "tqc"])
        raise InvalidInputError(f"unknown algo {algo!r}; known: {known}")
    return classes[algo]


class SelectorRun(Protocol):
    """What :func:`algo_kwargs` reads of a run (a ``TrainConfig``)."""

    robot: str | None
    algo: str
    n_envs: int
    algo_kwargs: dict[str, Any]


def algo_kwargs(config: SelectorRun) -> dict[str, Any]:
    """The algorithm's settings for ``config``: its defaults (PPO's with the robot's own learning
    rate, ``SelectDefaults.learning_rate``, where it has one) updated by ``config.algo_kwargs``;
    PPO's batch <= one rollout."""
    from ..envs import SELECT_DEFAULTS

    defaults = dict(PPO_KWARGS if config.algo == "ppo" else DQN_KWARGS)
    select = SELECT_DEFAULTS.get(config.robot) if config.robot is not None else None
    if config.algo == "ppo" and select is not None and select.learning_rate is not None:
        defaults["learning_rate"] = select.learning_rate
    kwargs = {**defaults, **config.algo_kwargs}
    if config.algo == "ppo":
        kwargs["batch_size"] = min(kwargs["batch_size"], kwargs["n_steps"] * config.n_envs)
    return kwargs
