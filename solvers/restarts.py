"""Restarts, written once for both engines: the policy, the draw of the starts and the
keep-the-best rule.

A task that did not converge is re-solved from its own list of random starts within the limits
(:func:`draw_starts`: a counter-based generator keyed by the seed, so both engines try the same
starts and a task's starts depend on its index in the batch alone),
attempt after attempt until one converges; :func:`keeps` decides which attempt is kept. The
starts are tried nearest first (:func:`nearest_first`: by the distance of their end effector to
the goal; equal distances in drawing order): a start whose k(q) is already near the goal is more
often in the goal's arm branch, which saves iterations for the price of one forward kinematics
per start of a task that needs restarts (measured in docs/solver.md, *Restarts*). An attempt is
given up sooner at a joint limit (:data:`.rules.RESTART_LIMIT_RTOL`, :meth:`Solver.limit_rtol`).
The numpy engine runs the attempts round by round over all failed tasks (:func:`rounds`); the
compiled engine runs each task's first attempt and then, where it failed, its restarts in one
parallel loop (:func:`jacobian_ik.solvers.kernel.restarts_kernel`), drawing each start there
with the same generator (:func:`uniform_compiled`), with the same :func:`keeps` compiled and
the same order (tested).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from functools import lru_cache
from typing import TYPE_CHECKING, Any

import numpy as np

from ..models import Robot
from ..models.checks import check_int
from ..models.jit import nb
from . import rules
from .loop import Attempt

if TYPE_CHECKING:
    from .solver import Solver

__all__ = [
    "AttemptFn",
    "RestartFn",
    "Restarts",
    "draw_starts",
    "keeps",
    "nearest_first",
    "rounds",
    "start_key",
    "uniforms",
    "with_restarts",
]

#: One attempt of an engine: ``(q_start (N, n), goals (N, m), patience) -> Attempt``.
AttemptFn = Callable[[np.ndarray, np.ndarray, int, float], Attempt]

#: An engine's restart loop: ``(starts (K, R, n), goals (K, m), patience, (limit_rtol of the
#: attempts but the last, of the last), best, rows)``; it updates the rows ``rows`` of the kept
#: attempt ``best`` in place.
RestartFn = Callable[[np.ndarray, np.ndarray, int, tuple[float, float], Attempt, np.ndarray], None]


@dataclass(frozen=True)
class Restarts:
    """The restart policy of a solve, validated when made.

    Attributes:
        count: Re-solve each task that did not converge from up to this many random
            configurations within the limits (0: no restarts).
        seed: Seed of the starts (task ``t`` of a batch gets the same starts for the same seed,
            whatever the other tasks do; None: fresh ones every call).
    """

    count: int = 0
    seed: int | None = None

    def __post_init__(self) -> None:
        object.__setattr__(self, "count", check_int("restarts", self.count, 0))
        if self.seed is not None:
            object.__setattr__(self, "seed", check_int("seed", self.seed, 0))


def keeps(status: Any, error: Any, best_error: Any) -> Any:
    """The restart rule: an attempt replaces the kept one where it converged or ended closer
    (scalars in the kernel, arrays in numpy)."""
    return (status == rules.CONVERGED) | (error < best_error)


if nb is not None:
    keeps_compiled = nb.njit(cache=True)(keeps)


#: SplitMix64's constants (Steele, Lea & Flood 2014): the increment and the two multipliers.
GOLDEN = np.uint64(0x9E3779B97F4A7C15)
MIX1 = np.uint64(0xBF58476D1CE4E5B9)
MIX2 = np.uint64(0x94D049BB133111EB)
#: 2^-53: the top 53 bits of a 64-bit word as a float in [0, 1).
UNIT = 2.0**-53


def start_key(seed: int | None) -> np.uint64:
    """The 64-bit key of the restart starts drawn from ``seed`` (numpy's ``SeedSequence``, so
    that every integer seed gets its own well-mixed key; None: fresh entropy, every call)."""
    if seed is None:
        return np.random.SeedSequence().generate_state(1, np.uint64)[0]
    return _seed_key(int(seed))


@lru_cache(maxsize=64)
def _seed_key(seed: int) -> np.uint64:
    return np.random.SeedSequence(seed).generate_state(1, np.uint64)[0]


def uniforms(key: np.uint64, counters: np.ndarray) -> np.ndarray:
    """SplitMix64's outputs for ``counters`` (uint64) under ``key``, as floats in [0, 1): a
    counter-based generator, so any draw can be computed on its own, by either engine (the
    kernel's copy is :func:`uniform_compiled`; the same bits, tested)."""
    with np.errstate(over="ignore"):
        z = key + (counters + np.uint64(1)) * GOLDEN
        z = (z ^ (z >> np.uint64(30))) * MIX1
        z = (z ^ (z >> np.uint64(27))) * MIX2
    z = z ^ (z >> np.uint64(31))
    return (z >> np.uint64(11)).astype(np.float64) * UNIT


def draw_starts(robot: Robot, tasks: np.ndarray, restarts: int, key: np.uint64) -> np.ndarray:
    """The start configurations ``(len(tasks), restarts, n)`` of the batch's tasks ``tasks``
    (their indices in the batch), uniform within the limits: joint j of start r of task t is
    ``lower_j + (upper_j - lower_j) u`` with u the draw number ``(t restarts + r) n + j`` of
    :func:`uniforms`. A task's starts depend on the key and its index alone, not on which other
    tasks needed restarts, and the compiled kernel draws each start where it is needed, inside
    the parallel loop, instead of receiving them (drawing them all up front in numpy costs a
    tenth of a batched solve's time)."""
    n = robot.n
    t = np.asarray(tasks, dtype=np.uint64)[:, None, None]
    r = np.arange(restarts, dtype=np.uint64)[None, :, None]
    j = np.arange(n, dtype=np.uint64)[None, None, :]
    u = uniforms(key, (t * np.uint64(restarts) + r) * np.uint64(n) + j)
    return robot.lower + (robot.upper - robot.lower) * u


if nb is not None:

    @nb.njit(cache=True, inline="always")
    def uniform_compiled(key, counter):
        """:func:`uniforms` of one uint64 ``counter`` (the same operations, bit for bit)."""
        z = key + (counter + np.uint64(1)) * GOLDEN
        z = (z ^ (z >> np.uint64(30))) * MIX1
        z = (z ^ (z >> np.uint64(27))) * MIX2
        z = z ^ (z >> np.uint64(31))
        return np.float64(z >> np.uint64(11)) * UNIT


def nearest_first(robot: Robot, starts: np.ndarray, goals: np.ndarray) -> np.ndarray:
    """``starts (K, R, n)`` reordered per task by ``|k(start) - goal|`` (stable: ties keep the
    drawing order), the order in which both engines try them."""
    dist = np.linalg.norm(robot.task_error(robot.fk(starts), goals[:, None, :]), axis=-1)
    order = np.argsort(dist, axis=-1, kind="stable")
    return np.take_along_axis(starts, order[..., None], axis=1)


def with_restarts(
    run: RestartFn, robot: Robot, opts: Solver, goals: np.ndarray, first: Attempt
) -> Attempt:
    """Re-solve each task of ``first`` that did not converge from up to ``opts.restarts.count``
    starts (:func:`draw_starts` from its seed) with :attr:`Solver.restart_patience`,
    until one converges, keeping the attempt :func:`keeps` chooses. Updates and returns
    ``first``; ``iterations`` and ``fallbacks`` count all attempts. With ``max_iter = 0`` no
    attempt can iterate, so none is made (the result is ``q0``)."""
    if not opts.restarts.count or opts.max_iter == 0:
        return first
    bad = np.flatnonzero(first.status != rules.CONVERGED)
    if len(bad):
        starts = draw_starts(robot, bad, opts.restarts.count, start_key(opts.restarts.seed))
        rtols = (opts.limit_rtol(), opts.limit_rtol(last=True))
        run(starts, goals[bad], opts.restart_patience, rtols, first, bad)
    return first


def rounds(
    attempt: AttemptFn,
    robot: Robot,
    starts: np.ndarray,
    goals: np.ndarray,
    patience: int,
    limit_rtols: tuple[float, float],
    best: Attempt,
    rows: np.ndarray,
) -> None:
    """The restart loop for a batch engine: attempt ``r`` (of the starts :func:`nearest_first`
    orders) for every task still unconverged; ``limit_rtols`` are
    :meth:`Solver.limit_rtol` of the attempts but the last and of the last."""
    starts = nearest_first(robot, starts, goals)
    todo = np.arange(len(rows))
    for r in range(starts.shape[1]):
        if todo.size == 0:
            break
        last = r == starts.shape[1] - 1
        trial = attempt(starts[todo, r].copy(), goals[todo], patience, limit_rtols[last])
        sub = rows[todo]
        better = keeps(trial.status, trial.error, best.error[sub])
        keep = sub[better]
        best.q[keep], best.status[keep] = trial.q[better], trial.status[better]
        best.error[keep] = trial.error[better]
        best.iterations[sub] += trial.iterations
        best.fallbacks[sub] += trial.fallbacks
        todo = todo[trial.status != rules.CONVERGED]
