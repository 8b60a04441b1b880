"""The TRAC-IK protocol on every example arm: ours next to roboticstoolbox, mink and pinocchio.

Not a test. Run in a venv with the ``bench`` extra (roboticstoolbox-python,
mink with daqp, pin)::

    python benchmarks/real_arms.py [--tasks 10000] [--rounds 5] [--arms arm6,ur5e,...]
                                   [--peers rtb,mink,pin] [--slow-tasks 500] [--json FILE]

Protocol
--------
* Arms: every ``models/examples/*.xml`` (``--examples`` for another folder), its end-effector
  the file's only site, else the first of :data:`SITE_PREFERENCE` it has (or :data:`SITES`).
* Tasks (TRAC-IK's README): ``q`` uniform within the joint limits (an unlimited hinge in
  [-pi, pi]), seed ``--seed``; the target is that ``q``'s site pose by the independent checker
  below, as a full pose (position and quaternion) and, separately, as a position only. EVERY
  query starts from the nominal pose midway between the limits (an unlimited joint: 0).
* Tolerance 1e-5 m and 1e-5 rad. Ours: ``solve(robot, q_nominal, goals, tol=1e-5)`` bounds the
  norm of the 6-vector (position difference, rotation vector), which is stricter; where
  ``solve`` has ``tol_pos``/``tol_rot`` (looked up at run time), ``tol_pos=tol_rot=1e-5``.
  rtb: ``tol = 0.5 * 1e-5**2`` (its ``tol`` bounds ``0.5 e^T e``). The loops written here for
  mink and pinocchio stop on the success test itself (as computed by their own model).
* Success, for every solver alike, by an independent MuJoCo model (a fresh
  ``MjModel.from_xml_path`` of the file, ``mj_kinematics``, ``site_xpos``/``site_xmat``): every
  axis of the position within 1e-5 m (+1e-9), for a pose also the rotation angle of
  ``R_goal R^T`` within 1e-5 rad (+1e-9), and every limited joint within its range (+1e-9).
  A **false success** is an answer its solver reported converged that fails this check.
  ``outside`` counts answers past a limit (reported or not).
* Solvers: ours ``load(path, site=..., task="pose"|"position")`` and one batched ``solve`` call
  for all tasks, defaults and ``restarts=20, seed=0``; rtb ``ETS.ik_LM`` with its defaults
  (30 iterations x up to 100 searches, Chan damping, joint limits on) on an ETS built from the
  compiled model (``adapters.rtb.ets``, checked equal to MuJoCo's FK to 1e-12 first), one
  task at a time; mink (``FrameTask`` with ``lm_damping=1``, ``ConfigurationLimit``,
  ``solve_ik(..., "daqp", damping=1e-3)``, the full step ``dt = 1``, at most ``--mink-iter``
  updates) and pinocchio (its MJCF import when it reproduces MuJoCo's FK, else a model built from
  the compiled one; the CLIK loop of its ``inverse-kinematics.py`` example: damped least squares
  on ``log6`` with ``DT = 0.1``, ``damp = 1e-12``, the joints clipped into their limits after
  each step, at most ``--pin-iter`` updates), both on the first ``--slow-tasks`` tasks only
  (they take milliseconds per task).
* Timing: ``time.perf_counter``. Peers: around each call (mean and p99 per solve, after a warm-up
  of a few tasks). Ours: one call solves all tasks, so its per-solve time is the call's time / N
  (mean = that; no p99), after a warm-up call on the first 256 tasks; numba's default threads.
* Speed ratio, as ``benchmarks/bench_solve.py``: ``--rounds`` alternating rounds on the same
  tasks of ours ``restarts=20`` with one thread (``numba.set_num_threads(1)``; median of
  ``--calls`` calls), with two threads (median of ``--calls``) and rtb (one run over all tasks);
  each thread setting warmed up first (16 calls or 10 s); the per-round ratio's median and
  minimum. Then each target of the real-arms protocol with its verdict.

Absolute numbers depend on the machine and its load (printed); compare rows of one run.
"""

from __future__ import annotations

import argparse
import importlib.metadata
import inspect
import os
import platform
import subprocess
import sys
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import mujoco
import numba
import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
import peer_chain as pc
from adapters import mink, pinocchio, rtb

from jacobian_ik.models import load
from jacobian_ik.models.atomic import atomic_write_json
from jacobian_ik.solvers import solve

EXAMPLES = Path(__file__).resolve().parents[1] / "models" / "examples"


