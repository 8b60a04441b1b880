"""The search ceiling of a gate: the best method sequence a planner finds per task (beam search).

A gate chooses, at every iteration, one of the candidate methods; its best possible outcome on a
task is the best sequence of choices. :func:`beam_search` looks for it with the env's own step
rule (:class:`jacobian_ik.envs.SelectCore`, on the compiled kernel where it applies): every beam
state is expanded by every candidate, the children ranked by distance, the best ``beam`` kept.
Two slots are reserved for the pure sequences (always the same method), so on every task the
search is at least as good as the ``oracle`` (the better pure method with hindsight). A task is
solved at the first depth where any beam state is within the tolerance, which is then its
iteration count (ties by iterations are thereby resolved: every state of a depth has the same).

The search knows the future (it simulates every choice); it is the reference to measure gates
against, not a policy. It is not a proven ceiling: ranking by distance drops sequences that are
not among the ``beam`` closest for a while but solve the task later, so a gate can solve a task
the search misses (on the planar3 and the planar4 the shipped agent, resp. its distilled gate,
solve slightly more of the test tasks), and a wider beam is not always better.
"""

from __future__ import annotations

import numpy as np

from ..envs import MethodSelectEnv, SelectCore

__all__ = ["DEFAULT_BEAM", "beam_search"]

#: Beam width (states kept per task and depth).
DEFAULT_BEAM = 64


def _keep(d: np.ndarray, k: int, beam: int) -> np.ndarray:
    """Children to keep ``(r, beam)`` of the children's distances ``d (r, beam * k)``: slot
    ``i < k`` keeps the child of slot ``i`` by method ``i`` (the pure sequences), the other
    slots the closest of the remaining children."""
    pure = np.arange(k) * k + np.arange(k)
    keep = np.empty((d.shape[0], beam), dtype=int)
    keep[:, :k] = pure
    ranking = d.copy()
    ranking[:, pure] = np.inf  # (kept already)
    keep[:, k:] = np.argsort(ranking, axis=1, kind="stable")[:, : beam - k]
    return keep


def _children(
    core: SelectCore, q: np.ndarray, goal: np.ndarray, mlm: int
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Every state of ``q (r, beam, n)`` stepped by every method: distances ``(r, beam * k)``,
    configurations ``(r, beam * k, n)`` and the step's counts ``(r, beam * k, 3)`` (operations,
    ascents, mLM steps)."""
    r, beam, n = q.shape
    k = core.k
    core.set_tasks(np.repeat(q, k, axis=1).reshape(-1, n), np.repeat(goal, beam * k, axis=0))
    prev = core.dist.copy()
    actions = np.tile(np.arange(k), r * beam)
    facts = core.step(actions)
    counts = np.stack([facts["ops"], core.dist > prev, actions == mlm], axis=-1)
    return (
        core.dist.reshape(r, beam * k),
        core.q.reshape(r, beam * k, n),
        counts.reshape(r, beam * k, 3).astype(float),
    )


def beam_search(
    env: MethodSelectEnv,
    tasks: tuple[np.ndarray, np.ndarray],
    max_steps: int,
    beam: int = DEFAULT_BEAM,
) -> dict[str, np.ndarray]:
    """Per-task arrays of the best sequence found (the keys of ``rollout``'s result, and
    ``distance``: the closest distance reached).

    Args:
        env: A selector env (its robot, action set, step rule and tolerance are used).
        tasks: ``(q0, goal)`` (``evaluate-selector``'s held-out tasks).
        max_steps: Iteration budget.
        beam: States kept per task and depth (at least the number of methods).
    """
    q0, goal = tasks
    n_tasks, k = q0.shape[0], len(env.methods)
    beam = max(int(beam), k)
    core = env.core.like()
    mlm = env.methods.index("mlm") if "mlm" in env.methods else -1
    core.set_tasks(q0, goal)
    # beam states (tasks, beam): q, distance and the path's counts; all slots start at q0
    q = np.repeat(q0[:, None, :], beam, axis=1)
    dist = np.repeat(core.dist[:, None], beam, axis=1)
    counts = np.zeros((n_tasks, beam, 3))
    iterations = np.full(n_tasks, max_steps)
    iterations[core.dist <= env.tolerance] = 0
    best = np.zeros((n_tasks, 3))
    for depth in range(1, max_steps + 1):
        rows = np.flatnonzero(iterations == max_steps)
        if rows.size == 0:
            break
        d, new_q, step = _children(core, q[rows], goal[rows], mlm)
        keep = _keep(d, k, beam)
        parent = keep // k
        q[rows] = np.take_along_axis(new_q, keep[..., None], axis=1)
        counts[rows] = np.take_along_axis(counts[rows], parent[..., None], axis=1)
        counts[rows] += np.take_along_axis(step, keep[..., None], axis=1)
        dist[rows] = np.take_along_axis(d, keep, axis=1)
        hit = dist[rows] <= env.tolerance
        solved = hit.any(axis=1)
        done = rows[solved]
        best[done] = counts[done, np.argmax(hit[solved], axis=1)]
        iterations[done] = depth
    success = dist.min(axis=1) <= env.tolerance
    failed = np.flatnonzero(~success)
    best[failed] = counts[failed, np.argmin(dist[failed], axis=1)]  # the closest state's
    return {
        "success": success,
        "iterations": iterations,
        "ops": best[:, 0],
        "ascents": best[:, 1].astype(int),
        "mlm_steps": best[:, 2].astype(int),
        "distance": dist.min(axis=1),
    }
