"""``jacobian-ik reproduce``: the paper's Tables 1-6 and Figures 1-4, next to its numbers.

Every unstated choice of the paper is a field of a reading dataclass (:class:`StatsReading`
for Tables 2-4, :class:`TaskReading` for Table 6); the defaults are the readings that
reproduce the paper, the alternatives stay available. The README explains each choice.
"""

from __future__ import annotations

import argparse
import json
import time
from dataclasses import asdict, dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np

from ...models import load
from ..methods import get_method
from ..solve import solve
from .complexity import counted_ops, formula17
from .measures import (
    angle_15,
    angle_stats,
    descent_check,
    goal_offsets,
    random_nonsingular,
    task_angle,
)
from .paper_data import STATS_ROWS, TABLE1, TABLE5, TABLE6, TABLES_234

__all__ = [
    "LITERAL_READING",
    "STATS_READINGS",
    "TASKS",
    "TASK_READINGS",
    "StatsReading",
    "TaskReading",
    "run",
    "stats_table",
    "table1",
    "table5",
    "table6",
]

TABLE_ROBOT = {2: "planar3", 3: "scara", 4: "puma"}


# ---------------------------------------------------------------- Table 1
def table1(ms: tuple[int, ...] = (2, 3, 4, 5, 6)) -> dict[str, Any]:
    """Formula 17 (which Table 1 tabulates) and the counted operations of our implementation."""
    out: dict[str, Any] = {"additions": {}, "multiplications": {}, "counted": {}}
    for method in TABLE1:
        out["additions"][method] = {m: formula17(method, m)[0] for m in ms}
        out["multiplications"][method] = {m: formula17(method, m)[1] for m in ms}
    for method in ("pinv", "pinv_cholesky", "transpose", "mlm", "approx1", "approx2"):
        out["counted"][method] = {m: counted_ops(method, m) for m in ms}
    return out


# ---------------------------------------------------------------- Tables 2-4
@dataclass(frozen=True)
class StatsReading:
    """The unstated choices behind Tables 2-4.

    Attributes:
        configs: Number of random configurations (uniform within the joint limits; free
            revolute joints in [-pi, pi)).
        threshold: Non-singularity threshold: keep configurations with det(M) > threshold
            (SI units). The paper gives none; 0.02 reproduces every table (with 1e-3 Tables 3-4
            miss by 24 and 9 deg; the PUMA's e_max column pins 0.02 to about 2 %).
        task: SCARA task coordinates (``"xzphi"`` eq 19, ``"xyphi"`` eq 23).
        angle_scale: Factor on the SCARA's angular goal offset phi of eq 23. Printed: 1 (phi
            spans [-pi, pi)); 0.2 (= 2R) reproduces Table 3 and is a fitted value.
        aggregate: ``"pooled"`` (statistics over all configuration-goal pairs) or
            ``"per_config"`` (per-configuration statistics averaged over configurations).
    """

    configs: int = 1000
    threshold: float = 0.02
    task: str = "xzphi"
    angle_scale: float = 1.0
    aggregate: str = "pooled"


#: The literal reading (threshold 1e-3, eq 23 unscaled): reproduces Table 2 only.
LITERAL_READING = StatsReading(threshold=1e-3)

#: Default reading per table (the one that reproduces the paper).
STATS_READINGS: dict[int, StatsReading] = {
    2: StatsReading(),
    3: StatsReading(angle_scale=0.2),
    4: StatsReading(),
}


def _setup(table: int, reading: StatsReading, seed: int):
    """(robot, q, M, goal offsets) of Table 2, 3 or 4 under ``reading``."""
    name = TABLE_ROBOT[table]
    robot = load(name, task=reading.task) if name == "scara" else load(name)
    rng = np.random.default_rng(seed)
    q = random_nonsingular(robot, rng, reading.configs, reading.threshold)
    jac = robot.jacobian(q)
    mm = jac @ np.swapaxes(jac, -1, -2)
    return robot, q, mm, goal_offsets(name, angle_scale=reading.angle_scale)


def _angles(table: int, reading: StatsReading, seed: int) -> dict[str, np.ndarray]:
    """Eq 15 angles [deg] per row label, shape (configs, goals)."""
    _, _, mm, offsets = _setup(table, reading, seed)
    out = {}
    for label, method, alpha in STATS_ROWS:
        b, _ = get_method(method).matrix(mm, alpha=alpha or "a1")
        out[label] = np.rad2deg(angle_15(mm[:, None], b[:, None], offsets[None]))
    return out


