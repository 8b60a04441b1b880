"""Our solver next to peer IK libraries on the same PUMA-positional tasks, plus env throughput.

Not a test. Run in a venv with the peers installed (roboticstoolbox-python, pin, ikpy, mink with
daqp, imageio for Reacher-v5; the ``bench`` extra where pyproject has it)::

    python benchmarks/peers.py [--tasks 1000] [--seed 0] [--json out.json] [--skip PEER ...]
                               [--env-seconds 1.0] [--rounds 5] [--no-reproduce]

Protocol
--------
* Tasks: ``rng = numpy.random.default_rng(seed)``; ``q0 = robot.random_q(rng, N)`` (uniform within
  the joint limits), then ``goal = robot.fk(robot.random_q(rng, N))``, so every goal is reachable
  from some configuration within the limits. The robot is the 5-joint positional PUMA
  (``load("puma")``, task = end-effector position). Every solver gets the same ``(q0, goal)``.
* Tolerance: ``|fk(q) - goal| <= 1e-6`` m (Euclidean norm). Each peer is configured so that its
  own stopping test means this (rtb's ``tol`` bounds ``0.5 e^T e``, so it gets ``0.5e-12``).
* Independent check: every final ``q`` is re-evaluated with OUR ``robot.fk``. A success needs
  ``|robot.fk(q) - goal| <= 1e-6 + 1e-9`` AND ``q`` within the joint limits (slack 1e-9 rad).
  ``pos %`` ignores the limits; ``viol`` counts final configurations outside the limits (several
  peers do not enforce them) and ``max viol`` is the largest excess [rad].
* Models: before solving, each peer's forward kinematics is compared with ``robot.fk`` on 200
  random configurations; a peer whose model differs by more than 1e-9 m is not run.
* Timing: ``time.perf_counter`` around each call; each solver is first warmed up on a few tasks
  (JIT compilation, first-call and import costs are excluded; the batched rows are warmed up
  with one call on the whole batch). ``solves/s`` = tasks / total wall time of the timed calls.
  For the batched rows, one call solves all tasks: the per-solve time is total / N, so its median
  and p95 are that same number, and the total is the median of 3 calls.
* Iterations: as each solver reports them (ours: updates applied; rtb: LM iterations summed over
  its searches; pinocchio and mink: our loop's updates; ikpy: not exposed).
* Ours: ``solve(robot, q0[i], goal[i], tol=1e-6)`` per task and ``solve(robot, q0, goal,
  tol=1e-6)`` once for all tasks, defaults otherwise; where numba is installed (``solve``'s
  ``engine="auto"`` then compiles), also the batched numpy reference (``engine="numpy"``).
* Peers (their public APIs only; nothing of theirs is copied into the package):
  roboticstoolbox-python ``ETS.ik_LM`` (C++, Chan damping) on a DH model; pinocchio's CLIK loop
  (damped least squares, as its ``examples/inverse-kinematics-3d.py``) on its MJCF import of
  ``puma.xml``; ikpy ``Chain.inverse_kinematics`` (scipy ``least_squares`` with the joint bounds)
  on a chain built with its Link API; mink ``solve_ik`` (a QP with ``ConfigurationLimit``) on the
  MuJoCo model. A peer that is not installed is listed as such and skipped.
* Envs: steps/s of ``jacobian_ik/Reach-Puma-v0`` (single env through ``gym.make``, and the native
  vector env at 1, 64 and 1024 envs) next to Gymnasium's ``Reacher-v5``, using the functions of
  ``benchmarks/bench_envs.py``.
* The alternating protocol (``benchmarks/bench_solve.py``; ``--rounds``, 0 skips it): ``--rounds``
  alternating rounds of ours with one thread (median of 15 batched calls with
  ``restarts=20``), ours with two (median of 15) and rtb's default ``ik_LM`` (median of 3 runs
  over all tasks), quiet and then next to one competing busy loop; the ratios' median and
  minimum over the rounds, and whether each speed target is met.
* ``reproduce`` (``--no-reproduce`` skips it): wall time of ``jacobian-ik reproduce`` (all
  tables and figures) in a subprocess, run twice (the second is the warm time), and the Table 5
  ratios it measured.

Absolute numbers depend on the machine and on its load (the load average is printed); compare
rows of one run.
"""

from __future__ import annotations

import argparse
import importlib.metadata
import json
import os
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from adapters import Variant, ikpy, mink, pinocchio, rtb

from jacobian_ik.models import Robot, load
from jacobian_ik.models.atomic import atomic_write_text
from jacobian_ik.solvers import solve

