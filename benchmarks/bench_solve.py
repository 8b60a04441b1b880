"""Batched ``solve(..., restarts=20)`` against rtb's default ``ik_LM``, alternating, repeated.

Not a test. Run: ``python benchmarks/bench_solve.py [--rounds 5] [--tasks 1000] [--load 0|1]
[--json FILE]`` (rtb comes with the ``bench`` extra); ``benchmarks/peers.py`` runs it quiet and
with one competing process and prints the speed targets.

The tasks and the success check are ``benchmarks/peers.py``'s (PUMA positional, 1000 seeded
tasks, ``|e| <= 1e-6`` m and the joints within their limits, checked with our FK). One round
times, on the same tasks and in this order: ours with one thread (``numba.set_num_threads(1)``;
the median of 15 calls), ours with two threads (median of 15), rtb (median of 3 runs over all
tasks). Before the first round each thread setting is warmed up with 16 calls, so that the
thread policy (:class:`jacobian_ik.solvers.kernel.Pace`) has seen both drivers. Reported: per
round the ratios to rtb, and over the rounds their median and minimum, next to the speed
targets. ``--load 1`` runs one competing CPU-bound process (a busy loop) throughout.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path
from typing import Any

import numba
import numpy as np

sys.path.insert(0, str(Path(__file__).parent))
import peers
from adapters import rtb as rtb_adapter
from load import competing

from jacobian_ik.models import load
from jacobian_ik.models.atomic import atomic_write_json
from jacobian_ik.solvers import solve

RESTARTS = 20
CALLS_OURS, CALLS_RTB, WARMUP_CALLS = 15, 3, 16


def ours(robot: Any, q0: np.ndarray, goal: np.ndarray, threads: int) -> dict[str, float]:
    """Median solves/s of ``CALLS_OURS`` batched calls with ``threads`` threads."""
    numba.set_num_threads(threads)
    seconds = []
    for _ in range(CALLS_OURS):
        start = time.perf_counter()
        res = solve(robot, q0, goal, tol=peers.TOL, restarts=RESTARTS, seed=0)
        seconds.append(time.perf_counter() - start)
    row = peers.Row(f"ours {threads}", tasks=len(q0))
    peers.score(robot, row, res.q, goal)
    return {
        "solves_per_s": len(q0) / float(np.median(seconds)),
        "success": row.success_pct / 100.0,
        "mean_iterations": float(np.mean(res.iterations)),
    }


def rtb(robot: Any, q0: np.ndarray, goal: np.ndarray, variant: Any) -> dict[str, float]:
    """Median solves/s of ``CALLS_RTB`` runs of rtb over all tasks (one call per task)."""
    seconds, iterations = [], []
    for _ in range(CALLS_RTB):
        start = time.perf_counter()
        out = [variant.solve_one(q0[i], goal[i]) for i in range(len(q0))]
        seconds.append(time.perf_counter() - start)
        iterations += [int(it) for _, it in out]  # (rtb's restarts are random: every run)
    qs = [np.asarray(q, dtype=float) for q, _ in out]
    row = peers.Row("rtb", tasks=len(q0))
    peers.score(robot, row, np.stack(qs), goal)
    return {
        "solves_per_s": len(q0) / float(np.median(seconds)),
        "success": row.success_pct / 100.0,
        "mean_iterations": float(np.mean(iterations)),
    }


def _summary(rounds: list[dict[str, Any]]) -> dict[str, Any]:
    r1 = [r["ours1"]["solves_per_s"] / r["rtb"]["solves_per_s"] for r in rounds]
    r2 = [r["ours2"]["solves_per_s"] / r["rtb"]["solves_per_s"] for r in rounds]
    two_one = [r["ours2"]["solves_per_s"] / r["ours1"]["solves_per_s"] for r in rounds]
    return {
        "one_thread_vs_rtb": {"median": float(np.median(r1)), "min": float(np.min(r1))},
        "two_threads_vs_rtb": {"median": float(np.median(r2)), "min": float(np.min(r2))},
        "two_vs_one_thread": {"median": float(np.median(two_one)), "min": float(np.min(two_one))},
        "per_round": {"one_thread": r1, "two_threads": r2, "two_vs_one": two_one},
    }


def targets(
    quiet: dict[str, Any] | None, loaded: dict[str, Any] | None, reproduce_s: float | None
) -> list[str]:
    """The speed targets from a quiet and a loaded :func:`run` (either may be None) and the
    warm ``reproduce`` wall time, each line ending ``-> met`` or ``-> no``."""
    lines = []
    if quiet is not None:
        two, one = quiet["summary"]["two_threads_vs_rtb"], quiet["summary"]["one_thread_vs_rtb"]
        rounds = quiet["rounds"]
        ours_it = float(np.mean([r["ours2"]["mean_iterations"] for r in rounds]))
        rtb_it = float(np.mean([r["rtb"]["mean_iterations"] for r in rounds]))
        ours_ok = min(r["ours2"]["success"] for r in rounds)
        rtb_ok = min(r["rtb"]["success"] for r in rounds)
        met = two["median"] >= 20 and two["min"] >= 12 and ours_ok >= rtb_ok
        lines += [
            f"two threads >= 20x rtb (median) and >= 12x every round, success >= rtb's: median"
            f" {two['median']:.1f}x, min {two['min']:.1f}x, success {100 * ours_ok:.1f} vs "
            f"{100 * rtb_ok:.1f} % -> {'met' if met else 'no'}",
            f"one thread >= 10x rtb: median {one['median']:.1f}x -> "
            f"{'met' if one['median'] >= 10 else 'no'}",
            f"mean iterations <= rtb's (rtb: the mean over its runs): {ours_it:.3f} vs "
            f"{rtb_it:.3f} -> {'met' if ours_it <= rtb_it else 'no'}",
        ]
    if loaded is not None:
        t = loaded["summary"]["two_vs_one_thread"]
        lines.append(
            f"with a competing process two threads >= 0.9x one (every round): median "
            f"{t['median']:.3f}x, min {t['min']:.3f}x -> {'met' if t['min'] >= 0.9 else 'no'}"
        )
    if reproduce_s is not None:
        lines.append(
            f"jacobian-ik reproduce (all tables and figures, warm) <= 10 s: {reproduce_s:.1f} s"
            f" -> {'met' if reproduce_s <= 10 else 'no'}"
        )
    return lines


def run(robot: Any, q0: np.ndarray, goal: np.ndarray, rounds: int, load_: int) -> dict[str, Any]:
    """The alternating protocol (module docstring) with ``load_`` competing processes:
    ``{"load", "rounds": [{"ours1", "ours2", "rtb"}, ...], "summary"}``."""
    variants = rtb_adapter.puma_variants(robot, peers.TOL)
    variant = next(v for v in variants if v.name == "rtb ik_LM default restarts")
    threads_before = numba.get_num_threads()
    try:
        with competing(load_):
            for threads in (1, 2):  # warm-up: JIT, caches, both drivers seen by the policy
                numba.set_num_threads(threads)
                for _ in range(WARMUP_CALLS):
                    solve(robot, q0, goal, tol=peers.TOL, restarts=RESTARTS, seed=0)
            variant.solve_one(q0[0], goal[0])
            done = [
                {
                    "ours1": ours(robot, q0, goal, 1),
                    "ours2": ours(robot, q0, goal, 2),
                    "rtb": rtb(robot, q0, goal, variant),
                }
                for _ in range(rounds)
            ]
    finally:
        numba.set_num_threads(threads_before)
    return {"load": load_, "rounds": done, "summary": _summary(done)}


def print_run(result: dict[str, Any], tasks: int) -> None:
    """Each round's solves/s and the ratios' median and minimum."""
    rounds, summary = result["rounds"], result["summary"]
    print(f"PUMA positional, {tasks} tasks, restarts={RESTARTS} vs rtb ik_LM defaults, "
          f"{result['load']} competing process(es), {len(rounds)} alternating rounds")  # fmt: skip
    for i, r in enumerate(rounds):
        print(
            f"  round {i}: ours 1 thread {r['ours1']['solves_per_s']:>9,.0f}/s, 2 threads "
            f"{r['ours2']['solves_per_s']:>9,.0f}/s, rtb {r['rtb']['solves_per_s']:>7,.0f}/s"
        )
    for key in ("one_thread_vs_rtb", "two_threads_vs_rtb", "two_vs_one_thread"):
        print(f"  {key}: median {summary[key]['median']:.2f}x, min {summary[key]['min']:.2f}x")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--rounds", type=int, default=5)
    parser.add_argument("--tasks", type=int, default=1000)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--load", type=int, default=0, choices=(0, 1))
    parser.add_argument("--json", default=None)
    args = parser.parse_args()
    robot = load("puma")
    q0, goal = peers.make_tasks(robot, args.tasks, args.seed)
    result = run(robot, q0, goal, args.rounds, args.load)
    print_run(result, args.tasks)
    print("Targets (speed against rtb)")
    quiet, loaded = (None, result) if args.load else (result, None)
    for line in targets(quiet, loaded, None):
        print("  " + line)
    if args.json:
        atomic_write_json(args.json, {"args": vars(args), **result})


if __name__ == "__main__":
    main()