def stats_table(table: int, seed: int = 0, reading: StatsReading | None = None) -> list[dict]:
    """Rows of Table 2, 3 or 4: method label, e_max, e_mean, sigma, pct_over_90 [deg, %]."""
    reading = reading or STATS_READINGS[table]
    rows = []
    for label, ang in _angles(table, reading, seed).items():
        if reading.aggregate == "pooled":
            st = angle_stats(ang).as_dict()
        else:
            per = [angle_stats(a).as_dict() for a in ang]
            st = {k: float(np.mean([p[k] for p in per])) for k in per[0]}
            st["e_max"] = float(ang.max())
        rows.append({"method": label, **st})
    return rows


def descent_study(table: int, seed: int = 0, configs: int = 200) -> list[dict]:
    """Which measure predicts descent: per method row, the % of (configuration, goal) pairs
    where an actual tiny step ascends, where eq 15 exceeds 90 deg, where the task-space angle
    exceeds 90 deg, and where eq 15 (resp. the task angle) disagrees with the actual step."""
    reading = replace(STATS_READINGS[table], configs=configs)
    robot, q, mm, offsets = _setup(table, reading, seed)
    e = np.broadcast_to(offsets, (q.shape[0], *offsets.shape))
    rows = []
    for label, method, alpha in STATS_ROWS:
        b, _ = get_method(method).matrix(mm, alpha=alpha or "a1")
        ascends = ~descent_check(robot, q, e, b)
        a15 = np.rad2deg(angle_15(mm[:, None], b[:, None], offsets[None])) > 90
        ta = np.rad2deg(task_angle(mm[:, None], b[:, None], offsets[None])) > 90
        rows.append(
            {
                "method": label,
                "pct_ascending": 100 * float(ascends.mean()),
                "pct_eq15_over_90": 100 * float(a15.mean()),
                "pct_task_angle_over_90": 100 * float(ta.mean()),
                "pct_eq15_wrong": 100 * float((a15 != ascends).mean()),
                "pct_task_angle_wrong": 100 * float((ta != ascends).mean()),
            }
        )
    return rows


def _print_descent(table: int, rows: list[dict]) -> None:
    print(f"\nDescent check, {TABLE_ROBOT[table]}: % of pairs (actual tiny step; prediction)")
    print(
        f"{'method':18s} {'ascends':>8s} {'eq15>90':>8s} {'task>90':>8s} "
        f"{'eq15 wrong':>10s} {'task wrong':>10s}"
    )
    for r in rows:
        print(
            f"{r['method']:18s} {r['pct_ascending']:8.2f} {r['pct_eq15_over_90']:8.2f} "
            f"{r['pct_task_angle_over_90']:8.2f} {r['pct_eq15_wrong']:10.2f} "
            f"{r['pct_task_angle_wrong']:10.2f}"
        )


# ---------------------------------------------------------------- Table 5
def table5(count: int = 10_000, seed: int = 0, ms: tuple[int, ...] = (3, 4, 5, 6)) -> list[dict]:
    """Seconds to compute B for ``count`` random positive-definite M, per method and m:
    one matrix per call (``seconds``) and all in one batched call (``batched_seconds``)."""
    rng = np.random.default_rng(seed)
    rows = []
    for m in ms:
        a = rng.normal(size=(count, m, m))
        mm = a @ np.swapaxes(a, -1, -2) + 0.1 * np.eye(m)
        alphas = rng.uniform(0.1, 1.0, count) * 2.0 / np.trace(mm, axis1=-2, axis2=-1)
        timing = {}
        for method in TABLE5:
            meth = get_method(method)
            t0 = time.perf_counter()
            for k in range(count):
                meth.matrix(mm[k], alpha=float(alphas[k]))
            one = time.perf_counter() - t0
            t0 = time.perf_counter()
            meth.matrix(mm, alpha="a1")
            timing[method] = (one, time.perf_counter() - t0)
        for method, (one, batched) in timing.items():
            rows.append(
                {
                    "method": method,
                    "m": m,
                    "seconds": one,
                    "batched_seconds": batched,
                    "ratio_to_pinv": one / timing["pinv"][0],
                    "batched_ratio_to_pinv": batched / timing["pinv"][1],
                    "paper_ratio_to_pinv": TABLE5[method][m] / TABLE5["pinv"][m],
                }
            )
    return rows


