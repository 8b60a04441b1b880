"""The ``jacobian-ik`` command line: the parser and :func:`main`.

It lives in ``train/`` because that folder sits at the top of the dependency chain
(models -> solvers -> envs -> train). Each subcommand is a module of
:mod:`jacobian_ik.train.commands`, imported only when it runs, so ``jacobian-ik robots`` works
without the ``train`` extra. The training options come from their configs
(:mod:`jacobian_ik.train.configs`), the seeds from :mod:`jacobian_ik.train.splits`. Robot
choices come from the registry :data:`jacobian_ik.models.ROBOTS`.
"""

from __future__ import annotations

import argparse
import importlib
import os
import re
import sys
import traceback
from collections.abc import Callable, Sequence
from typing import Any, NoReturn

from ..models import BACKENDS, DEFAULT_ROBOT, FILE_BACKENDS, ROBOTS
from .arguments import (
    MAX_TASK_DIM,
    bounded_int,
    existing_file,
    finite_float,
    model_file,
    model_path,
    nonnegative_int,
    plot_file,
    positive_float,
    positive_int,
    seed,
    writable_dir,
    writable_file,
)
from .configs import ROBOT_HELP, SWEEP_SHARED, ReachTrainConfig, TrainConfig
from .pools import POOLS
from .runs import package_version
from .splits import DISTILL, SELECTOR_TEST, VALIDATION, Split

__all__ = ["DEFAULT_ROBOT", "REPRODUCE_OUT", "build_parser", "main"]

#: The directory of ``reproduce``'s figures when ``--out`` is not given.
REPRODUCE_OUT = "reproduce_out"

_BACKEND_HELP = (
    f"kinematics backend: {' or '.join(BACKENDS)} (default {BACKENDS[0]}; an arm from --mjcf runs "
    "its compiled chain, or MuJoCo with 'mujoco')"
)
_DEBUG_HELP = "on an error, print the traceback instead of the one-line message"
_EPILOG = (
    "Exit codes: 0 success, 2 usage error (a bad argument, refused before any work), "
    "1 runtime failure, 130 interrupted. Errors are one line on stderr; --debug shows the "
    "traceback. Output directories (--out, --video) are created if missing; an output file's "
    "directory (--json, --plot) must exist. Every output file is written atomically (a "
    "temporary file beside it, then renamed): a failed write leaves the previous file intact."
)
#: Top-level module of an optional dependency -> the extra that installs it.
_EXTRAS = {
    **dict.fromkeys(("stable_baselines3", "torch", "tqdm", "rich", "tensorboard"), "train"),
    "ray": "sweep",
    "scipy": "train",
    "sklearn": "train",
    "sb3_contrib": "train",
    "matplotlib": "plot",
    "moviepy": "video",
}


#: The exit codes of :func:`main`.
EXIT_OK, EXIT_FAILURE, EXIT_USAGE, EXIT_INTERRUPTED = 0, 1, 2, 130
#: The reader of the output closed the pipe (128 + SIGPIPE, as a shell reports a killed process).
EXIT_BROKEN_PIPE = 141

_FILE = "; replaced atomically if it exists; its directory must exist (it is not created)"
_DIR = "; created with its parents if missing"


def _one_line(text: object) -> str:
    """``text`` with its lines joined by ``"; "``: every message of the CLI is one line."""
    return "; ".join(line.strip() for line in str(text).splitlines() if line.strip())


class _Parser(argparse.ArgumentParser):
    """An ArgumentParser whose usage errors are one line: ``<prog>: error: <message>``, exit 2.

    Every argument that starts with ``-`` and a digit, ``-.`` and a digit, ``-inf`` or ``-nan`` is
    a (negative) value, not an option: Python 3.11's argparse takes ``-1e-05`` for an unknown
    option, and ``-inf`` must reach :func:`finite_float` to be refused as non-finite.
    """

    def __init__(self, *args, **kwargs) -> None:
        super().__init__(*args, **kwargs)
        self._negative_number_matcher = re.compile(r"^-(\.?\d|inf|nan)", re.IGNORECASE)

    def error(self, message: str) -> NoReturn:
        self.exit(EXIT_USAGE, f"{self.prog}: error: {_one_line(message)}\n")