TOL = 1e-6  #: position tolerance [m]
POS_SLACK = 1e-9  #: slack on TOL when counting a success [m]
LIMIT_SLACK = 1e-9  #: slack on the joint limits when counting a success [rad]
MODEL_TOL = 1e-9  #: largest accepted FK difference between a peer's model and ours [m]
WARMUP = 5  #: tasks solved before timing
BATCH_REPEATS = 15  #: timed calls of the batched rows (the median is reported)
RESTARTS = 20  #: random restarts of our "restarts" rows (rtb's default allows 100 searches)
CAP = 1000  #: iteration cap of the loops written here (pinocchio CLIK, mink)

PEERS = ("ours-single", "ours-batched", "rtb", "pinocchio", "ikpy", "mink", "envs")
DISTRIBUTIONS = (
    "jacobian-ik",
    "numpy",
    "numba",
    "mujoco",
    "gymnasium",
    "scipy",
    "roboticstoolbox-python",
    "spatialmath-python",
    "pin",
    "ikpy",
    "mink",
    "qpsolvers",
    "daqp",
)


@dataclass
class Row:
    """One line of the results table."""

    solver: str
    status: str = "ok"  # "ok", "not installed", "model mismatch", "error: ..."
    note: str = ""
    tasks: int = 0
    seconds: float = float("nan")
    solves_per_s: float = float("nan")
    median_ms: float = float("nan")
    p95_ms: float = float("nan")
    success_pct: float = float("nan")
    pos_pct: float = float("nan")
    limit_violations: int = 0
    max_violation: float = 0.0
    mean_iter: float | None = None
    median_iter: float | None = None
    model_err: float | None = None
    ratio_batched: float | None = None
    ratio_single: float | None = None
    extra: dict[str, Any] = field(default_factory=dict)


# ------------------------------------------------------------------------------ tasks, checks
def make_tasks(robot: Robot, count: int, seed: int) -> tuple[np.ndarray, np.ndarray]:
    """``count`` starts uniform within the limits and reachable goals (FK of other such q)."""
    rng = np.random.default_rng(seed)
    q0 = robot.random_q(rng, count)
    goal = robot.fk(robot.random_q(rng, count))
    return q0, goal


def score(robot: Robot, row: Row, q: np.ndarray, goal: np.ndarray) -> None:
    """Fill the success columns of ``row`` from final configurations, with our FK."""
    err = np.linalg.norm(robot.fk(q) - goal, axis=-1)
    excess = np.maximum(robot.lower - q, q - robot.upper)
    excess = np.where(robot.limited, excess, -np.inf).max(axis=-1)
    pos_ok = err <= TOL + POS_SLACK
    in_limits = excess <= LIMIT_SLACK
    row.success_pct = 100.0 * float(np.mean(pos_ok & in_limits))
    row.pos_pct = 100.0 * float(np.mean(pos_ok))
    row.limit_violations = int(np.sum(~in_limits))
    row.max_violation = float(max(excess.max(), 0.0))
    row.extra["median_final_error"] = float(np.median(err))


def model_error(robot: Robot, fk: Callable[[np.ndarray], np.ndarray]) -> float:
    """Largest distance between a peer model's FK and ours over 200 random configurations."""
    qs = robot.random_q(np.random.default_rng(12345), 200)
    return max(float(np.linalg.norm(np.asarray(fk(q)) - robot.fk(q))) for q in qs)


def _fill_iterations(row: Row, iterations: list[int | None]) -> None:
    if iterations and all(i is not None for i in iterations):
        its = np.asarray(iterations, dtype=float)
        row.mean_iter, row.median_iter = float(its.mean()), float(np.median(its))


def run_variant(robot: Robot, variant: Variant, q0: np.ndarray, goal: np.ndarray) -> Row:
    """Check the model, warm up, then time ``variant`` task by task."""
    row = Row(variant.name, note=variant.note, tasks=len(q0))
    row.model_err = model_error(robot, variant.fk)
    if row.model_err > MODEL_TOL:
        row.status = "model mismatch"
        return row
    for i in range(min(WARMUP, len(q0))):
        variant.solve_one(q0[i], goal[i])
    times, qs, iterations = [], [], []
    for i in range(len(q0)):
        t0 = time.perf_counter()
        q, it = variant.solve_one(q0[i], goal[i])
        times.append(time.perf_counter() - t0)
        qs.append(np.asarray(q, dtype=float))
        iterations.append(it)
    t = np.asarray(times)
    row.seconds = float(t.sum())
    row.solves_per_s = len(q0) / row.seconds
    row.median_ms, row.p95_ms = (float(v) * 1e3 for v in np.quantile(t, [0.5, 0.95]))
    _fill_iterations(row, iterations)
    score(robot, row, np.stack(qs), goal)
    return row