# ---------------------------------------------------------------- Table 6
#: The tasks of section 3.2: robot, q0 [deg], goal (angles in deg).
TASKS: dict[int, tuple[str, tuple[float, ...], tuple[float, ...]]] = {
    1: ("planar4", (15.0, -30.0, 45.0, 10.0), (-2.0, -2.0, 90.0)),
    2: ("planar4", (0.0, 20.0, -25.0, 0.0), (3.0, -1.0, -45.0)),
    # the paper prints six joint values for the five-joint arm; the sixth (-97) is dropped
    3: ("puma", (-45.0, -15.0, 25.0, 50.0, -10.0), (0.803, -0.06, 0.018)),
}

TABLE6_METHODS = ("pinv", "transpose", "mlm", "approx1", "approx2")


@dataclass(frozen=True)
class TaskReading:
    """The unstated choices behind Table 6.

    Attributes:
        step: The bound 0.0005 on one step.
        step_space: ``"joint"`` (|dq| <= step) or ``"task"`` (|J dq| <= step).
        tol: The accuracy epsilon = 0.1.
        alpha: The alpha of the approximation methods.
        joint_limits: Enforce the PUMA's joint limits (never reached in Task 3).
        count: ``"configurations"`` reports the number of configurations q_0..q_N visited
            (N + 1, as the paper counts: Tasks 1-2 then match exactly) or ``"steps"`` (N).
    """

    step: float = 0.0005
    step_space: str = "joint"
    tol: float = 0.1
    alpha: str = "a1"
    joint_limits: bool = True
    count: str = "configurations"


TASK_READINGS: dict[int, TaskReading] = {1: TaskReading(), 2: TaskReading(), 3: TaskReading()}


def task_setup(task: int) -> tuple[Any, np.ndarray, np.ndarray]:
    """(robot, q0 [rad], goal) of Task 1, 2 or 3."""
    name, q0_deg, goal = TASKS[task]
    robot = load(name)
    q0 = np.deg2rad(q0_deg)
    x = np.array(goal, dtype=float)
    x[robot.angular_task] = np.deg2rad(x[robot.angular_task])
    return robot, q0, x


def table6(readings: dict[int, TaskReading] | None = None) -> tuple[list[dict], dict]:
    """Iterations and seconds of Tasks 1-3 for the five methods, and their task trajectories."""
    readings = readings or TASK_READINGS
    rows, paths = [], {}
    for task, reading in readings.items():
        robot, q0, goal = task_setup(task)
        for method in TABLE6_METHODS:
            res = solve(
                robot,
                q0,
                goal,
                method,
                alpha=reading.alpha if get_method(method).uses_alpha else None,
                step=reading.step,
                step_space=reading.step_space,
                tol=reading.tol,
                joint_limits=reading.joint_limits,
                record=True,
                backtrack=False,
            )
            rows.append(
                {
                    "task": task,
                    "method": method,
                    "iterations": int(res.iterations) + (reading.count == "configurations"),
                    "steps": int(res.iterations),
                    "seconds": res.seconds,
                    "status": str(res.status),
                }
            )
            assert res.task_trajectory is not None  # record=True
            paths[(task, method)] = res.task_trajectory[: int(res.iterations) + 1]
    return rows, paths


# ---------------------------------------------------------------- printing
def _delta_line(label: str, ours: dict, paper: dict, keys: tuple[str, ...]) -> str:
    cells = []
    for k in keys:
        cells.append(f"{paper[k]:7.1f} {ours[k]:7.1f} {ours[k] - paper[k]:+6.1f}")
    return f"{label:18s} " + " | ".join(cells)


def _print_stats(table: int, rows: list[dict]) -> float:
    keys = ("e_max", "e_mean", "sigma", "pct_over_90")
    print(
        f"\nTable {table}: eq 15 statistics, {TABLE_ROBOT[table]} (each cell: paper, ours, delta)"
    )
    print(f"{'method':18s} " + " | ".join(f"{k:^22s}" for k in keys))
    worst = 0.0
    for row in rows:
        paper = TABLES_234[table][row["method"]]
        print(_delta_line(row["method"], row, paper, keys))
        worst = max(worst, abs(row["e_mean"] - paper["e_mean"]), abs(row["sigma"] - paper["sigma"]))
    print(f"max |delta| over means and sigmas: {worst:.2f} deg")
    return worst