def _lazy(module: str, attr: str = "run") -> Callable[[argparse.Namespace], int]:
    """A subcommand handler that imports ``jacobian_ik.train.commands.<module>`` when run."""

    def handler(args: argparse.Namespace) -> int:
        mod = importlib.import_module(f"{__package__}.commands.{module}")
        return int(getattr(mod, attr)(args))

    return handler


class _Formatter(argparse.ArgumentDefaultsHelpFormatter):
    """Every option's default in its help, as ``(default: X)``, except where there is nothing
    to show: flags, ``None`` defaults (their help says what happens) and help that already
    states its default."""

    def _get_help_string(self, action: argparse.Action) -> str:
        text = action.help or ""
        if action.nargs == 0 or action.default is None or "default" in text:
            return text
        return super()._get_help_string(action) or text


def _add_parser(sub, name: str, **kwargs) -> argparse.ArgumentParser:
    """A subcommand parser (defaults shown in ``--help``); ``--debug`` is accepted after the
    command too."""
    kwargs.setdefault("formatter_class", _Formatter)
    p = sub.add_parser(name, **kwargs)
    p.add_argument("--debug", action="store_true", default=argparse.SUPPRESS, help=_DEBUG_HELP)
    return p


def _add_robot_q(p: argparse.ArgumentParser) -> None:
    p.add_argument("robot", choices=list(ROBOTS), metavar="robot", help=ROBOT_HELP)
    p.add_argument(
        "q",
        nargs="+",
        type=finite_float,
        help="joint values (finite): revolute in degrees, prismatic in metres",
    )
    p.add_argument("--backend", default=BACKENDS[0], choices=BACKENDS, help=_BACKEND_HELP)
    p.add_argument(
        "--task",
        default=None,
        help="task coordinates, for a robot with several variants (a wrong name lists them); "
        "default: the robot's first",
    )
    p.add_argument(
        "--no-limits",
        action="store_true",
        help="accept joint values outside the robot's joint limits (refused by default)",
    )


def _from(split: Split) -> str:
    """``seed 500 000 on``: where a split's tasks start, for a help text."""
    return f"seed {split.start:,} on".replace(",", " ")


def _add_robot_option(p: argparse.ArgumentParser) -> None:
    p.add_argument("--robot", default=DEFAULT_ROBOT, choices=list(ROBOTS), help=ROBOT_HELP)


def _add_seed(p: argparse.ArgumentParser, default: int, what: str) -> None:
    p.add_argument("--seed", type=seed, default=default, help=f"{what}, 0 .. 2**32 - 1")


def _add_kinematics(sub) -> None:
    p = _add_parser(sub, "robots", help="list the robots")
    p.set_defaults(func=_lazy("robots", "run_robots"))
    p = _add_parser(sub, "models", help="the same as robots (its former name, kept as an alias)")
    p.set_defaults(func=_lazy("robots", "run_robots"))
    p = _add_parser(
        sub, "methods", help="list the Jacobian methods (solve()'s names, Table 1 cost)"
    )
    p.add_argument(
        "--m",
        type=bounded_int(1, MAX_TASK_DIM),
        default=3,
        help=f"task dimension of the cost, 1 .. {MAX_TASK_DIM} (a full pose)",
    )
    p.set_defaults(func=_lazy("methods"))
    p = _add_parser(sub, "fk", help="forward kinematics at a configuration")
    _add_robot_q(p)
    p.set_defaults(func=_lazy("robots", "run_fk"))
    p = _add_parser(sub, "jacobian", help="Jacobian and manipulability at a configuration")
    _add_robot_q(p)
    p.set_defaults(func=_lazy("robots", "run_jacobian"))


def _add_reproduce(sub) -> None:
    p = _add_parser(sub, "reproduce", help="regenerate the paper's Tables 1-6 and Figs 1-4")
    p.add_argument(
        "--table",
        type=int,
        action="append",
        choices=range(1, 7),
        metavar="1..6",
        help="only this table (repeatable); default all",
    )
    p.add_argument(
        "--out",
        type=writable_dir,
        default=None,
        metavar="DIR",
        help=f"directory for the figures (PNG), default {REPRODUCE_OUT}{_DIR}",
    )
    p.add_argument(
        "--json",
        dest="json_path",
        type=writable_file,
        metavar="FILE",
        help=f"write the numbers here{_FILE}",
    )
    _add_seed(p, 0, "seed of the random configurations")
    p.add_argument("--no-figures", action="store_true", help="skip the figures")
    p.set_defaults(func=_lazy("reproduce"))


