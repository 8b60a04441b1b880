"""``jacobian-ik train-reach``: an RL agent on a reach env (SB3 / sb3-contrib)."""

from __future__ import annotations

import argparse
from pathlib import Path

from ..arguments import before_work, prepare_dir
from ..configs import ReachTrainConfig, reach_env_kwargs
from ..reach_training import train_reach

__all__ = ["kept_line", "run"]


def run(args: argparse.Namespace) -> int:
    """The ``train-reach`` subcommand. Returns 0."""
    import gymnasium as gym

    from ...envs import ENV_IDS

    with before_work():
        config = ReachTrainConfig.from_args(args)
        gym.make(ENV_IDS[config.robot], **reach_env_kwargs(config)).close()  # the options
        prepare_dir("--out", args.out)
    config.command = config.command_line(args.out)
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
