"""Batched ``solve(..., restarts=20)`` against rtb's default ``ik_LM``, alternating, repeated.

Not a test. Run: ``python benchmarks/bench_solve.py [--rounds 5] [--tasks 1000] [--load 0|1]
[--json FILE]`` (rtb comes with the ``bench`` extra).

The tasks and the success check are ``benchmarks/peers.py``'s (PUMA positional, 1000 seeded
tasks, ``|e| <= 1e-6`` m and the joints within their limits, checked with our FK). One round
times, on the same tasks and in this order: ours with one thread (``numba.set_num_threads(1)``;
the median of 15 calls), ours with two threads (median of 15), rtb (median of 3 runs over all
tasks). Before the first round each thread setting is warmed up with 16 calls, so that the
thread policy (:class:`jacobian_ik.solvers.fast.Pace`) has seen both drivers. Reported: per
round the ratios to rtb, and over the rounds their median and minimum, next to the targets of
issue 14. ``--load 1`` runs one competing CPU-bound process (a busy loop) throughout.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path
from typing import Any

import numba
import numpy as np

sys.path.insert(0, str(Path(__file__).parent))
import peers
from load import competing

from jacobian_ik.models import load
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


def _targets(summary: dict[str, Any], rounds: list[dict[str, Any]], load_: int) -> list[str]:
    two, one = summary["two_threads_vs_rtb"], summary["one_thread_vs_rtb"]
    ours_it = float(np.mean([r["ours2"]["mean_iterations"] for r in rounds]))
    rtb_it = float(np.mean([r["rtb"]["mean_iterations"] for r in rounds]))
    last = rounds[-1]
    lines = [
        f"two threads >= 20x rtb (median) and >= 12x every round: median {two['median']:.1f}x,"
        f" min {two['min']:.1f}x -> {'met' if two['median'] >= 20 and two['min'] >= 12 else 'no'}",
        f"one thread >= 10x rtb: median {one['median']:.1f}x -> "
        f"{'met' if one['median'] >= 10 else 'no'}",
        f"mean iterations <= rtb's (rtb: the mean over its runs): {ours_it:.3f} vs "
        f"{rtb_it:.3f} -> {'met' if ours_it <= rtb_it else 'no'}",
        f"success >= rtb's: {100 * last['ours2']['success']:.1f} vs "
        f"{100 * last['rtb']['success']:.1f} %",
    ]
    if load_:
        t = summary["two_vs_one_thread"]
        lines.append(
            f"with a competing process two threads >= 0.9x one: median {t['median']:.2f}x, "
            f"min {t['min']:.2f}x -> {'met' if t['min'] >= 0.9 else 'no'}"
        )
    return lines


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
    variant = next(v for v in peers.rtb_variants(robot) if v.name == "rtb ik_LM default restarts")
    with competing(args.load):
        for threads in (1, 2):  # warm-up: JIT, caches, both drivers seen by the thread policy
            numba.set_num_threads(threads)
            for _ in range(WARMUP_CALLS):
                solve(robot, q0, goal, tol=peers.TOL, restarts=RESTARTS, seed=0)
        variant.solve_one(q0[0], goal[0])
        rounds = []
        for _ in range(args.rounds):
            rounds.append(
                {
                    "ours1": ours(robot, q0, goal, 1),
                    "ours2": ours(robot, q0, goal, 2),
                    "rtb": rtb(robot, q0, goal, variant),
                }
            )
    summary = _summary(rounds)
    print(f"PUMA positional, {args.tasks} tasks, restarts={RESTARTS} vs rtb ik_LM defaults, "
          f"load {args.load}, {args.rounds} alternating rounds")  # fmt: skip
    for i, r in enumerate(rounds):
        print(
            f"  round {i}: ours 1 thread {r['ours1']['solves_per_s']:>9,.0f}/s, 2 threads "
            f"{r['ours2']['solves_per_s']:>9,.0f}/s, rtb {r['rtb']['solves_per_s']:>7,.0f}/s"
        )
    for key in ("one_thread_vs_rtb", "two_threads_vs_rtb", "two_vs_one_thread"):
        print(f"  {key}: median {summary[key]['median']:.2f}x, min {summary[key]['min']:.2f}x")
    print("Targets (issue 14)")
    for line in _targets(summary, rounds, args.load):
        print("  " + line)
    if args.json:
        Path(args.json).write_text(json.dumps({"args": vars(args), "rounds": rounds,
                                               "summary": summary}, indent=2))  # fmt: skip


if __name__ == "__main__":
    main()
