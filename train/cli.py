"""The ``jacobian-ik`` command line.

It lives in ``train/`` because that folder sits at the top of the dependency chain
(models -> solvers -> envs -> train); each subcommand imports only what it needs, so
``jacobian-ik models`` works without the ``train`` extra.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence

import numpy as np

__all__ = ["build_parser", "format_table", "main"]


def _numeric(cell: str) -> bool:
    try:
        float(str(cell).split()[0])
    except (ValueError, IndexError):
        return False
    return True


def format_table(header: Sequence[str], rows: Sequence[Sequence[str]]) -> str:
    """Fixed-width text table: numeric cells right-aligned, text left-aligned."""
    widths = [max(len(str(c)) for c in col) for col in zip(header, *rows)]
    line = "  ".join(f"{h:<{w}}" for h, w in zip(header, widths))
    out = [line, "  ".join("-" * w for w in widths)]
    out += [
        "  ".join(f"{c:>{w}}" if _numeric(c) else f"{c:<{w}}" for c, w in zip(r, widths))
        for r in rows
    ]
    return "\n".join(out)


def _limits_text(robot) -> str:
    parts = []
    for j in range(robot.n):
        if not robot.limited[j]:
            parts.append("free")
        elif robot.revolute[j]:
            lo, hi = np.rad2deg([robot.lower[j], robot.upper[j]])
            parts.append(f"[{lo:g}, {hi:g}] deg")
        else:
            parts.append(f"[{robot.lower[j]:g}, {robot.upper[j]:g}] m")
    return "; ".join(parts)


def _cmd_models(args: argparse.Namespace) -> int:
    from ..models import ROBOTS, load

    rows = []
    for name, spec in ROBOTS.items():
        robot = load(name)
        joints = "".join("R" if t == "revolute" else "P" for t in spec.joint_types)
        rows.append(
            [
                name,
                str(robot.n),
                joints,
                f"({', '.join(robot.task_names)})",
                f"eq {spec.equation}",
                _limits_text(robot),
            ]
        )
    print(format_table(["robot", "n", "joints", "task", "fk", "joint limits"], rows))
    print("\nfree = no limit in the paper; sampled in [-180, 180] deg.")
    return 0


def _robot_and_q(args: argparse.Namespace):
    from ..models import load

    robot = load(
        args.robot, backend=args.backend, task=args.task if args.robot == "scara" else None
    )
    q = np.array(args.q, dtype=float)
    if q.shape != (robot.n,):
        raise SystemExit(f"error: {args.robot} has {robot.n} joints, got {q.size} values")
    q = np.where(robot.revolute, np.deg2rad(q), q)
    return robot, q


def _task_value_text(robot, x: np.ndarray) -> list[list[str]]:
    rows = []
    for name, val, ang in zip(robot.task_names, x, robot.angular_task):
        rows.append(
            [name, f"{val:.6f}", "rad" if ang else "m", f"{np.rad2deg(val):.3f} deg" if ang else ""]
        )
    return rows


def _joint_header(robot, q: np.ndarray) -> str:
    vals = [f"{np.rad2deg(v):g} deg" if r else f"{v:g} m" for v, r in zip(q, robot.revolute)]
    return f"{robot.name} ({robot.backend}) at q = ({', '.join(vals)})"


def _cmd_fk(args: argparse.Namespace) -> int:
    robot, q = _robot_and_q(args)
    print(_joint_header(robot, q))
    print(format_table(["coord", "value", "unit", ""], _task_value_text(robot, robot.fk(q))))
    return 0


def _cmd_jacobian(args: argparse.Namespace) -> int:
    robot, q = _robot_and_q(args)
    jac = robot.jacobian(q)
    print(_joint_header(robot, q))
    header = ["d/dq"] + [f"q{j + 1} [{'rad' if r else 'm'}]" for j, r in enumerate(robot.revolute)]
    rows = [[name] + [f"{v:+.6f}" for v in jac[i]] for i, name in enumerate(robot.task_names)]
    print(format_table(header, rows))
    m = jac @ jac.T
    print(
        f"\nmanipulability M = J J^T: det = {np.linalg.det(m):.6g}, tr = {np.trace(m):.6g}, "
        f"cond = {np.linalg.cond(m):.4g}"
    )
    return 0


def _add_robot_q(p: argparse.ArgumentParser) -> None:
    p.add_argument("robot", help="planar3, planar4, scara or puma")
    p.add_argument(
        "q", nargs="+", type=float, help="joint values: revolute in degrees, prismatic in metres"
    )
    p.add_argument("--backend", default="analytic", help="analytic (default) or mujoco")
    p.add_argument("--task", default="xzphi", help="SCARA task coordinates: xzphi or xyphi")


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of ``jacobian-ik`` (exposed for tests and docs)."""
    parser = argparse.ArgumentParser(
        prog="jacobian-ik",
        description="Jacobian-based IK methods of Duleba & Opalka: models, solvers, envs.",
    )
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    p = sub.add_parser("models", help="list the robots")
    p.set_defaults(func=_cmd_models)
    p = sub.add_parser("fk", help="forward kinematics at a configuration")
    _add_robot_q(p)
    p.set_defaults(func=_cmd_fk)
    p = sub.add_parser("jacobian", help="Jacobian and manipulability at a configuration")
    _add_robot_q(p)
    p.set_defaults(func=_cmd_jacobian)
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
    p.set_defaults(func=_lazy("jacobian_ik.solvers.paper.reproduce", "run"))

    p = sub.add_parser("evaluate", help="every scripted Jacobian policy on the same reach tasks")
    p.add_argument("--robot", default="puma", help="planar3, planar4, scara or puma")
    p.add_argument("--episodes", type=int, default=200)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--backend", default="analytic", help="analytic or mujoco")
    p.add_argument("--json", dest="json_path", default=None, help="write the table as JSON")
    p.add_argument("--plot", default=None, help="write a bar plot (PNG) here")
    p.add_argument("--video", default=None, help="record one episode per method into DIR")
    p.set_defaults(func=_lazy("jacobian_ik.envs.evaluate", "run"))

    p = sub.add_parser("train", help="train a method selector (SB3) on jacobian_ik/MethodSelect-*")
    p.add_argument("--robot", default="puma", help="planar3, planar4, scara or puma")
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
    p.set_defaults(func=_lazy("jacobian_ik.train.training", "run"))

    p = sub.add_parser(
        "evaluate-selector", help="a trained selector vs every baseline on held-out tasks"
    )
    p.add_argument("--robot", default="puma", help="planar3, planar4, scara or puma")
    p.add_argument("--model", default=None, help="model.zip (default: the shipped model)")
    p.add_argument("--episodes", type=int, default=500)
    p.add_argument("--seed", type=int, default=1_000_000, help="first held-out task seed")
    p.add_argument("--json", dest="json_path", default=None, help="write the table as JSON")
    p.add_argument("--plot", default=None, help="write a bar plot (PNG) here")
    p.set_defaults(func=_lazy("jacobian_ik.train.selector", "run"))
    return parser


def _lazy(module: str, attr: str):
    """A subcommand handler that imports its module only when run."""

    def handler(args: argparse.Namespace) -> int:
        import importlib

        return int(getattr(importlib.import_module(module), attr)(args))

    return handler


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