def _add_outputs(p: argparse.ArgumentParser, json_help: str) -> None:
    p.add_argument(
        "--json", dest="json_path", type=writable_file, metavar="FILE", help=f"{json_help}{_FILE}"
    )
    p.add_argument(
        "--plot",
        type=plot_file,
        metavar="FILE",
        help=f"write a bar plot here (PNG unless the suffix names another format){_FILE}",
    )


def _add_evaluate(sub) -> None:
    p = _add_parser(sub, "evaluate", help="every scripted Jacobian policy on the same reach tasks")
    _add_robot_option(p)
    p.add_argument("--episodes", type=positive_int, default=200, help="tasks per policy (>= 1)")
    _add_seed(p, 0, "seed of the first task")
    p.add_argument("--backend", default=BACKENDS[0], choices=BACKENDS, help=_BACKEND_HELP)
    _add_outputs(p, "write the table as JSON")
    p.add_argument(
        "--video",
        type=writable_dir,
        metavar="DIR",
        help=f"record one episode per method into DIR{_DIR}; needs moviepy, and "
        "MUJOCO_GL=egl where there is no display",
    )
    _add_arm(
        p,
        "evaluate an arm of an MJCF file instead of --robot (its compiled chain, or "
        "MuJoCo with --backend mujoco; with --site, --task)",
    )
    agent = p.add_mutually_exclusive_group()
    agent.add_argument(
        "--model",
        type=model_file,
        default=None,
        help="add an agent row: a train-reach model.zip (its config.json and vecnormalize.json "
        "beside it); every row then runs at the agent's tolerance and episode length. A model.zip "
        "holds pickles, which can run code: none is unpickled here, but load only models from a "
        "trusted source (docs/security.md)",
    )
    agent.add_argument(
        "--agent", action="store_true", help="add the shipped reach agent of --robot as a row"
    )
    p.set_defaults(func=_lazy("evaluate"))


def _add_train(sub) -> None:
    p = _add_parser(
        sub, "train", help="train a method selector (SB3) on jacobian_ik/MethodSelect-*"
    )
    TrainConfig.add_arguments(p)
    p.add_argument(
        "--out",
        type=writable_dir,
        default="runs/selector",
        metavar="DIR",
        help=f"model, config, logs (default runs/selector){_DIR}",
    )
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.set_defaults(func=_lazy("train"))


def _add_train_reach(sub) -> None:
    p = _add_parser(
        sub,
        "train-reach",
        help="train an RL agent (SB3/sb3-contrib) on jacobian_ik/Reach-*",
    )
    ReachTrainConfig.add_arguments(p)
    p.add_argument(
        "--out", type=writable_dir, default="runs/reach", metavar="DIR", help=f"model, config{_DIR}"
    )
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.set_defaults(func=_lazy("train_reach"))


def _add_robot_and_models(p: argparse.ArgumentParser) -> None:
    """``--robot`` and ``--model`` of ``distill`` (``--robot`` defaults to ``DEFAULT_ROBOT``
    unless the models are a pool's)."""
    p.add_argument(
        "--robot",
        default=None,
        choices=list(ROBOTS),
        help=f"{ROBOT_HELP} (default {DEFAULT_ROBOT}; not with --pool or a pool's model)",
    )
    _add_models(p, "a sweep's DIR/<robot> of seeds (default: the shipped model)")


def _add_arm(group: Any, mjcf_help: str, parser: argparse.ArgumentParser | None = None) -> None:
    """``--mjcf PATH`` (in ``group``: a parser, or a group exclusive with ``--robot``) and the
    ``--site``, ``--task`` it takes (in ``parser``, default ``group``)."""
    group.add_argument("--mjcf", type=existing_file, default=None, metavar="PATH", help=mjcf_help)
    target = group if parser is None else parser
    target.add_argument(
        "--site", default=None, help="--mjcf: the end-effector site (default: its only one)"
    )
    target.add_argument(
        "--task",
        default=None,
        choices=("position", "pose"),
        help="--mjcf: position or full pose (default: position)",
    )


def _add_models(p: argparse.ArgumentParser, dirs: str) -> None:
    p.add_argument(
        "--model",
        type=model_path,
        nargs="+",
        default=None,
        help=f"model.zip files or {dirs}. A model.zip holds pickles, which can run code: none is "
        "unpickled here, but load only models from a trusted source (docs/security.md)",
    )


