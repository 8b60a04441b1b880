"""``jacobian-ik train-reach``: an RL agent on a reach env (SB3 / sb3-contrib)."""

from __future__ import annotations

import argparse
from pathlib import Path

from ..arguments import before_work, prepare_dir
from ..reach_training import ReachTrainConfig, episode_steps, train_reach, uses_her

__all__ = ["command_line", "run"]


def command_line(config: ReachTrainConfig, out: str) -> str:
    """The ``jacobian-ik train-reach`` command that repeats ``config``, every setting spelled
    out."""
    parts = [
        "jacobian-ik train-reach",
        f"--robot {config.robot}",
        f"--algo {config.algo}",
        "--her" if uses_her(config) else "--no-her",
        f"--control {config.control}",
        f"--controller {config.controller}",
        f"--tolerance {config.tolerance}",
        *([f"--reward {config.reward_type}"] if config.reward_type else []),
        f"--episode-steps {episode_steps(config.robot, config.max_episode_steps)}",
        f"--timesteps {config.timesteps}",
        f"--seed {config.seed}",
        f"--eval-freq {config.eval_freq}",
        f"--eval-episodes {config.eval_episodes}",
        f"--out {out}",
    ]
    return " ".join(parts)


def run(args: argparse.Namespace) -> int:
    """The ``train-reach`` subcommand. Returns 0."""
    import gymnasium as gym

    from ...envs import ENV_IDS
    from ..reach_training import reach_env_kwargs

    with before_work():
        config = _config(args)
        gym.make(ENV_IDS[config.robot], **reach_env_kwargs(config)).close()  # the options
        prepare_dir("--out", args.out)
    config.command = command_line(config, args.out)
    path = train_reach(config, args.out, progress_bar=not args.no_progress)
    print(
        f"trained {config.algo} on {config.robot} ({config.control} control, tolerance "
        f"{config.tolerance}) for {config.timesteps} steps in {config.seconds:.0f} s; model: {path}"
    )
    print(kept_line(Path(args.out)))
    return 0


def kept_line(out: Path) -> str:
    """The kept snapshot's validation success (SB3's ``evaluations.npz`` in ``out``)."""
    from ..reach_grid import validation_curve

    steps, _, kept = validation_curve(out)
    if kept is None:
        return "no validation ran: model.zip is the final policy"
    return (
        f"kept the snapshot with the best mean validation return: validation success "
        f"{100 * kept:.1f} % (evaluated {len(steps)} times)"
    )


def _config(args: argparse.Namespace) -> ReachTrainConfig:
    """The training run of these arguments."""
    return ReachTrainConfig(
        robot=args.robot,
        algo=args.algo,
        her=args.her,
        control=args.control,
        controller=args.controller,
        tolerance=args.tolerance,
        max_episode_steps=episode_steps(args.robot, args.episode_steps),
        reward_type=args.reward,
        timesteps=int(args.timesteps),
        seed=int(args.seed),
        eval_freq=int(args.eval_freq),
        eval_episodes=int(args.eval_episodes),
    )
