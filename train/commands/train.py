"""``jacobian-ik train``: a method selector trained with Stable-Baselines3."""

from __future__ import annotations

import argparse
from typing import Any

from ..arguments import before_work, prepare_dir
from ..configs import TrainConfig
from ..training import check_config, train

__all__ = ["kept_line", "run"]


def _check_env(config: TrainConfig) -> None:
    """Before any work: the selector env (of every arm of a pool) accepts the options
    (methods, step, cost)."""
    import gymnasium as gym

    from ...envs import SELECT_IDS, MethodSelectEnv
    from ..training import pool_arms

    if config.pool:
        for kwargs, _ in pool_arms(config):
            MethodSelectEnv(**kwargs).close()
        return
    gym.make(SELECT_IDS[str(config.robot)], **config.env_kwargs).close()


def kept_line(validation: dict[str, Any] | None) -> str:
    """The kept snapshot's validation result as ``train`` prints it (``config.validation``)."""
    if not validation or validation.get("success") is None:
        return "no validation ran: model.zip is the final policy"
    arms = int(validation.get("arms", 1))
    per_arm = f" of each of {arms} arms" if arms > 1 else ""
    return (
        f"kept the snapshot of step {validation['kept_timesteps']}: validation success "
        f"{100 * validation['success']:.1f} %, mean iterations "
        f"{validation['mean_iterations']:.1f} on {validation['episodes']} tasks{per_arm} from seed "
        f"{validation['first_seed']}"
    )


def run(args: argparse.Namespace) -> int:
    """The ``train`` subcommand. Returns 0."""
    with before_work():
        config = TrainConfig.from_args(args)
        check_config(config)
        _check_env(config)
        prepare_dir("--out", args.out)
    config.command = config.command_line(args.out)
    path = train(config, args.out, progress_bar=not args.no_progress)
    print(
        f"trained {config.algo} on {config.trained_on} for {config.timesteps} steps in "
        f"{config.seconds:.0f} s; model: {path}"
    )
    print(kept_line(config.validation))
    return 0