# ------------------------------------------------------------------------------ ours
def ours_rows(robot: Robot, q0: np.ndarray, goal: np.ndarray, skip: set[str]) -> list[Row]:
    """Ours one task per call and all tasks in one batched call, defaults but ``tol``."""
    rows = []
    engine = "numba" if _has("numba") else "numpy"
    if "ours-single" not in skip:

        def one(q: np.ndarray, g: np.ndarray) -> tuple[np.ndarray, int | None]:
            res = solve(robot, q, g, tol=TOL)
            return res.q, int(res.iterations)

        variant = Variant("ours single", one, robot.fk, f"solve() per task, defaults ({engine})")
        rows.append(run_variant(robot, variant, q0, goal))

        def one_restarts(q: np.ndarray, g: np.ndarray) -> tuple[np.ndarray, int | None]:
            res = solve(robot, q, g, tol=TOL, restarts=RESTARTS, seed=0)
            return res.q, int(res.iterations)

        variant = Variant(
            f"ours single, restarts={RESTARTS}",
            one_restarts,
            robot.fk,
            f"solve(..., restarts={RESTARTS}) per task ({engine}): random restarts (as rtb)",
        )
        rows.append(run_variant(robot, variant, q0, goal))
    if "ours-batched" not in skip:
        rows.append(ours_batched(robot, q0, goal, {}, f"one solve() call, defaults ({engine})"))
        rows.append(
            ours_batched(
                robot,
                q0,
                goal,
                {"restarts": RESTARTS, "seed": 0},
                f"one solve(..., restarts={RESTARTS}) call ({engine})",
            )
        )
        if _has("numba"):
            # the numpy reference path, for scale (cheap); only where solve() has `engine`
            try:
                rows.append(
                    ours_batched(
                        robot, q0, goal, {"engine": "numpy"}, "one solve() call, numpy engine"
                    )
                )
            except TypeError:
                pass
    return rows


def ours_batched(
    robot: Robot, q0: np.ndarray, goal: np.ndarray, kwargs: dict[str, Any], note: str
) -> Row:
    """All tasks in one ``solve`` call; per-solve time = total / N.

    The warm-up is one untimed call on the whole batch (the batch size can select another
    compiled kernel, e.g. a parallel one); the time is the median of ``BATCH_REPEATS`` calls.
    """
    name = "ours batched" + (f" ({kwargs['engine']})" if "engine" in kwargs else "")
    if "restarts" in kwargs:
        name += f", restarts={kwargs['restarts']}"
    note += f"; per-solve = total/N, median of {BATCH_REPEATS} calls"
    row = Row(name, note=note, tasks=len(q0), model_err=0.0)
    solve(robot, q0, goal, tol=TOL, **kwargs)  # warm-up (JIT, kernel selection)
    seconds = []
    for _ in range(BATCH_REPEATS):
        t0 = time.perf_counter()
        res = solve(robot, q0, goal, tol=TOL, **kwargs)
        seconds.append(time.perf_counter() - t0)
    row.seconds = float(np.median(seconds))
    row.solves_per_s = len(q0) / row.seconds
    row.median_ms = row.p95_ms = 1e3 * row.seconds / len(q0)
    _fill_iterations(row, [int(i) for i in res.iterations])
    score(robot, row, res.q, goal)
    statuses, counts = np.unique(res.status, return_counts=True)
    row.extra["statuses"] = {str(s): int(c) for s, c in zip(statuses, counts)}
    return row


# ------------------------------------------------------------------------------ peers
#: Each peer's distribution and its adapter's configured solvers (``benchmarks/adapters/``).
PEER_VARIANTS: dict[str, tuple[str, Callable[[Robot], list[Variant]]]] = {
    "rtb": ("roboticstoolbox-python", lambda robot: rtb.puma_variants(robot, TOL)),
    "pinocchio": ("pin", lambda robot: pinocchio.puma_variants(robot, TOL, CAP)),
    "ikpy": ("ikpy", ikpy.puma_variants),
    "mink": ("mink", lambda robot: mink.puma_variants(robot, TOL, CAP)),
}