def _add_evaluate_selector(sub) -> None:
    p = _add_parser(
        sub,
        "evaluate-selector",
        help="a trained selector vs every baseline on held-out tasks (of a robot or any arm)",
        description="A trained selector (the shipped one of --robot, or --model) and every "
        "baseline on the same held-out tasks. --mjcf evaluates an arm of an MJCF file instead: "
        "the shipped universal gate (train/agents/universal/, once shipped; a note says when it "
        "is not) or --model, whose observation must fit the arm. With --robot the universal "
        "gate's rows (universal, universal_distilled) appear beside the robot's own.",
    )
    arm = p.add_mutually_exclusive_group()
    arm.add_argument(
        "--robot",
        default=None,
        choices=list(ROBOTS),
        help=f"{ROBOT_HELP} (default {DEFAULT_ROBOT})",
    )
    _add_arm(
        arm,
        "evaluate an arm of an MJCF file instead of --robot (with --site, --task, --backend)",
        p,
    )
    p.add_argument(
        "--backend",
        default=None,
        choices=FILE_BACKENDS,
        help="--mjcf: the arm's compiled chain or MuJoCo's kinematics (default: chain)",
    )
    _add_models(
        p,
        "a sweep's DIR/<robot> of seeds (default: the shipped model; with --mjcf the "
        "universal gate)",
    )
    p.add_argument("--episodes", type=positive_int, default=500, help="held-out tasks (>= 1)")
    _add_seed(p, SELECTOR_TEST.start, "first held-out task seed")
    p.add_argument(
        "--beam",
        type=nonnegative_int,
        default=64,
        help="beam width of the search row (the ceiling of any gate; 0 leaves it out)",
    )
    _add_outputs(p, "write the table as JSON")
    p.set_defaults(func=_lazy("selector"))


def _add_distill(sub) -> None:
    p = _add_parser(
        sub,
        "distill",
        help="fit a small decision tree to a trained selector (writes distilled.json beside it)",
    )
    _add_robot_and_models(p)
    p.add_argument(
        "--pool",
        default=None,
        choices=list(POOLS),
        help="distil an agent of this pool across its training arms (default model: the "
        "pool's shipped gate; a --model trained on a pool is distilled across it anyway)",
    )
    p.add_argument(
        "--tasks",
        type=positive_int,
        default=1000,
        help=f"tasks to distil on ({_from(DISTILL)}; a pool's: per training arm)",
    )
    p.add_argument(
        "--validation-episodes",
        type=positive_int,
        default=500,
        help=f"validation tasks that choose the tree ({_from(VALIDATION)}; a pool's: per "
        "training arm)",
    )
    p.add_argument("--rounds", type=positive_int, default=3, help="DAgger rounds per tree")
    p.set_defaults(func=_lazy("distill"))


def _add_sweep(sub) -> None:
    p = _add_parser(
        sub, "sweep", help="train every (robot, seed) as a Ray Tune trial (the sweep extra)"
    )
    p.add_argument(
        "--robot",
        action="append",
        choices=list(ROBOTS),
        default=None,
        help="a robot to train (repeatable; default: every robot unless --pool is given)",
    )
    p.add_argument(
        "--pool",
        action="append",
        choices=list(POOLS),
        default=None,
        help="a pool of arms to train one agent across, on the robot-agnostic observation "
        "(repeatable; jacobian_ik.train.pools; --n-envs envs per arm)",
    )
    p.add_argument("--seeds", type=positive_int, default=5, help="seeds 0 .. K-1 per robot")
    p.add_argument(
        "--timesteps",
        type=positive_int,
        default=None,
        help="budget per trial (default: each robot's shipped model's budget)",
    )
    p.add_argument(
        "--out", type=writable_dir, required=True, metavar="DIR", help=f"the sweep's output{_DIR}"
    )
    p.add_argument(
        "--address",
        default=None,
        help="join this Ray cluster: auto or host:port (checked to answer before any work; "
        "default: start Ray here)",
    )
    p.add_argument(
        "--cpus-per-trial", type=positive_float, default=1.0, help="CPUs per trial (default 1)"
    )
    TrainConfig.add_arguments(p, only=SWEEP_SHARED)  # the trials' shared settings
    p.add_argument(
        "--validation-episodes",
        type=positive_int,
        default=200,
        help=f"common validation tasks each trial's model is scored on ({_from(VALIDATION)})",
    )
    p.set_defaults(func=_lazy("sweep"))


