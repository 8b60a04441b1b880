"""How far a causal gate can get: a one-step lookahead gate against the search at several beams.

Not a test. Run: ``python benchmarks/selector_ceiling.py [--episodes 1000] [--seed 4000000]``.
On ``evaluate-selector``'s held-out tasks (task ``i`` = ``reset(seed=seed + i)``), per robot:

* ``lookahead``: at every step, both candidates (transpose, mLM) are stepped on a copy of the state
  and the one whose *actual* next distance is smaller is taken (ties: the transpose). It knows
  more than any gate of the observation (the true outcome of each candidate, not its first-order
  prediction) and is a function of the current state, so it bounds what one-step foresight buys.
* ``search B``: the beam search of ``evaluate-selector``'s ``search`` row
  (:func:`jacobian_ik.train.search.beam_search`) with beam ``B``: two slots always hold the pure
  sequences, the other ``B - 2`` the closest states; beam 3 keeps one sequence beyond them.

Success % and mean iterations (failures count the budget), as ``evaluate-selector``.
"""

from __future__ import annotations

import argparse

import numpy as np

from jacobian_ik.envs import SELECT_DEFAULTS, MethodSelectEnv
from jacobian_ik.train.rollout import held_out_tasks
from jacobian_ik.train.search import beam_search
from jacobian_ik.train.splits import REPORT_TEST

ROBOTS = ("planar3", "planar4", "scara", "puma")
BEAMS = (3, 4, 16, 64)


def lookahead(env: MethodSelectEnv, tasks: tuple[np.ndarray, np.ndarray], budget: int) -> dict:
    """The one-step lookahead gate's rollout: ``success`` and ``iterations`` per task."""
    core, look = env.core.like(), env.core.like()
    core.set_tasks(*tasks)
    n, k = core.q.shape[0], core.k
    done = core.dist <= env.tolerance
    iterations = np.zeros(n, dtype=int)
    for _ in range(budget):
        if done.all():
            break
        look.set_tasks(np.repeat(core.q, k, axis=0), np.repeat(core.goal, k, axis=0))
        look.step(np.tile(np.arange(k), n))
        actions = np.argmin(look.dist.reshape(n, k), axis=1)  # (first index on ties)
        active = ~done
        core.step(actions, active)
        iterations += active
        done |= core.dist <= env.tolerance
    return {"success": core.dist <= env.tolerance, "iterations": iterations}


def summary(out: dict, budget: int) -> str:
    """``success %, mean iterations`` (failures at the budget)."""
    ok = np.asarray(out["success"], dtype=bool)
    iterations = np.where(ok, out["iterations"], budget)
    return f"{100 * ok.mean():5.1f}, {iterations.mean():6.1f}"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--episodes", type=int, default=1000, help="held-out tasks per robot")
    parser.add_argument(
        "--seed", type=int, default=REPORT_TEST.start, help="seed of the first task"
    )
    args = parser.parse_args()
    print("robot    " + "  ".join(["lookahead     "] + [f"search {b:<7}" for b in BEAMS]))
    for robot in ROBOTS:
        env = MethodSelectEnv(robot=robot)
        budget = SELECT_DEFAULTS[robot].max_episode_steps
        tasks = held_out_tasks(env, args.episodes, args.seed)
        cells = [summary(lookahead(env, tasks, budget), budget)]
        cells += [summary(beam_search(env, tasks, budget, beam), budget) for beam in BEAMS]
        print(f"{robot:<8} " + "  ".join(f"{c:<14}" for c in cells))


if __name__ == "__main__":
    main()
