"""The computations behind the paper's Tables 1-6 (``jacobian-ik reproduce`` prints them).

Every unstated choice of the paper is a field of a reading dataclass (:class:`StatsReading`
for Tables 2-4, :class:`TaskReading` for Table 6); the defaults are the readings that
reproduce the paper, the alternatives stay available. The README explains each choice.
"""

from __future__ import annotations

import time
from dataclasses import asdict, dataclass, replace
from typing import Any

import numpy as np

from ...models import load
from ..complexity import counted_ops, formula17
from ..methods import get_method
from ..solve import solve
from .measures import (
    Eq15Grid,
    angle_stats,
    descent_check,
    goal_offsets,
    random_nonsingular,
)
from .paper_data import STATS_ROWS, TABLE1, TABLE5

__all__ = [
    "LITERAL_READING",
    "STATS_READINGS",
    "TABLE6_METHODS",
    "TABLE_ROBOT",
    "TASKS",
    "TASK_READINGS",
    "StatsReading",
    "TaskReading",
    "default_readings",
    "descent_study",
    "eq15_angles",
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


def eq15_angles(table: int, reading: StatsReading, seed: int) -> dict[str, np.ndarray]:
    """Eq 15 angles [deg] per row label, shape (configs, goals)."""
    _, _, mm, offsets = _setup(table, reading, seed)
    grid = Eq15Grid(mm, offsets)
    out = {}
    for label, method, alpha in STATS_ROWS:
        b, _ = get_method(method).matrix(mm, alpha=alpha or "a1")
        out[label] = np.rad2deg(grid.angles(b))
    return out


def stats_table(
    table: int,
    seed: int = 0,
    reading: StatsReading | None = None,
    angles: dict[str, np.ndarray] | None = None,
) -> list[dict]:
    """Rows of Table 2, 3 or 4: method label, e_max, e_mean, sigma, pct_over_90 [deg, %].
    ``angles`` are :func:`eq15_angles` of the same table, reading and seed if already known."""
    reading = reading or STATS_READINGS[table]
    rows = []
    angles = eq15_angles(table, reading, seed) if angles is None else angles
    for label, ang in angles.items():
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
    at_q, grid = robot.fk_jacobian(q), Eq15Grid(mm, offsets)
    rows = []
    for label, method, alpha in STATS_ROWS:
        b, _ = get_method(method).matrix(mm, alpha=alpha or "a1")
        ascends = ~descent_check(robot, q, e, b, at_q=at_q)
        a15 = np.rad2deg(grid.angles(b)) > 90
        ta = np.rad2deg(grid.task_angles(b)) > 90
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


def table6(
    readings: dict[int, TaskReading] | None = None, engine: str = "auto"
) -> tuple[list[dict], dict]:
    """Iterations and seconds of Tasks 1-3 for the five methods, and their task trajectories.

    ``engine`` is :func:`solve`'s: the compiled kernel by default (~0.1 s for all fifteen runs,
    ~13 s on the numpy loop), with the same iteration counts (tested).
    """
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
                engine=engine,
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


def default_readings() -> dict[str, dict[int, dict[str, Any]]]:
    """The default readings of Tables 2-4 and Table 6, as plain dicts (for the JSON record)."""
    return {
        "tables234": {t: asdict(r) for t, r in STATS_READINGS.items()},
        "table6": {t: asdict(r) for t, r in TASK_READINGS.items()},
    }