def _print_table1(t1: dict) -> None:
    print("\nTable 1: operations to compute B (formula 17 | paper | counted in our code)")
    ms = sorted(next(iter(t1["additions"].values())))
    for kind, idx in (("additions", 0), ("multiplications", 1)):
        print(f"  {kind}:")
        print(f"  {'method':12s} " + " ".join(f"{'m=' + str(m):>16s}" for m in ms))
        for method in TABLE1:
            cells = []
            for m in ms:
                ours = t1[kind][method][m]
                counted = t1["counted"][method][m][idx]
                cells.append(f"{ours:>5d}|{TABLE1[method][m][idx]:>5d}|{counted:>4d}")
            print(f"  {method:12s} " + " ".join(f"{c:>16s}" for c in cells))
        chol = " ".join(f"{t1['counted']['pinv_cholesky'][m][idx]:>16d}" for m in ms)
        print(f"  {'pinv (chol)':12s} {chol}   (counted; an O(m^3) Cholesky inverse)")


def _print_table5(rows: list[dict]) -> None:
    print("\nTable 5: seconds for 10 000 B; ratio to pinv (paper ratio in brackets)")
    for row in rows:
        print(
            f"  m={row['m']} {row['method']:10s} one-at-a-time {row['seconds']:7.3f} s "
            f"(x{row['ratio_to_pinv']:.2f} [x{row['paper_ratio_to_pinv']:.2f}])   "
            f"batched {row['batched_seconds'] * 1e3:7.2f} ms (x{row['batched_ratio_to_pinv']:.2f})"
        )


def _print_table6(rows: list[dict]) -> float:
    print("\nTable 6: iterations (paper, ours, delta %) and our seconds")
    worst = 0.0
    for row in rows:
        paper = TABLE6[row["task"]][row["method"]][0]
        delta = 100.0 * (row["iterations"] - paper) / paper
        worst = max(worst, abs(delta))
        print(
            f"  task {row['task']} {row['method']:10s} {paper:6d} {row['iterations']:6d} "
            f"{delta:+6.2f} %  {row['seconds']:6.3f} s  {row['status']}"
        )
    return worst


def run(args: argparse.Namespace) -> int:
    """The ``reproduce`` subcommand."""
    t_start = time.perf_counter()
    tables = set(args.table or range(1, 7))
    result: dict[str, Any] = {}
    figures = not getattr(args, "no_figures", False)
    out = Path(args.out)
    if 1 in tables:
        t1 = table1()
        _print_table1(t1)
        result["table1"] = {k: t1[k] for k in ("additions", "multiplications")}
        result["table1_counted"] = {
            meth: {m: {"additions": v[0], "multiplications": v[1]} for m, v in d.items()}
            for meth, d in t1["counted"].items()
        }
    for t in (2, 3, 4):
        if t in tables:
            rows = stats_table(t, seed=args.seed)
            _print_stats(t, rows)
            result[f"table{t}"] = rows
            descent = descent_study(t, seed=args.seed)
            _print_descent(t, descent)
            result.setdefault("descent", {})[TABLE_ROBOT[t]] = descent
    if 5 in tables:
        rows5 = table5(seed=args.seed)
        _print_table5(rows5)
        result["table5"] = rows5
    paths = None
    if 6 in tables:
        rows6, paths = table6()
        _print_table6(rows6)
        result["table6"] = rows6
    if figures:
        from .figures import write_figures

        written = write_figures(out, seed=args.seed, paths=paths)
        print(f"\nfigures: {', '.join(str(p) for p in written)}")
    result["seconds"] = time.perf_counter() - t_start
    result["readings"] = {
        "tables234": {t: asdict(r) for t, r in STATS_READINGS.items()},
        "table6": {t: asdict(r) for t, r in TASK_READINGS.items()},
    }
    if args.json_path:
        Path(args.json_path).write_text(json.dumps(result, indent=2, default=float))
        print(f"wrote {args.json_path}")
    print(f"\nreproduce took {result['seconds']:.1f} s")
    return 0
