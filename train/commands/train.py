"""``jacobian-ik train``: a method selector trained with Stable-Baselines3."""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

from ..arguments import before_work, prepare_dir
from ..training import TrainConfig, algo_kwargs, train

__all__ = ["command_line", "config_from_args", "run"]


def command_line(config: TrainConfig, out: str | Path) -> str:
    """The ``jacobian-ik train`` command that repeats ``config``, every setting spelled out."""
    parts = [
        "jacobian-ik train",
        f"--robot {config.robot}",
        f"--algo {config.algo}",
        f"--timesteps {config.timesteps}",
        f"--seed {config.seed}",
        f"--n-envs {config.n_envs}",
        f"--eval-freq {config.eval_freq}",
        f"--eval-episodes {config.eval_episodes}",
    ]
    learning_rate = algo_kwargs(config).get("learning_rate")
    if learning_rate is not None:
        parts.append(f"--learning-rate {learning_rate:g}")
    if config.vec_env != "native":
        parts.append(f"--vec-env {config.vec_env}")
    kw = config.env_kwargs
    if "cost" in kw:
        parts.append(f"--cost {kw['cost']}")
    if "methods" in kw:
        parts.append(f"--methods {','.join(kw['methods'])}")
    if "step" in kw:
        parts.append(f"--step {kw['step']}")
    parts.append(f"--out {out}")
    return " ".join(parts)


def _env_kwargs(args: argparse.Namespace) -> dict[str, Any]:
    """The selector env options given on the command line (the env's defaults left out)."""
    env_kwargs: dict[str, Any] = {}
    if args.cost != "iterations":
        env_kwargs["cost"] = args.cost
    if args.methods is not None:  # checked by arguments.method_names: never empty
        env_kwargs["methods"] = list(args.methods.split(","))
    if args.step is not None:
        env_kwargs["step"] = args.step
    return env_kwargs


def _check_env(robot: str, env_kwargs: dict[str, Any]) -> None:
    """Before any work: the selector env accepts the options (methods, step, cost)."""
    import gymnasium as gym

    from ...envs import SELECT_IDS

    gym.make(SELECT_IDS[robot], **env_kwargs).close()


def config_from_args(args: argparse.Namespace) -> TrainConfig:
    """The training run that ``jacobian-ik train`` with these arguments makes."""
    config = TrainConfig(
        robot=args.robot,
        algo=args.algo,
        timesteps=int(args.timesteps),
        seed=int(args.seed),
        n_envs=int(args.n_envs),
        eval_freq=int(args.eval_freq),
        eval_episodes=int(args.eval_episodes),
        vec_env=args.vec_env,
        env_kwargs=_env_kwargs(args),
    )
    if args.learning_rate is not None:
        config.algo_kwargs["learning_rate"] = float(args.learning_rate)
    return config


def kept_line(validation: dict[str, Any] | None) -> str:
    """The kept snapshot's validation result as ``train`` prints it (``config.validation``)."""
    if not validation or validation.get("success") is None:
        return "no validation ran: model.zip is the final policy"
    return (
        f"kept the snapshot of step {validation['kept_timesteps']}: validation success "
        f"{100 * validation['success']:.1f} %, mean iterations "
        f"{validation['mean_iterations']:.1f} on {validation['episodes']} tasks from seed "
        f"{validation['first_seed']}"
    )


def run(args: argparse.Namespace) -> int:
    """The ``train`` subcommand. Returns 0."""
    with before_work():
        config = config_from_args(args)
        _check_env(config.robot, config.env_kwargs)
        prepare_dir("--out", args.out)
    config.command = command_line(config, args.out)
    path = train(config, args.out, progress_bar=not args.no_progress)
    print(
        f"trained {config.algo} on {config.robot} for {config.timesteps} steps in "
        f"{config.seconds:.0f} s; model: {path}"
    )
    print(kept_line(config.validation))
    return 0