def _add_ship(sub) -> None:
    p = _add_parser(
        sub,
        "ship",
        help="copy a sweep's chosen agents (the best seed on validation tasks) into a directory",
    )
    p.add_argument(
        "sweep",
        metavar="SWEEP",
        help="a selector sweep's --out (its sweep.json) or a reach grid's (its grid.json)",
    )
    p.add_argument(
        "--out",
        type=writable_dir,
        default=None,
        metavar="DIR",
        help=f"where the agents go: DIR/<robot>/ (selectors), DIR/reach-<robot>/ (reach agents); "
        f"train/agents updates the shipped ones{_DIR}",
    )
    p.add_argument("--dry-run", action="store_true", help="print the choice, write nothing")
    p.set_defaults(func=_lazy("ship"))


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of ``jacobian-ik`` (exposed for tests and docs)."""
    parser = _Parser(
        prog="jacobian-ik",
        description="Jacobian-based IK methods of Duleba & Opalka: models, solvers, envs.",
        epilog=_EPILOG,
    )
    parser.add_argument("--version", action="version", version=f"%(prog)s {package_version()}")
    parser.add_argument("--debug", action="store_true", help=_DEBUG_HELP)
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    adders = (_add_kinematics, _add_reproduce, _add_evaluate, _add_train, _add_evaluate_selector)
    for add in (*adders, _add_train_reach, _add_distill, _add_sweep, _add_ship):
        add(sub)
    return parser


def _unknown(extra: list[str]) -> str:
    return _one_line(f"unrecognized arguments: {' '.join(extra)}")


def _code(exc: SystemExit) -> int:
    """The exit code argparse asked for (``--help``/``--version`` 0, a usage error 2)."""
    return exc.code if isinstance(exc.code, int) else EXIT_USAGE if exc.code else EXIT_OK


def _fail(args: argparse.Namespace, message: str, code: int) -> int:
    """Report the exception being handled: one line, or its traceback with ``--debug``."""
    if getattr(args, "debug", False):
        traceback.print_exc()
    else:
        print(_one_line(message), file=sys.stderr)
    return code


def _failure_message(exc: Exception) -> str:
    """The one line of a runtime failure (a missing extra named with its install command)."""
    text = f"{type(exc).__name__}: {exc}"
    extra = _EXTRAS.get((getattr(exc, "name", None) or "").split(".")[0])
    if isinstance(exc, ImportError) and extra:
        return f'jacobian-ik: error: {text}; pip install "jacobian-ik[{extra}]"'
    return f"jacobian-ik: error: {text} (--debug shows the traceback)"


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``jacobian-ik`` console script; returns the exit code.

    0 success; 2 a usage error (a bad argument value, checked before any work, or a package
    error the library raised about one); 1 a runtime failure; 130 interrupted (Ctrl-C); 141
    the output's reader closed the pipe (as a process killed by SIGPIPE; nothing printed). Every
    error is one line on stderr (``jacobian-ik [COMMAND]: error: ...``); ``--debug`` prints the
    traceback instead.
    """
    from ..models import JacobianIKError

    parser = build_parser()
    try:
        args, extra = parser.parse_known_args(argv)
        if extra:  # reported by the subcommand, as its other usage errors are
            parser.exit(EXIT_USAGE, f"{parser.prog} {args.command}: error: {_unknown(extra)}\n")
    except SystemExit as exc:  # argparse already printed help, version or the error line
        return _code(exc)
    try:
        code = int(args.func(args))
        sys.stdout.flush()  # (a closed pipe shows here, not in the interpreter's last flush)
        return code
    except BrokenPipeError:  # the reader went away (``jacobian-ik models | head``): say nothing
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())  # (so the interpreter's last flush is quiet too)
        return EXIT_BROKEN_PIPE
    except KeyboardInterrupt:
        return _fail(args, "jacobian-ik: interrupted", EXIT_INTERRUPTED)
    except JacobianIKError as exc:
        return _fail(args, f"jacobian-ik {args.command}: error: {exc}", EXIT_USAGE)
    except Exception as exc:
        return _fail(args, _failure_message(exc), EXIT_FAILURE)


if __name__ == "__main__":
    sys.exit(main())
