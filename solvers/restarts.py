"""Restarts, written once for both engines: the draw of the starts and the keep-the-best rule.

A task that did not converge is re-solved from its own list of random starts within the limits
(:func:`draw_starts`, all drawn at once from the seed, so both engines try the same starts),
attempt after attempt until one converges; :func:`keeps` decides which attempt is kept. The
starts are tried nearest first (:func:`nearest_first`: by the distance of their end effector to
the goal; equal distances in drawing order): a start whose k(q) is already near the goal is more
often in the goal's arm branch. Chosen on 2000 random reachable tasks per robot (seed 123, not
the benchmark's tasks), with ``restarts=20``: mean iterations over all attempts, drawing order
-> nearest first, PUMA 11.20 -> 9.70, planar4 12.98 -> 12.12, SCARA and planar3 unchanged (5.25,
6.40), 100 % solved either way (with the former damping scale 0.5: PUMA 14.05 -> 11.95, planar4
24.95 -> 21.24); the price is one forward kinematics per start of a task that needs restarts. The
numpy engine runs the attempts round by round over all failed tasks (:func:`rounds`); the
compiled engine runs each task's attempts inside one parallel kernel
(:func:`jacobian_ik.solvers.fast.restart_kernel`) with the same :func:`keeps` compiled and the
same order (tested).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np

from ..models import Robot
from ..models.compiled import nb
from . import rules
from .loop import Attempt
from .options import SolveOptions

__all__ = [
    "AttemptFn",
    "RestartFn",
    "draw_starts",
    "keeps",
    "nearest_first",
    "rounds",
    "with_restarts",
]

#: One attempt of an engine: ``(q_start (N, n), goals (N, m), patience) -> Attempt``.
AttemptFn = Callable[[np.ndarray, np.ndarray, int], Attempt]

#: An engine's restart loop: ``(starts (K, R, n), goals (K, m), patience, best, rows)``; it
#: updates the rows ``rows`` of the kept attempt ``best`` in place.
RestartFn = Callable[[np.ndarray, np.ndarray, int, Attempt, np.ndarray], None]


def keeps(status: Any, error: Any, best_error: Any) -> Any:
    """The restart rule: an attempt replaces the kept one where it converged or ended closer
    (scalars in the kernel, arrays in numpy)."""
    return (status == rules.CONVERGED) | (error < best_error)


if nb is not None:
    keeps_compiled = nb.njit(cache=True)(keeps)


def draw_starts(robot: Robot, count: int, restarts: int, seed: int | None) -> np.ndarray:
    """Start configurations ``(count, restarts, n)`` drawn uniformly within the limits.

    Joint by joint (one ``(count, restarts)`` block of uniforms per joint, scaled into its
    range): as fast as the draw itself, whereas scaling ``(count, restarts, n)`` draws by the
    ``(n,)`` ranges ran numpy's inner loop over n = 5 values at a time and took 3x as long, about
    a tenth of a batched solve's time."""
    u = np.random.default_rng(seed).random((robot.n, count, restarts))
    lower, span = robot.lower[:, None, None], (robot.upper - robot.lower)[:, None, None]
    return np.ascontiguousarray(np.moveaxis(lower + span * u, 0, -1))


def nearest_first(robot: Robot, starts: np.ndarray, goals: np.ndarray) -> np.ndarray:
    """``starts (K, R, n)`` reordered per task by ``|k(start) - goal|`` (stable: ties keep the
    drawing order), the order in which both engines try them."""
    dist = np.linalg.norm(robot.task_error(robot.fk(starts), goals[:, None, :]), axis=-1)
    order = np.argsort(dist, axis=-1, kind="stable")
    return np.take_along_axis(starts, order[..., None], axis=1)


def with_restarts(
    run: RestartFn, robot: Robot, opts: SolveOptions, goals: np.ndarray, first: Attempt
) -> Attempt:
    """Re-solve each task of ``first`` that did not converge from up to ``opts.restarts``
    starts (:func:`draw_starts` from ``opts.seed``) with :attr:`SolveOptions.restart_patience`,
    until one converges, keeping the attempt :func:`keeps` chooses. Updates and returns
    ``first``; ``iterations`` and ``fallbacks`` count all attempts. With ``max_iter = 0`` no
    attempt can iterate, so none is made (the result is ``q0``)."""
    if not opts.restarts or opts.max_iter == 0:
        return first
    bad = np.flatnonzero(first.status != rules.CONVERGED)
    if len(bad):
        starts = draw_starts(robot, len(bad), opts.restarts, opts.seed)
        run(starts, goals[bad], opts.restart_patience, first, bad)
    return first


def rounds(
    attempt: AttemptFn,
    robot: Robot,
    starts: np.ndarray,
    goals: np.ndarray,
    patience: int,
    best: Attempt,
    rows: np.ndarray,
) -> None:
    """The restart loop for a batch engine: attempt ``r`` (of the starts :func:`nearest_first`
    orders) for every task still unconverged."""
    starts = nearest_first(robot, starts, goals)
    todo = np.arange(len(rows))
    for r in range(starts.shape[1]):
        if todo.size == 0:
            break
        trial = attempt(starts[todo, r].copy(), goals[todo], patience)
        sub = rows[todo]
        better = keeps(trial.status, trial.error, best.error[sub])
        keep = sub[better]
        best.q[keep], best.status[keep] = trial.q[better], trial.status[better]
        best.error[keep] = trial.error[better]
        best.iterations[sub] += trial.iterations
        best.fallbacks[sub] += trial.fallbacks
        todo = todo[trial.status != rules.CONVERGED]
