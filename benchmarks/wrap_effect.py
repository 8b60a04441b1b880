"""The wrap rule's effect (``solvers/limits.py``): the UR5e's position tasks solved with its
joints wrapping (as loaded) and with the same limits blocking.

    python benchmarks/wrap_effect.py [--tasks 1000] [--tol 1e-4]

``models/examples/ur5e.xml`` (every joint +-2 pi, so every hinge wraps), position task. Goals:
FK of configurations uniform within the limits (seed 0); starts uniform within the limits
(seed 1); ``solve(robot, q0, goals, tol=tol)`` with the defaults otherwise (levenberg, no
restarts). Then the same tasks on the same arm with ``RobotSpec.wraps`` False
(``dataclasses.replace`` of its spec), where every limited joint blocks: clipped at its bound
and locked by the active set, as on the paper's robots.
"""

from __future__ import annotations

import argparse
import dataclasses
from pathlib import Path

import numpy as np

from jacobian_ik.models import load
from jacobian_ik.models.chain import ChainRobot
from jacobian_ik.solvers import solve
from jacobian_ik.solvers.limits import wrapping

HEADER = (
    "| joints | wrapping joints | solved % | ends at a limit | stalled | max_iter "
    "| mean it (solved) |"
)
UR5E = Path(__file__).resolve().parents[1] / "models" / "examples" / "ur5e.xml"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--tasks", type=int, default=1000)
    parser.add_argument("--tol", type=float, default=1e-4)
    args = parser.parse_args()
    wraps = load(UR5E, task="position")
    blocks = ChainRobot(dataclasses.replace(wraps.spec, wraps=False))
    goals = wraps.fk(wraps.random_q(np.random.default_rng(0), args.tasks))
    q0 = wraps.random_q(np.random.default_rng(1), args.tasks)
    print(f"ur5e.xml, position task: {args.tasks} goals (seed 0), starts (seed 1), tol {args.tol}")
    print(HEADER)
    print("|---|---|---|---|---|---|---|")
    for label, robot in (("wrap (as loaded)", wraps), ("block (wraps=False)", blocks)):
        res = solve(robot, q0, goals, tol=args.tol)
        status = np.asarray(res.status)
        ok = status == "converged"
        assert np.all(robot.within_limits(res.q))
        ends = " | ".join(str(int(np.sum(status == s))) for s in ("limit", "stalled", "max_iter"))
        its = np.asarray(res.iterations)[ok].mean()
        print(
            f"| {label} | {int(wrapping(robot).sum())} of {robot.n} | {100 * ok.mean():.1f} | "
            f"{ends} | {its:.1f} |"
        )


if __name__ == "__main__":
    main()