def _portable(path: Path) -> str:
    """``path`` relative to the repository where it lies inside it (a JSON kept in the repository
    must not name this machine's folders), else as given."""
    root = Path(__file__).resolve().parents[1]
    try:
        return str(Path(path).resolve().relative_to(root))
    except ValueError:
        return str(path)


#: End-effector site of a file with several sites: the first of these it has.
SITE_PREFERENCE = (
    "tool",
    "attachment",
    "attachment_site",
    "ee",
    "ee_site",
    "end_effector",
    "tcp",
    "flange",
    "gripper",
)
#: Explicit end-effector sites by file stem (wins over the rules above).
SITES: dict[str, str] = {}

KINDS = ("pose", "position")
PEERS = ("rtb", "mink", "pin")
TOL = 1e-5  #: position [m] per axis and rotation angle [rad] of a success
SLACK = 1e-9  #: slack on TOL and on the joint limits in the independent check [m, rad]
MODEL_TOL = 1e-12  #: largest accepted peer-model FK difference from MuJoCo [m, rotation entries]
RESTARTS, SEED = 20, 0  #: our restarts row
WARMUP_TASKS = 256  #: tasks of ours' untimed warm-up call
PEER_WARMUP = 3  #: tasks each peer solves before timing
WARMUP_CALLS, WARMUP_SECONDS = 16, 10.0  #: warm-up of the rounds, per thread setting
MINK_DAMPING, PIN_DT, PIN_DAMP = 1e-3, 0.1, 1e-12
DISTRIBUTIONS = (
    "jacobian-ik",
    "numpy",
    "numba",
    "mujoco",
    "roboticstoolbox-python",
    "spatialmath-python",
    "mink",
    "daqp",
    "pin",
)


# ------------------------------------------------------------------------------ arms, tasks
@dataclass(frozen=True)
class Arm:
    """One example arm: its file, end-effector site and serial chain."""

    name: str
    path: Path
    site: str
    chain: pc.SerialChain

    @property
    def n(self) -> int:
        """Number of joints."""
        return len(self.chain.joints)

    @property
    def sample_bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """Where targets' q are drawn: the limits, [-pi, pi] for an unlimited joint."""
        lo, hi = self.chain.lower, self.chain.upper
        return np.where(np.isfinite(lo), lo, -np.pi), np.where(np.isfinite(hi), hi, np.pi)

    @property
    def nominal(self) -> np.ndarray:
        """Midway between the limits (an unlimited joint: 0): every query's seed."""
        limited = np.array([j.limited for j in self.chain.joints])
        lo, hi = self.sample_bounds
        return np.where(limited, 0.5 * (lo + hi), 0.0)


def end_effector(model: Any, stem: str) -> str:
    """The end-effector site of a compiled model (see :data:`SITES`, :data:`SITE_PREFERENCE`).

    Raises:
        ValueError: no site, or several and none of the known names.
    """
    names = [model.site(i).name for i in range(model.nsite)]
    if stem in SITES:
        return SITES[stem]
    if len(names) == 1:
        return names[0]
    for name in SITE_PREFERENCE:
        if name in names:
            return name
    raise ValueError(f"{stem}: cannot tell the end-effector site among {names}; add it to SITES")


def discover(folder: Path, only: list[str] | None = None) -> list[Arm]:
    """Every ``*.xml`` arm of ``folder`` (or those named in ``only``), sorted by name."""
    arms = []
    for path in sorted(folder.glob("*.xml")):
        if only is not None and path.stem not in only:
            continue
        model = mujoco.MjModel.from_xml_path(str(path))
        site = end_effector(model, path.stem)
        arms.append(Arm(path.stem, path, site, pc.serial_chain(model, site)))
    missing = set(only or ()) - {a.name for a in arms}
    if missing:
        raise SystemExit(f"no such arm in {folder}: {', '.join(sorted(missing))}")
    return arms


@dataclass
class Tasks:
    """The targets of one arm: the sampled q and its site pose by the checker."""

    q: np.ndarray  # (N, n)
    pos: np.ndarray  # (N, 3)
    rot: np.ndarray  # (N, 3, 3)
    quat: np.ndarray  # (N, 4) (w, x, y, z)

    def subset(self, count: int) -> Tasks:
        """The first ``count`` tasks."""
        return Tasks(self.q[:count], self.pos[:count], self.rot[:count], self.quat[:count])

    def __len__(self) -> int:
        return len(self.q)


