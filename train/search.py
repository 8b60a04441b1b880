"""The search ceiling of a gate: the best method sequence a planner finds per task (beam search).

A gate chooses, at every iteration, one of the candidate methods; its best possible outcome on a
task is the best sequence of choices. :func:`beam_search` looks for it with the env's own step
rule (:class:`jacobian_ik.envs.SelectCore`, on the compiled kernel where it applies): every beam
state is expanded by every candidate, the children ranked by distance, the best ``beam`` kept.
Two slots are reserved for the pure sequences (always the same method), so on every task the
search is at least as good as the ``oracle`` (the better pure method with hindsight). A task is
solved at the first depth where any beam state is within the tolerance, which is then its
iteration count (ties by iterations are thereby resolved: every state of a depth has the same).

The search knows the future (it simulates every choice); it is a ceiling to measure gates
against, not a policy.
"""

from __future__ import annotations

import numpy as np

from ..envs import MethodSelectEnv, SelectCore

__all__ = ["DEFAULT_BEAM", "beam_search"]

#: Beam width (states kept per task and depth).
DEFAULT_BEAM = 64


def _pure_slots(k: int, beam: int) -> np.ndarray:
    """Beam slot ``i < k`` always applies method ``i`` (the pure sequences)."""
    return np.arange(min(k, beam))


def beam_search(
    env: MethodSelectEnv,
    tasks: tuple[np.ndarray, np.ndarray],
    max_steps: int,
    beam: int = DEFAULT_BEAM,
) -> dict[str, np.ndarray]:
    """Per-task arrays of the best sequence found (the keys of ``rollout``'s result).

    Args:
        env: A selector env (its robot, action set, step rule and tolerance are used).
        tasks: ``(q0, goal)`` (``evaluate-selector``'s held-out tasks).
        max_steps: Iteration budget.
        beam: States kept per task and depth (at least the number of methods).
    """
    q0, goal = tasks
    n_tasks, k = q0.shape[0], len(env.methods)
    beam = max(int(beam), k)
    core = SelectCore(
        env.robot, env.methods, env.core.h, env.core.step_space, env.tolerance, env.core.alpha
    )
    mlm = env.methods.index("mlm") if "mlm" in env.methods else -1
    # beam states (tasks, beam): q and the path's counters; all slots start at q0
    q = np.repeat(q0[:, None, :], beam, axis=1)
    ops = np.zeros((n_tasks, beam))
    ascents = np.zeros((n_tasks, beam), dtype=int)
    mlm_steps = np.zeros((n_tasks, beam), dtype=int)
    core.set_tasks(q0, goal)
    bd = np.repeat(core.dist[:, None], beam, axis=1)  # the beam states' distances
    success = core.dist <= env.tolerance
    iterations = np.zeros(n_tasks, dtype=int)
    best = {"ops": np.zeros(n_tasks), "ascents": np.zeros(n_tasks, int)}
    best["mlm"] = np.zeros(n_tasks, int)
    open_ = ~success
    pure = _pure_slots(k, beam)
    for depth in range(1, max_steps + 1):
        rows = np.flatnonzero(open_)
        if rows.size == 0:
            break
        r = rows.size
        parents_q = q[rows]  # (r, beam, n)
        child_q = np.repeat(parents_q, k, axis=1).reshape(-1, env.robot.n)
        child_goal = np.repeat(goal[rows], beam * k, axis=0)
        actions = np.tile(np.arange(k), r * beam)
        core.set_tasks(child_q, child_goal)
        prev = core.dist.copy()
        facts = core.step(actions)
        d = core.dist.reshape(r, beam * k)
        new_q = core.q.reshape(r, beam * k, -1)
        step_ops = facts["ops"].reshape(r, beam * k)
        asc = (core.dist > prev).reshape(r, beam * k)
        parent = np.repeat(np.arange(beam), k)[None, :].repeat(r, axis=0)
        act = actions.reshape(r, beam * k)
        # the pure slots: slot i's child by method i; the rest: the best children by distance
        keep = np.empty((r, beam), dtype=int)
        keep[:, pure] = pure * k + pure
        ranking = d.copy()
        ranking[:, pure * k + pure] = np.inf  # (kept already; the others fill the rest)
        keep[:, pure.size :] = np.argsort(ranking, axis=1, kind="stable")[:, : beam - pure.size]
        pick = np.take_along_axis
        src = pick(parent, keep, axis=1)
        q[rows] = pick(new_q, keep[..., None], axis=1)
        ops[rows] = pick(ops[rows], src, axis=1) + pick(step_ops, keep, axis=1)
        ascents[rows] = pick(ascents[rows], src, axis=1) + pick(asc, keep, axis=1)
        mlm_steps[rows] = pick(mlm_steps[rows], src, axis=1) + pick(act == mlm, keep, axis=1)
        kept_d = pick(d, keep, axis=1)
        bd[rows] = kept_d
        hit = kept_d <= env.tolerance
        solved = hit.any(axis=1)
        for name, arr in (("ops", ops), ("ascents", ascents), ("mlm", mlm_steps)):
            first = np.argmax(hit, axis=1)
            best[name][rows[solved]] = arr[rows[solved], first[solved]]
        success[rows[solved]] = True
        iterations[rows[solved]] = depth
        open_[rows[solved]] = False
    failed = np.flatnonzero(open_)
    iterations[failed] = max_steps
    nearest = np.argmin(bd[failed], axis=1)  # the failed tasks' counters: the closest state's
    for name, arr in (("ops", ops), ("ascents", ascents), ("mlm", mlm_steps)):
        best[name][failed] = arr[failed, nearest]
    return {
        "success": success,
        "iterations": iterations,
        "ops": best["ops"],
        "ascents": best["ascents"],
        "mlm_steps": best["mlm"],
    }
