"""The paper's question on modern arms: every method of the solver on the example 6- and 7-joint
arms (``models/examples/``, loaded from their MJCF files), position and full-pose tasks.

    python benchmarks/any_arm.py [--tasks 500] [--seed 2026]

For each arm: ``tasks`` random reachable goals (FK of configurations uniform within the limits)
and as many random starts within the limits (seed ``seed``), ``solve(..., tol=1e-4, max_iter=1000)``
per method without restarts (joint limits respected), then with ``restarts=20`` for the default
method. Success %, mean iterations with failures counted at the budget, and over solved tasks.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from jacobian_ik.models import load
from jacobian_ik.solvers import METHODS, solve

EXAMPLES = Path(__file__).resolve().parents[1] / "models" / "examples"
ARMS = [("arm6 (UR5 DH, 6 joints)", EXAMPLES / "arm6.xml", "tool"),
        ("arm7 (Panda DH, 7 joints)", EXAMPLES / "arm7.xml", "flange")]  # fmt: skip
BUDGET = 1000


def rows(
    path: Path, site: str, task: str, tasks: int, seed: int
) -> list[tuple[str, float, float, float]]:
    """(method, solved %, mean iterations with failures at the budget, over solved tasks)."""
    robot = load(path, site=site, task=task)
    rng = np.random.default_rng(seed)
    goals = robot.fk(robot.random_q(rng, tasks))
    q0 = robot.random_q(rng, tasks)
    out = []
    runs = [(m, {"alpha": "a1"} if METHODS[m].uses_alpha else {}) for m in METHODS]
    runs.append(("levenberg, restarts=20", {"restarts": 20, "seed": seed}))
    for label, kwargs in runs:
        method = label.split(",")[0]
        res = solve(robot, q0, goals, method, tol=1e-4, max_iter=BUDGET, **kwargs)
        ok = np.asarray(res.status) == "converged"
        its = np.asarray(res.iterations)
        out.append((label, 100 * ok.mean(), np.where(ok, its, BUDGET).mean(), its[ok].mean()))
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--tasks", type=int, default=500)
    parser.add_argument("--seed", type=int, default=2026)
    args = parser.parse_args()
    for task in ("position", "pose"):
        for title, path, site in ARMS:
            unit = "m" if task == "position" else "(m and rad: |e| of position and rotation vector)"
            print(f"{title}, {task} task: {args.tasks} goals, seed {args.seed}, tol 1e-4 {unit}\n")
            print("| method | solved % | mean it (failures at 1000) | mean it (solved) |")
            print("|---|---|---|---|")
            for label, success, mean_it, it in rows(path, site, task, args.tasks, args.seed):
                print(f"| {label} | {success:.1f} | {mean_it:.1f} | {it:.1f} |")
            print()


if __name__ == "__main__":
    main()
