"""``jacobian-ik robots`` (alias ``models``), ``fk`` and ``jacobian``: the robots and their
kinematics."""

from __future__ import annotations

import argparse

import numpy as np

from ...models import ROBOTS, InvalidInputError, Robot, load
from ..tables import format_table

__all__ = ["run_fk", "run_jacobian", "run_robots"]


def _limits_text(robot: Robot) -> str:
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


def run_robots(args: argparse.Namespace) -> int:
    """The ``robots`` subcommand (alias ``models``): one row per registered robot. Returns 0."""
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


def _robot_and_q(args: argparse.Namespace) -> tuple[Robot, np.ndarray]:
    """The robot (``--task`` passed on only when given: :func:`load` says which robots take
    one) and q [rad or m] from the degrees / metres on the command line."""
    task = {} if args.task is None else {"task": args.task}
    robot = load(args.robot, backend=args.backend, **task)
    q = np.array(args.q, dtype=float)
    if q.shape != (robot.n,):
        raise InvalidInputError(f"{args.robot} has {robot.n} joints, got {q.size} values")
    if not getattr(args, "no_limits", False):
        _check_limits(robot, q)
    q = np.where(robot.revolute, np.deg2rad(q), q)
    return robot, q


def _check_limits(robot: Robot, q: np.ndarray) -> None:
    """Refuse a joint value (degrees or metres, as typed) outside its joint's limits, naming the
    joint and its range (``--no-limits`` skips this)."""
    for j in range(robot.n):
        if not robot.limited[j]:
            continue
        lo, hi = robot.lower[j], robot.upper[j]
        if robot.revolute[j]:
            lo, hi = np.rad2deg([lo, hi])
        # the limits as printed (rounded to 1e-9 of their unit) are accepted
        if not lo - 1e-9 * max(1.0, abs(lo)) <= q[j] <= hi + 1e-9 * max(1.0, abs(hi)):
            unit = "deg" if robot.revolute[j] else "m"
            raise InvalidInputError(
                f"joint {j + 1} ({_joint_name(robot, j)}) = {q[j]:g} {unit} is outside its "
                f"limits [{lo:g}, {hi:g}] {unit}; --no-limits evaluates it anyway"
            )


def _joint_name(robot: Robot, j: int) -> str:
    joints = robot.spec.joints
    return joints[j] if j < len(joints) else f"q{j + 1}"


def _task_value_rows(robot: Robot, x: np.ndarray) -> list[list[str]]:
    rows = []
    for name, val, ang in zip(robot.task_names, x, robot.angular_task):
        rows.append(
            [name, f"{val:.6f}", "rad" if ang else "m", f"{np.rad2deg(val):.3f} deg" if ang else ""]
        )
    return rows


def _joint_header(robot: Robot, q: np.ndarray) -> str:
    vals = [f"{np.rad2deg(v):g} deg" if r else f"{v:g} m" for v, r in zip(q, robot.revolute)]
    return f"{robot.name} ({robot.backend}) at q = ({', '.join(vals)})"


def run_fk(args: argparse.Namespace) -> int:
    """The ``fk`` subcommand: the task coordinates at q. Returns 0."""
    robot, q = _robot_and_q(args)
    print(_joint_header(robot, q))
    print(format_table(["coord", "value", "unit", ""], _task_value_rows(robot, robot.fk(q))))
    return 0


def run_jacobian(args: argparse.Namespace) -> int:
    """The ``jacobian`` subcommand: J(q) and the manipulability M = J J^T. Returns 0."""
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
