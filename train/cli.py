"""The ``jacobian-ik`` command line: the parser and :func:`main`.

It lives in ``train/`` because that folder sits at the top of the dependency chain
(models -> solvers -> envs -> train). Each subcommand is a module of
:mod:`jacobian_ik.train.commands`, imported only when it runs, so ``jacobian-ik models`` works
without the ``train`` extra. Robot choices come from the registry :data:`jacobian_ik.models.ROBOTS`.
"""

from __future__ import annotations

import argparse
import importlib
import sys
from collections.abc import Callable, Sequence

from ..models import BACKENDS, DEFAULT_ROBOT, ROBOTS
from . import __version__

__all__ = ["DEFAULT_ROBOT", "build_parser", "main"]

_ROBOT_HELP = f"{', '.join(list(ROBOTS)[:-1])} or {list(ROBOTS)[-1]}"
_BACKEND_HELP = f"kinematics backend: {' or '.join(BACKENDS)} (default {BACKENDS[0]})"


def _lazy(module: str, attr: str = "run") -> Callable[[argparse.Namespace], int]:
    """A subcommand handler that imports ``jacobian_ik.train.commands.<module>`` when run."""

    def handler(args: argparse.Namespace) -> int:
        mod = importlib.import_module(f"{__package__}.commands.{module}")
        return int(getattr(mod, attr)(args))

    return handler


def _add_robot_q(p: argparse.ArgumentParser) -> None:
    p.add_argument("robot", choices=list(ROBOTS), metavar="robot", help=_ROBOT_HELP)
    p.add_argument(
        "q", nargs="+", type=float, help="joint values: revolute in degrees, prismatic in metres"
    )
    p.add_argument("--backend", default=BACKENDS[0], help=_BACKEND_HELP)
    p.add_argument(
        "--task",
        default=None,
        help="task coordinates, for a robot with several variants (a wrong name lists them); "
        "default: the robot's first",
    )


def _add_robot_option(p: argparse.ArgumentParser) -> None:
    p.add_argument("--robot", default=DEFAULT_ROBOT, choices=list(ROBOTS), help=_ROBOT_HELP)


def _add_kinematics(sub) -> None:
    p = sub.add_parser("models", help="list the robots")
    p.set_defaults(func=_lazy("models", "run_models"))
    p = sub.add_parser("fk", help="forward kinematics at a configuration")
    _add_robot_q(p)
    p.set_defaults(func=_lazy("models", "run_fk"))
    p = sub.add_parser("jacobian", help="Jacobian and manipulability at a configuration")
    _add_robot_q(p)
    p.set_defaults(func=_lazy("models", "run_jacobian"))


def _add_reproduce(sub) -> None:
    p = sub.add_parser("reproduce", help="regenerate the paper's Tables 1-6 and Figs 1-4")
    p.add_argument(
        "--table",
        type=int,
        action="append",
        choices=range(1, 7),
        metavar="1..6",
        help="only this table (repeatable); default all",
    )
    p.add_argument("--out", default="reproduce_out", help="directory for the figures (PNG)")
    p.add_argument("--json", dest="json_path", default=None, help="write the numbers here")
    p.add_argument("--seed", type=int, default=0, help="seed of the random configurations")
    p.add_argument("--no-figures", action="store_true", help="skip the figures")
    p.set_defaults(func=_lazy("reproduce"))


def _add_evaluate(sub) -> None:
    p = sub.add_parser("evaluate", help="every scripted Jacobian policy on the same reach tasks")
    _add_robot_option(p)
    p.add_argument("--episodes", type=int, default=200)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--backend", default=BACKENDS[0], help=_BACKEND_HELP)
    p.add_argument("--json", dest="json_path", default=None, help="write the table as JSON")
    p.add_argument("--plot", default=None, help="write a bar plot (PNG) here")
    p.add_argument("--video", default=None, help="record one episode per method into DIR")
    p.set_defaults(func=_lazy("evaluate"))


def _add_train(sub) -> None:
    p = sub.add_parser("train", help="train a method selector (SB3) on jacobian_ik/MethodSelect-*")
    _add_robot_option(p)
    p.add_argument("--algo", default="ppo", choices=("ppo", "dqn"))
    p.add_argument("--timesteps", type=int, default=300_000)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--out", default="runs/selector", help="directory for model, config, logs")
    p.add_argument("--n-envs", type=int, default=8, help="parallel envs (DummyVecEnv)")
    p.add_argument("--eval-freq", type=int, default=25_000, help="validate every N steps")
    p.add_argument("--eval-episodes", type=int, default=100, help="validation episodes")
    p.add_argument("--cost", default="iterations", choices=("iterations", "flops"))
    p.add_argument("--methods", default=None, help="action set, e.g. transpose,mlm (default)")
    p.add_argument("--step", type=float, default=None, help="task-space step bound h")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.set_defaults(func=_lazy("train"))


def _add_evaluate_selector(sub) -> None:
    p = sub.add_parser(
        "evaluate-selector", help="a trained selector vs every baseline on held-out tasks"
    )
    _add_robot_option(p)
    p.add_argument("--model", default=None, help="model.zip (default: the shipped model)")
    p.add_argument("--episodes", type=int, default=500)
    p.add_argument("--seed", type=int, default=1_000_000, help="first held-out task seed")
    p.add_argument("--json", dest="json_path", default=None, help="write the table as JSON")
    p.add_argument("--plot", default=None, help="write a bar plot (PNG) here")
    p.set_defaults(func=_lazy("selector"))


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of ``jacobian-ik`` (exposed for tests and docs)."""
    parser = argparse.ArgumentParser(
        prog="jacobian-ik",
        description="Jacobian-based IK methods of Duleba & Opalka: models, solvers, envs.",
    )
    parser.add_argument("--version", action="version", version=f"%(prog)s {__version__}")
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    for add in (_add_kinematics, _add_reproduce, _add_evaluate, _add_train, _add_evaluate_selector):
        add(sub)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``jacobian-ik`` console script."""
    from ..models import JacobianIKError

    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return int(args.func(args))
    except JacobianIKError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