def make_tasks(arm: Arm, checker: pc.MujocoChecker, count: int, seed: int) -> Tasks:
    """``count`` configurations uniform within the limits and their site poses."""
    lo, hi = arm.sample_bounds
    q = np.random.default_rng(seed).uniform(lo, hi, size=(count, arm.n))
    pos, rot = checker.poses(q)
    return Tasks(q, pos, rot, pc.matrix_quat(rot))


def verdicts(
    arm: Arm, checker: pc.MujocoChecker, tasks: Tasks, kind: str, q: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """(success, outside a limit) per answer ``q (N, n)``, by the independent checker."""
    finite = np.all(np.isfinite(q), axis=-1)
    q = np.where(np.isfinite(q), q, 0.0)
    pos, rot = checker.poses(q)
    ok = np.all(np.abs(pos - tasks.pos) <= TOL + SLACK, axis=-1) & finite
    if kind == "pose":
        ok &= pc.rotation_angle(tasks.rot, rot) <= TOL + SLACK
    lo, hi = arm.chain.lower, arm.chain.upper
    outside = np.any((q < lo - SLACK) | (q > hi + SLACK), axis=-1) | ~finite
    return ok & ~outside, outside


# ------------------------------------------------------------------------------ results
@dataclass
class Outcome:
    """What a solver returned on a set of tasks."""

    q: np.ndarray  # (N, n)
    reported: np.ndarray  # (N,) bool: the solver says converged
    iterations: np.ndarray  # (N,)
    times: np.ndarray | None  # (N,) per task [s], or None for one batched call
    seconds: float  # total wall time [s]


@dataclass
class Row:
    """One line of the results table."""

    arm: str
    kind: str
    solver: str
    status: str = "ok"  # "ok", "not installed", "model mismatch: ...", "error: ..."
    note: str = ""
    tasks: int = 0
    solved_pct: float = float("nan")
    reported_pct: float = float("nan")
    mean_us: float = float("nan")
    p99_us: float | None = None
    solves_per_s: float = float("nan")
    ratio_rtb: float | None = None
    false_success: int = 0
    outside_limits: int = 0
    mean_iter: float = float("nan")
    extra: dict[str, Any] = field(default_factory=dict)


def fill(row: Row, out: Outcome, ok: np.ndarray, outside: np.ndarray) -> Row:
    """The table's columns of ``row`` from an outcome and its check."""
    n = len(ok)
    row.tasks = n
    row.solved_pct = 100.0 * float(ok.mean())
    row.reported_pct = 100.0 * float(out.reported.mean())
    row.false_success = int(np.sum(out.reported & ~ok))
    row.outside_limits = int(outside.sum())
    row.solves_per_s = n / out.seconds
    if out.times is None:
        row.mean_us = 1e6 * out.seconds / n
    else:
        row.mean_us = 1e6 * float(out.times.mean())
        row.p99_us = 1e6 * float(np.quantile(out.times, 0.99))
    row.mean_iter = float(np.mean(out.iterations))
    return row


def timed_tasks(one: Callable[[int], tuple[np.ndarray, bool, int]], count: int) -> Outcome:
    """Run ``one(i)`` -> (q, converged, iterations) for every task, timing each call."""
    for i in range(min(PEER_WARMUP, count)):
        one(i)
    qs, reported, its, times = [], [], [], []
    for i in range(count):
        start = time.perf_counter()
        q, conv, it = one(i)
        times.append(time.perf_counter() - start)
        qs.append(np.asarray(q, dtype=float))
        reported.append(conv)
        its.append(it)
    t = np.asarray(times)
    return Outcome(np.stack(qs), np.asarray(reported), np.asarray(its), t, float(t.sum()))


# ------------------------------------------------------------------------------ ours
def tolerance_kwargs(kind: str) -> dict[str, float]:
    """``tol_pos``/``tol_rot`` = 1e-5 where ``solve`` has them, else ``tol`` = 1e-5 (the norm of
    the whole error: stricter)."""
    params = inspect.signature(solve).parameters
    if "tol_pos" in params and "tol_rot" in params:
        return {"tol_pos": TOL, "tol_rot": TOL} if kind == "pose" else {"tol_pos": TOL}
    return {"tol": TOL}


def our_goals(tasks: Tasks, kind: str) -> np.ndarray:
    """Goals as ``solve`` takes them: position and quaternion (w, x, y, z), or position."""
    return np.concatenate([tasks.pos, tasks.quat], axis=1) if kind == "pose" else tasks.pos


def ours_call(robot: Any, arm: Arm, goals: np.ndarray, kind: str, restarts: int) -> Any:
    """One batched ``solve`` of every goal from the nominal pose."""
    extra = {"restarts": restarts, "seed": SEED} if restarts else {}
    q0 = np.broadcast_to(arm.nominal, (len(goals), arm.n))
    return solve(robot, q0, goals, **tolerance_kwargs(kind), **extra)


def ours_outcome(robot: Any, arm: Arm, goals: np.ndarray, kind: str, restarts: int) -> Outcome:
    """Warm up on the first tasks, then time one call on all of them."""
    ours_call(robot, arm, goals[:WARMUP_TASKS], kind, restarts)
    start = time.perf_counter()
    res = ours_call(robot, arm, goals, kind, restarts)
    seconds = time.perf_counter() - start
    reported = np.asarray(res.status) == "converged"
    return Outcome(np.asarray(res.q), reported, np.asarray(res.iterations), None, seconds)


def load_ours(arm: Arm, kind: str) -> Any:
    """Our robot of ``arm`` for ``kind``, its joints in the chain's order."""
    robot = load(arm.path, site=arm.site, task=kind)
    if tuple(robot.joint_names) != arm.chain.names:
        raise ValueError(f"{arm.name}: our joints {robot.joint_names} != {arm.chain.names}")
    return robot


# ------------------------------------------------------------------------------ peers
def model_error(fk: Callable[[np.ndarray], np.ndarray], arm: Arm, checker: Any) -> float:
    """Largest entry of ``fk(q) - T_mujoco(q)`` (4x4) over 100 random configurations."""
    lo, hi = arm.sample_bounds
    qs = np.random.default_rng(12345).uniform(lo, hi, size=(100, arm.n))
    ref = checker.pose_matrix(qs)
    return max(float(np.abs(np.asarray(fk(q)) - t).max()) for q, t in zip(qs, ref))


def rtb_solver(arm: Arm, checker: Any, kind: str) -> tuple[Callable[..., Any], float]:
    """rtb's ``ik_LM`` with its defaults (``adapters.rtb``): ``(one(tasks, i), model error)``."""
    one, fk = rtb.chain_solver(arm, kind, TOL)
    return one, model_error(fk, arm, checker)


def mink_solver(arm: Arm, checker: Any, kind: str, cap: int) -> tuple[Callable[..., Any], float]:
    """mink's example loop (``adapters.mink``): ``(one(tasks, i), model error)``."""
    one, fk = mink.chain_solver(arm, kind, (TOL, cap, MINK_DAMPING))
    return one, model_error(fk, arm, checker)


def pin_solver(
    arm: Arm, checker: Any, kind: str, cap: int
) -> tuple[Callable[..., Any], float, str]:
    """pinocchio's CLIK example loop, clipped into the limits (``adapters.pinocchio``):
    ``(one, model error, which)``."""
    return pinocchio.chain_solver(
        arm,
        kind,
        (TOL, cap, PIN_DT, PIN_DAMP),
        lambda fk: model_error(fk, arm, checker),
        MODEL_TOL,
    )


# ------------------------------------------------------------------------------ one arm
@dataclass
class Options:
    """The command line's run settings."""

    tasks: int = 10_000
    slow_tasks: int = 500
    rounds: int = 5
    calls: int = 5
    seed: int = 0
    peers: tuple[str, ...] = PEERS
    mink_iter: int = 200
    pin_iter: int = 1000


def _peer_row(
    arm: Arm, checker: Any, tasks: Tasks, kind: str, name: str, build: Callable[[], Any]
) -> Row:
    """Build a peer (``build() -> (one, model error[, which])``), check its model, run it."""
    row = Row(arm.name, kind, name)
    try:
        one, err, *which = build()
    except ImportError as exc:
        row.status = f"not installed: {exc}"
        return row
    row.extra["model_error"] = err
    if which:
        row.note = which[0]
    if err > MODEL_TOL:
        row.status = f"model mismatch: {err:.1e}"
        return row
    print(f"  {arm.name} {kind}: {name} on {len(tasks)} tasks ...", file=sys.stderr, flush=True)
    try:
        out = timed_tasks(lambda i: one(tasks, i), len(tasks))
    except Exception as exc:  # a peer failing must not stop the others
        row.status = f"error: {exc!r}"
        return row
    return fill(row, out, *verdicts(arm, checker, tasks, kind, out.q))


def peer_rows(arm: Arm, checker: Any, tasks: Tasks, kind: str, opts: Options) -> list[Row]:
    """Every selected peer on the tasks (mink and pinocchio on the first ``slow_tasks``)."""
    slow = tasks.subset(opts.slow_tasks)
    rows = []
    if "rtb" in opts.peers:
        row = _peer_row(
            arm, checker, tasks, kind, "rtb ik_LM", lambda: rtb_solver(arm, checker, kind)
        )
        row.note = "defaults (ilimit 30, slimit 100, chan), tol 0.5*1e-5**2, limits on"
        rows.append(row)
    if "mink" in opts.peers:
        row = _peer_row(
            arm,
            checker,
            slow,
            kind,
            "mink solve_ik",
            lambda: mink_solver(arm, checker, kind, opts.mink_iter),
        )
        row.note = f"daqp, damping {MINK_DAMPING:g}, lm_damping 1, dt 1, cap {opts.mink_iter}"
        rows.append(row)
    if "pin" in opts.peers:
        row = _peer_row(
            arm,
            checker,
            slow,
            kind,
            "pinocchio CLIK",
            lambda: pin_solver(arm, checker, kind, opts.pin_iter),
        )
        row.note = f"{row.note}; DT {PIN_DT:g}, damp {PIN_DAMP:g}, clipped, cap {opts.pin_iter}"
        rows.append(row)
    return rows


def ours_rows(arm: Arm, checker: Any, tasks: Tasks, kind: str) -> list[Row]:
    """Ours batched, defaults and ``restarts=20``."""
    robot = load_ours(arm, kind)
    goals = our_goals(tasks, kind)
    rows = []
    for restarts in (0, RESTARTS):
        name = "ours" + (f", restarts={restarts}" if restarts else "")
        print(f"  {arm.name} {kind}: {name} ...", file=sys.stderr, flush=True)
        out = ours_outcome(robot, arm, goals, kind, restarts)
        row = fill(Row(arm.name, kind, name), out, *verdicts(arm, checker, tasks, kind, out.q))
        row.note = (
            f"one batched call, per solve = time / N, numba threads {numba.get_num_threads()}"
        )
        rows.append(row)
    return rows


def our_model_error(arm: Arm, checker: Any) -> float:
    """Largest difference of our pose FK from the checker's (position [m] and rotation angle
    [rad]) over 100 random configurations."""
    lo, hi = arm.sample_bounds
    qs = np.random.default_rng(54321).uniform(lo, hi, size=(100, arm.n))
    x = load_ours(arm, "pose").fk(qs)
    pos, rot = checker.poses(qs)
    ours_rot = np.stack([pc.quat_matrix(qu) for qu in x[:, 3:]])
    return float(max(np.abs(x[:, :3] - pos).max(), pc.rotation_angle(rot, ours_rot).max()))


def run_arm(arm: Arm, opts: Options) -> dict[str, Any]:
    """Every solver on both task kinds of one arm, then the alternating rounds."""
    checker = pc.MujocoChecker(arm.path, arm.site, arm.chain.names)
    tasks = make_tasks(arm, checker, opts.tasks, opts.seed)
    rows: list[Row] = []
    rounds = {}
    for kind in KINDS:
        kind_rows = ours_rows(arm, checker, tasks, kind) + peer_rows(
            arm, checker, tasks, kind, opts
        )
        rtb_row = next((r for r in kind_rows if r.solver == "rtb ik_LM" and r.status == "ok"), None)
        for r in kind_rows:
            if rtb_row is not None and r.status == "ok":
                r.ratio_rtb = r.solves_per_s / rtb_row.solves_per_s
        rows += kind_rows
        if opts.rounds > 0 and rtb_row is not None:
            rounds[kind] = alternate(arm, checker, tasks, kind, opts)
    return {
        "arm": arm.name,
        "file": _portable(arm.path),
        "site": arm.site,
        "joints": arm.n,
        "nominal": arm.nominal,
        "our_model_error": our_model_error(arm, checker),
        "rows": rows,
        "rounds": rounds,
    }


# ------------------------------------------------------------------------------ rounds
@contextmanager
def threads(count: int) -> Iterator[None]:
    """``numba.set_num_threads(count)`` for the block."""
    before = numba.get_num_threads()
    numba.set_num_threads(count)
    try:
        yield
    finally:
        numba.set_num_threads(before)


def _ours_rate(call: Callable[[], Any], n: int, calls: int) -> float:
    seconds = []
    for _ in range(calls):
        start = time.perf_counter()
        call()
        seconds.append(time.perf_counter() - start)
    return n / float(np.median(seconds))


def _warm(call: Callable[[], Any]) -> int:
    """Up to WARMUP_CALLS calls, stopping after WARMUP_SECONDS (at least two calls)."""
    start, done = time.perf_counter(), 0
    while done < WARMUP_CALLS and (done < 2 or time.perf_counter() - start < WARMUP_SECONDS):
        call()
        done += 1
    return done


def alternate(arm: Arm, checker: Any, tasks: Tasks, kind: str, opts: Options) -> dict[str, Any]:
    """``opts.rounds`` rounds of ours (restarts=20) on one and two threads and rtb, in turn."""
    robot, goals = load_ours(arm, kind), our_goals(tasks, kind)
    one, _ = rtb_solver(arm, checker, kind)

    def ours() -> Any:
        return ours_call(robot, arm, goals, kind, RESTARTS)

    def rtb() -> float:
        start = time.perf_counter()
        for i in range(len(tasks)):
            one(tasks, i)
        return len(tasks) / (time.perf_counter() - start)

    print(f"  {arm.name} {kind}: {opts.rounds} alternating rounds ...", file=sys.stderr, flush=True)
    warm = {}
    for count in (1, 2):
        with threads(count):
            warm[count] = _warm(ours)
    for i in range(PEER_WARMUP):
        one(tasks, i)
    done = []
    for _ in range(opts.rounds):
        with threads(1):
            r1 = _ours_rate(ours, len(tasks), opts.calls)
        with threads(2):
            r2 = _ours_rate(ours, len(tasks), opts.calls)
        done.append({"ours1": r1, "ours2": r2, "rtb": rtb()})
    return {"warmup_calls": warm, "rounds": done, "summary": summarise(done)}


def summarise(rounds: list[dict[str, float]]) -> dict[str, Any]:
    """Median and minimum over the rounds of each per-round ratio."""
    out: dict[str, Any] = {}
    for key, num, den in (
        ("one_thread_vs_rtb", "ours1", "rtb"),
        ("two_threads_vs_rtb", "ours2", "rtb"),
        ("two_vs_one_thread", "ours2", "ours1"),
    ):
        ratios = [r[num] / r[den] for r in rounds]
        out[key] = {
            "median": float(np.median(ratios)),
            "min": float(np.min(ratios)),
            "per_round": ratios,
        }
    out["ours1_us_per_solve"] = 1e6 / float(np.median([r["ours1"] for r in rounds]))
    return out


# ------------------------------------------------------------------------------ targets
def _row(result: dict[str, Any], kind: str, solver: str) -> Row | None:
    return next(
        (r for r in result["rows"] if r.kind == kind and r.solver == solver and r.status == "ok"),
        None,
    )


def _mark(met: bool | None) -> str:
    return "n/a" if met is None else ("met" if met else "NO")


def solve_rate_verdict(result: dict[str, Any]) -> tuple[str, bool | None]:
    """The solve-rate target on one arm, as a line and its verdict."""
    name = f"ours, restarts={RESTARTS}"
    pose, pos = _row(result, "pose", name), _row(result, "position", name)
    ours = [r for r in result["rows"] if r.solver.startswith("ours") and r.status == "ok"]
    false = sum(r.false_success for r in ours)
    outside = sum(r.outside_limits for r in ours)
    if pose is None or pos is None:
        return "solve rate: our rows missing", None
    met = pose.solved_pct >= 99.9 and pos.solved_pct >= 100.0 and false == 0 and outside == 0
    line = (
        f"restarts={RESTARTS}: poses {pose.solved_pct:.2f} % (>= 99.9), positions "
        f"{pos.solved_pct:.2f} % (100), false successes {false} (0), outside the limits "
        f"{outside} (0)"
    )
    return line, met


def speed_verdicts(result: dict[str, Any]) -> list[tuple[str, bool | None]]:
    """The speed targets on one arm (per task kind), as lines and verdicts."""
    out: list[tuple[str, bool | None]] = []
    for kind in KINDS:
        run = result["rounds"].get(kind)
        if run is None:
            out.append((f"{kind}: speed vs rtb: no alternating rounds", None))
            continue
        s = run["summary"]
        two, one = s["two_threads_vs_rtb"], s["one_thread_vs_rtb"]
        out.append(
            (
                f"{kind}: two threads >= 20x rtb (median) and >= 12x every round: median "
                f"{two['median']:.1f}x, min {two['min']:.1f}x",
                two["median"] >= 20 and two["min"] >= 12,
            )
        )
        out.append(
            (f"{kind}: one thread >= 10x rtb (median): {one['median']:.1f}x", one["median"] >= 10)
        )
    if result["joints"] == 7:
        run = result["rounds"].get("pose")
        us = None if run is None else run["summary"]["ours1_us_per_solve"]
        text = "-" if us is None else f"{us:.1f} us"
        out.append(
            (
                f"7 joints, full pose <= 10 us mean per solve on one core (restarts="
                f"{RESTARTS}, one thread, median over the rounds): {text}",
                None if us is None else us <= 10.0,
            )
        )
    return out


def all_verdicts(result: dict[str, Any]) -> list[dict[str, Any]]:
    """Every target's line and verdict for one arm."""
    lines = [solve_rate_verdict(result), *speed_verdicts(result)]
    return [{"target": text, "met": met, "verdict": _mark(met)} for text, met in lines]


# ------------------------------------------------------------------------------ output
def _fmt(value: float | None, spec: str, width: int) -> str:
    if value is None or not np.isfinite(value):
        return f"{'-':>{width}}"
    return f"{value:>{width}{spec}}"


HEAD = (
    f"{'arm':<8}{'task':<9}{'solver':<20}{'tasks':>6}{'solved %':>10}{'reported %':>11}"
    f"{'mean us':>10}{'p99 us':>10}{'solves/s':>11}{'x rtb':>8}{'false':>6}{'outside':>8}"
    f"{'mean it':>9}"
)


def print_rows(rows: list[Row]) -> None:
    """One table line per row."""
    for r in rows:
        lead = f"{r.arm:<8}{r.kind:<9}{r.solver:<20}"
        if r.status != "ok":
            print(f"{lead}{r.status}")
            continue
        print(
            f"{lead}{r.tasks:>6d}{_fmt(r.solved_pct, '.2f', 10)}{_fmt(r.reported_pct, '.2f', 11)}"
            f"{_fmt(r.mean_us, ',.1f', 10)}{_fmt(r.p99_us, ',.1f', 10)}"
            f"{_fmt(r.solves_per_s, ',.0f', 11)}{_fmt(r.ratio_rtb, '.2f', 8)}"
            f"{r.false_success:>6d}{r.outside_limits:>8d}{_fmt(r.mean_iter, '.1f', 9)}"
        )


def print_rounds(result: dict[str, Any]) -> None:
    """Each alternating round's solves/s and the ratios' median and minimum."""
    for kind, run in result["rounds"].items():
        print(
            f"{result['arm']} {kind}: ours restarts={RESTARTS} vs rtb ik_LM, "
            f"{len(run['rounds'])} alternating rounds (warm-up calls {run['warmup_calls']})"
        )
        for i, r in enumerate(run["rounds"]):
            print(
                f"  round {i}: ours 1 thread {r['ours1']:>10,.0f}/s, 2 threads "
                f"{r['ours2']:>10,.0f}/s, rtb {r['rtb']:>8,.0f}/s"
            )
        s = run["summary"]
        for key in ("one_thread_vs_rtb", "two_threads_vs_rtb", "two_vs_one_thread"):
            print(f"  {key}: median {s[key]['median']:.2f}x, min {s[key]['min']:.2f}x")


def print_result(result: dict[str, Any]) -> None:
    """The arm's rows, its rounds, its notes and its verdicts."""
    print(
        f"\n{result['arm']}: {result['joints']} joints, site {result['site']!r}, nominal "
        f"{np.round(result['nominal'], 4).tolist()}, our FK vs the checker "
        f"{result['our_model_error']:.1e}"
    )
    print(HEAD)
    print("-" * len(HEAD))
    print_rows(result["rows"])
    for r in result["rows"]:
        err = r.extra.get("model_error")
        model = "" if err is None else f" [model vs MuJoCo {err:.1e}]"
        print(f"  {r.kind} {r.solver}: {r.note}{model}")
    print_rounds(result)
    print(f"Targets ({result['arm']})")
    for v in result["verdicts"]:
        print(f"  {v['target']} -> {v['verdict']}")


def _git() -> dict[str, Any]:
    """The commit of the tree and how many solver/model files differ from it (uncommitted)."""
    root = Path(__file__).resolve().parents[1]

    def git(*args: str) -> str:
        done = subprocess.run(["git", *args], cwd=root, capture_output=True, text=True, check=False)
        return done.stdout.strip()

    changed = git("status", "--porcelain", "--", "solvers", "models")
    count = len(changed.splitlines()) if changed else 0
    return {"commit": git("rev-parse", "HEAD"), "uncommitted_solver_model_files": count}


def machine() -> dict[str, Any]:
    """CPU, cores, Python, versions and the load average."""
    cpu = platform.processor()
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    vers = {}
    for dist in DISTRIBUTIONS:
        try:
            vers[dist] = importlib.metadata.version(dist)
        except importlib.metadata.PackageNotFoundError:
            vers[dist] = "not installed"
    return {
        "git": _git(),
        "cpu": cpu,
        "cores": os.cpu_count(),
        "python": platform.python_version(),
        "versions": vers,
        "numba_threads": numba.get_num_threads(),
    }


def _list(text: str, known: tuple[str, ...] | None = None) -> list[str]:
    items = [t.strip() for t in text.split(",") if t.strip()]
    bad = [t for t in items if known is not None and t not in known]
    if bad:
        raise argparse.ArgumentTypeError(
            f"unknown {', '.join(bad)}; known: {', '.join(known or ())}"
        )
    return items


def parse(argv: list[str] | None) -> argparse.Namespace:
    """The command line."""
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--arms", type=_list, default=None, help="comma-separated file stems (all)")
    p.add_argument("--examples", type=Path, default=EXAMPLES, help="folder of the arms' MJCF")
    p.add_argument("--tasks", type=int, default=10_000, help="targets per arm")
    p.add_argument("--slow-tasks", type=int, default=500, help="of them for mink and pinocchio")
    p.add_argument("--rounds", type=int, default=5, help="alternating rounds (0: none)")
    p.add_argument("--calls", type=int, default=5, help="our timed calls per round (median)")
    p.add_argument("--seed", type=int, default=0, help="seed of the targets")
    p.add_argument(
        "--peers",
        type=lambda s: _list(s, PEERS),
        default=list(PEERS),
        help="comma-separated: rtb,mink,pin",
    )
    p.add_argument("--mink-iter", type=int, default=200, help="mink's update cap per task")
    p.add_argument("--pin-iter", type=int, default=1000, help="pinocchio's update cap per task")
    p.add_argument("--json", dest="json_path", default=None, help="write everything here")
    args = p.parse_args(argv)
    for name in ("tasks", "slow_tasks", "calls", "mink_iter", "pin_iter"):
        if getattr(args, name) < 1:
            p.error(f"--{name.replace('_', '-')} must be >= 1")
    if args.rounds < 0:
        p.error("--rounds must be >= 0")
    return args


def main(argv: list[str] | None = None) -> dict[str, Any]:
    """Run the benchmark, print it, optionally write JSON; returns the document."""
    args = parse(argv)
    opts = Options(
        args.tasks,
        min(args.slow_tasks, args.tasks),
        args.rounds,
        args.calls,
        args.seed,
        tuple(args.peers),
        args.mink_iter,
        args.pin_iter,
    )
    arms = discover(args.examples, args.arms)
    meta = {
        **machine(),
        "options": asdict(opts),
        "arms": [a.name for a in arms],
        "tolerance": {"tol": TOL, "slack": SLACK, "ours": tolerance_kwargs("pose")},
        "loadavg_start": os.getloadavg(),
    }
    print(
        f"TRAC-IK protocol: {opts.tasks} targets per arm (seed {opts.seed}), every query from "
        f"the nominal pose, {TOL:g} m per axis and {TOL:g} rad, checked by a fresh MuJoCo "
        f"model; ours: solve(..., {tolerance_kwargs('pose')}); mink and pinocchio on the "
        f"first {opts.slow_tasks} targets"
    )
    tree = meta["git"]
    print(
        f"tree: commit {tree['commit'][:10]}, {tree['uncommitted_solver_model_files']} "
        "uncommitted files under solvers/ and models/"
    )
    print(
        f"machine: {meta['cpu']}, {meta['cores']} cores, load average "
        f"{meta['loadavg_start'][0]:.2f}; "
        + ", ".join(f"{k} {v}" for k, v in meta["versions"].items())
    )
    start, results = time.perf_counter(), []
    for arm in arms:
        result = run_arm(arm, opts)
        result["verdicts"] = all_verdicts(result)
        print_result(result)
        results.append(result)
    false = [
        (r.arm, r.kind, r.solver, r.false_success)
        for res in results
        for r in res["rows"]
        if r.false_success
    ]
    print(f"\nfalse successes: {false or 'none'}")
    meta.update(loadavg_end=os.getloadavg(), runtime_s=time.perf_counter() - start)
    print(f"load average at end {meta['loadavg_end'][0]:.2f}; runtime {meta['runtime_s']:.0f} s")
    doc = {
        "meta": meta,
        "results": [{**res, "rows": [asdict(r) for r in res["rows"]]} for res in results],
    }
    if args.json_path:
        atomic_write_json(args.json_path, doc)
        print(f"wrote {args.json_path}")
    return doc


if __name__ == "__main__":
    main()