def peer_rows(robot: Robot, q0: np.ndarray, goal: np.ndarray, skip: set[str]) -> list[Row]:
    """Every installed peer's variants; a missing peer gives a "not installed" row."""
    rows = []
    for key, (dist, build) in PEER_VARIANTS.items():
        if key in skip:
            continue
        try:
            variants = build(robot)
        except ImportError as exc:
            rows.append(Row(f"{key}", status="not installed", note=f"{dist}: {exc}"))
            continue
        for variant in variants:
            print(f"  running {variant.name} ...", file=sys.stderr, flush=True)
            try:
                rows.append(run_variant(robot, variant, q0, goal))
            except Exception as exc:  # a peer failing must not stop the others
                rows.append(Row(variant.name, status=f"error: {exc!r}", note=variant.note))
    return rows


# ------------------------------------------------------------------------------ envs
def env_rows(seconds: float) -> list[dict[str, Any]]:
    """Steps/s of the PUMA reach env (single, vector 1/64/1024) and of Reacher-v5."""
    sys.path.insert(0, str(Path(__file__).resolve().parent))
    from bench_envs import single_rate, vector_rate

    env_id = "jacobian_ik/Reach-Puma-v0"
    rows: list[dict[str, Any]] = []
    try:
        reacher: float | None = single_rate("Reacher-v5", seconds)
        rows.append({"env": "Reacher-v5", "mode": "single", "steps_per_s": reacher})
    except Exception as exc:  # e.g. imageio missing (gymnasium[mujoco])
        reacher = None
        rows.append({"env": "Reacher-v5", "mode": "single", "error": repr(exc)})
    rows.append({"env": env_id, "mode": "single", "steps_per_s": single_rate(env_id, seconds)})
    for k in (1, 64, 1024):
        rate = vector_rate(env_id, k, seconds)
        rows.append({"env": env_id, "mode": f"vector {k}", "steps_per_s": rate})
    for r in rows:
        if reacher and "steps_per_s" in r:
            r["ratio_to_reacher"] = r["steps_per_s"] / reacher
    return rows


# ------------------------------------------------------------------------------ reproduce
def reproduce_timing(seed: int) -> dict[str, Any]:
    """Wall time of ``jacobian-ik reproduce`` (all tables and figures) in a subprocess, run
    twice: the first run fills numba's cache if it is cold, the second is the warm time
    (the first-run target); its Table 5 ratios."""
    exe = Path(sys.executable).with_name("jacobian-ik")
    cmd = [str(exe)] if exe.exists() else [sys.executable, "-m", "jacobian_ik"]
    result: dict[str, Any] = {"command": " ".join([*cmd, "reproduce"]), "runs_s": []}
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "reproduce.json"
        argv = [*cmd, "reproduce", "--seed", str(seed), "--json", str(out), "--out", "figures"]
        for _ in range(2):
            t0 = time.perf_counter()
            proc = subprocess.run(argv, cwd=tmp, capture_output=True, text=True, check=False)
            result["runs_s"].append(time.perf_counter() - t0)
            result["returncode"] = proc.returncode
            if proc.returncode != 0:
                result["stderr"] = proc.stderr[-2000:]
                break
        result["seconds"] = result["runs_s"][-1]
        if proc.returncode == 0 and out.exists():
            result["table5"] = json.loads(out.read_text()).get("table5")
    return result


# ------------------------------------------------------------------------------ output
def _has(dist: str) -> bool:
    try:
        importlib.metadata.version(dist)
    except importlib.metadata.PackageNotFoundError:
        return False
    return True


def versions() -> dict[str, str]:
    """Installed versions of the package, its stack and the peers."""
    out = {}
    for dist in DISTRIBUTIONS:
        try:
            out[dist] = importlib.metadata.version(dist)
        except importlib.metadata.PackageNotFoundError:
            out[dist] = "not installed"
    return out


def _finite(obj: Any) -> Any:
    """``obj`` with NaN/inf floats as None and tuples as lists, for strict JSON."""
    if isinstance(obj, dict):
        return {k: _finite(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_finite(v) for v in obj]
    if isinstance(obj, (float, np.floating)):
        return float(obj) if np.isfinite(obj) else None
    if isinstance(obj, np.integer):
        return int(obj)
    return obj


def _fmt(value: float | None, spec: str, width: int) -> str:
    if value is None or not np.isfinite(value):
        return f"{'-':>{width}}"
    return f"{value:>{width}{spec}}"


def print_table(rows: list[Row]) -> None:
    """The results table, then one note per row."""
    head = (
        f"{'solver':<29}{'solves/s':>10}{'med ms':>9}{'p95 ms':>9}{'succ %':>8}{'pos %':>8}"
        f"{'viol':>6}{'max viol':>10}{'mean it':>9}{'med it':>8}{'x batch':>9}{'x single':>9}"
    )
    print(head)
    print("-" * len(head))
    for r in rows:
        if r.status != "ok":
            print(f"{r.solver:<29}{r.status}")
            continue
        print(
            f"{r.solver:<29}{_fmt(r.solves_per_s, ',.0f', 10)}{_fmt(r.median_ms, '.3f', 9)}"
            f"{_fmt(r.p95_ms, '.3f', 9)}{_fmt(r.success_pct, '.1f', 8)}{_fmt(r.pos_pct, '.1f', 8)}"
            f"{r.limit_violations:>6d}{_fmt(r.max_violation, '.1e', 10)}"
            f"{_fmt(r.mean_iter, '.1f', 9)}{_fmt(r.median_iter, '.0f', 8)}"
            f"{_fmt(r.ratio_batched, '.3f', 9)}{_fmt(r.ratio_single, '.3f', 9)}"
        )
    print()
    for r in rows:
        extra = f" statuses {r.extra['statuses']}" if "statuses" in r.extra else ""
        ours = r.solver.startswith("ours")
        model = "" if r.model_err is None or ours else f" [model vs our FK: {r.model_err:.1e} m]"
        print(f"  {r.solver}: {r.note}{extra}{model}")


def target_lines(rows: list[Row]) -> list[str]:
    """The speed targets as ratios of rows of this run (empty where a row is missing)."""
    ok = {r.solver: r for r in rows if r.status == "ok"}
    out = []
    ours_r, rtb_r = (
        ok.get(f"ours batched, restarts={RESTARTS}"),
        ok.get("rtb ik_LM default restarts"),
    )
    if ours_r and rtb_r:
        out.append(
            f"batched throughput >= 10x rtb ik_LM (default restarts): "
            f"{ours_r.solves_per_s / rtb_r.solves_per_s:.1f}x at success "
            f"{ours_r.success_pct:.1f} % vs {rtb_r.success_pct:.1f} %"
        )
    ours_s, rtb_s = ok.get("ours single"), ok.get("rtb ik_LM 1 search")
    if ours_s and rtb_s:
        out.append(
            f"single-task median <= rtb ik_LM's (one search each): {ours_s.median_ms * 1e3:.0f} us"
            f" vs {rtb_s.median_ms * 1e3:.0f} us ({ours_s.median_ms / rtb_s.median_ms:.2f}x)"
        )
    ours_sr, rtb_d = ok.get(f"ours single, restarts={RESTARTS}"), rtb_r
    if ours_sr and rtb_d:
        out.append(
            f"single-task median with restarts: {ours_sr.median_ms * 1e3:.0f} us vs "
            f"{rtb_d.median_ms * 1e3:.0f} us ({ours_sr.median_ms / rtb_d.median_ms:.2f}x)"
        )
    return out


def print_envs(seconds: float) -> list[dict[str, Any]]:
    """Measure and print the env throughput rows; returns them."""
    print(f"\nEnv throughput (random actions, {seconds:g} s each)")
    envs = env_rows(seconds)
    for e in envs:
        label = f"{e['env']:<28}{e['mode']:<12}"
        if "error" in e:
            print(f"  {label}unavailable: {e['error']}")
        else:
            ratio = e.get("ratio_to_reacher")
            tail = f"   {ratio:7.2f}x Reacher-v5" if ratio is not None else ""
            print(f"  {label}{e['steps_per_s']:>12,.0f} steps/s{tail}")
    return envs


def print_reproduce(seed: int) -> dict[str, Any]:
    """Time ``jacobian-ik reproduce`` (:func:`reproduce_timing`) and print it; returns it."""
    print("\nRunning jacobian-ik reproduce (tables and figures), twice ...", flush=True)
    repro = reproduce_timing(seed)
    runs = ", ".join(f"{t:.1f}" for t in repro["runs_s"])
    print(f"  wall time {runs} s (exit code {repro['returncode']})")
    for t in repro.get("table5") or []:
        print(
            f"  Table 5 {t['method']:<10} m={t['m']}  ratio to pinv {t['ratio_to_pinv']:6.2f}"
            f"  batched {t['batched_ratio_to_pinv']:6.2f}"
            f"  paper {t['paper_ratio_to_pinv']:6.2f}"
        )
    if "stderr" in repro:
        print(repro["stderr"])
    return repro


def main() -> None:
    """Parse the options, run everything, print the tables and optionally write JSON."""
    parser = argparse.ArgumentParser(
        description="Our IK solver next to peer libraries on the same PUMA tasks."
    )
    parser.add_argument("--tasks", type=int, default=1000, help="number of tasks")
    parser.add_argument("--seed", type=int, default=0, help="seed of the tasks")
    parser.add_argument("--json", dest="json_path", default=None, help="write all rows here")
    parser.add_argument(
        "--skip", nargs="+", default=[], choices=PEERS, metavar="PEER", help=", ".join(PEERS)
    )
    parser.add_argument("--env-seconds", type=float, default=1.0, help="time per env rate")
    parser.add_argument(
        "--reproduce",
        action=argparse.BooleanOptionalAction,
        default=True,
        help="time `jacobian-ik reproduce` (all tables and figures, twice: cold-or-warm, warm)",
    )
    parser.add_argument(
        "--rounds",
        type=int,
        default=5,
        help="alternating rounds of the speed protocol (benchmarks/bench_solve.py), quiet and "
        "with one competing process; 0 skips it",
    )
    args = parser.parse_args()
    skip = set(args.skip)
    t_start = time.perf_counter()
    load_start = os.getloadavg()

    robot = load("puma")
    q0, goal = make_tasks(robot, args.tasks, args.seed)
    vers = versions()
    print(f"PUMA positional, {args.tasks} tasks (seed {args.seed}), tol {TOL:g} m")
    print("versions: " + ", ".join(f"{k} {v}" for k, v in vers.items()))
    print(f"load average at start: {load_start[0]:.2f} (2 cores here: > 0 means other work)\n")

    rows = ours_rows(robot, q0, goal, skip) + peer_rows(robot, q0, goal, skip)
    base = {r.solver: r.solves_per_s for r in rows if r.status == "ok"}
    for r in rows:
        if r.status == "ok":
            if "ours batched" in base:
                r.ratio_batched = r.solves_per_s / base["ours batched"]
            if "ours single" in base:
                r.ratio_single = r.solves_per_s / base["ours single"]
    print(
        f"Success: |our fk(q) - goal| <= {TOL:g} (+{POS_SLACK:g}) m and q within the limits"
        f" (+{LIMIT_SLACK:g} rad); pos % ignores the limits. Warm-up of {WARMUP} tasks excluded."
    )
    print("x batch / x single: solves/s relative to ours batched / ours single.\n")
    print_table(rows)

    targets = target_lines(rows)
    if targets:
        print("\nTargets (against the peers)")
        for line in targets:
            print("  " + line)

    alternating = {}
    if args.rounds > 0 and "rtb" not in skip:
        import bench_solve  # the protocol (it imports this module for the tasks and checks)

        for load_ in (0, 1):
            print()
            alternating[load_] = bench_solve.run(robot, q0, goal, args.rounds, load_)
            bench_solve.print_run(alternating[load_], args.tasks)

    envs = [] if "envs" in skip else print_envs(args.env_seconds)
    repro = print_reproduce(args.seed) if args.reproduce else None

    if alternating or repro is not None:
        import bench_solve

        warm = repro["seconds"] if repro is not None and repro["returncode"] == 0 else None
        print("\nTargets (speed against rtb)")
        for line in bench_solve.targets(alternating.get(0), alternating.get(1), warm):
            print("  " + line)

    runtime = time.perf_counter() - t_start
    load_end = os.getloadavg()
    print(f"\nload average at end: {load_end[0]:.2f}; script runtime {runtime:.1f} s")
    if args.json_path:
        doc = {
            "meta": {
                "robot": "puma",
                "tasks": args.tasks,
                "seed": args.seed,
                "tol": TOL,
                "pos_slack": POS_SLACK,
                "limit_slack": LIMIT_SLACK,
                "warmup_tasks": WARMUP,
                "versions": vers,
                "loadavg_start": load_start,
                "loadavg_end": load_end,
                "runtime_s": runtime,
                "batched_note": "per-solve time of batched rows = total / tasks",
            },
            "solvers": [asdict(r) for r in rows],
            "envs": envs,
            "alternating": {f"load{k}": v for k, v in alternating.items()},
            "reproduce": repro,
        }
        text = json.dumps(_finite(doc), indent=2, allow_nan=False)
        atomic_write_text(args.json_path, text + "\n")
        print(f"wrote {args.json_path}")


if __name__ == "__main__":
    main()
