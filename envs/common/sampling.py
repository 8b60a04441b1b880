"""Task-space arithmetic of the envs and goal sampling (batch-first numpy).

Angular task coordinates (an orientation angle of the task, ``robot.angular_task``) are compared
modulo 2 pi: the task error ``goal - k(q)`` is wrapped into ``[-pi, pi)`` on those rows, and the
task position and goal are reported wrapped. The joint configuration itself is kept unwrapped.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator
from contextlib import contextmanager
from typing import Any

import numpy as np
from gymnasium.utils import seeding

from ...models import InvalidInputError, Robot

__all__ = [
    "GOAL_MODES",
    "reseeded",
    "rng_rollback",
    "rngs_rollback",
    "sample_goal",
    "sample_goals",
    "task_distance",
    "task_error",
    "wrap_angle",
    "wrap_task",
]

#: How an episode's goal is chosen: drawn by :func:`sample_goal`, or passed as a reset option.
GOAL_MODES = ("random", "fixed")


def wrap_angle(a: np.ndarray) -> np.ndarray:
    """Angles wrapped into ``[-pi, pi)`` [rad]."""
    return np.remainder(a + np.pi, 2.0 * np.pi) - np.pi


def task_error(x: np.ndarray, goal: np.ndarray, robot: Robot) -> np.ndarray:
    """The env's task error ``(..., m)``: ``goal - x`` with ``robot``'s angular rows wrapped
    into ``[-pi, pi)``; a full-pose robot's own error
    (:meth:`jacobian_ik.models.Robot.task_error`: position difference and rotation vector)."""
    if robot.pose:
        return robot.task_error(x, goal)
    e = goal - x
    return np.where(robot.angular_task, wrap_angle(e), e)


def task_distance(x: np.ndarray, goal: np.ndarray, robot: Robot) -> np.ndarray:
    """``|e|`` ``(...)`` of :func:`task_error` (one formula for every batch size)."""
    e = task_error(x, goal, robot)
    return np.sqrt(np.sum(e * e, axis=-1))


def wrap_task(x: np.ndarray, robot: Robot) -> np.ndarray:
    """Task positions ``(..., m)`` with ``robot``'s angular rows wrapped into ``[-pi, pi)`` (a
    pose, position and quaternion, is returned as it is)."""
    if robot.pose:
        return x
    return np.where(robot.angular_task, wrap_angle(x), x)


def sample_goal(
    robot: Robot,
    rng: np.random.Generator,
    q0: np.ndarray,
    x0: np.ndarray,
    distance: tuple[float, float],
    spread: float,
    batch: int = 16,
    max_batches: int = 1000,
    fk: Callable[[np.ndarray], np.ndarray] | None = None,
) -> np.ndarray:
    """A reachable goal ``k(q_g)`` at a task distance in ``distance`` from ``x0 = k(q0)``.

    ``q_g`` is drawn uniformly from the box ``[q0 - spread, q0 + spread]`` intersected with the
    joint limits (``spread = pi`` makes the free joints uniform on the circle, so the goal is
    the image of a configuration uniform within the limits). Candidates are drawn ``batch`` at a
    time from ``rng``; the first whose task distance (angular rows wrapped) lies in
    ``[low, high]`` is returned, angles wrapped.

    ``fk`` replaces ``robot.fk`` (the compiled kinematics of the env's kernel).

    Raises:
        InvalidInputError: no candidate in ``batch * max_batches`` draws (a range that is too
            narrow or too far for ``spread``), naming ``goal_distance`` and ``goal_spread``.
    """
    args = (distance, spread, batch, max_batches, fk)
    return sample_goals(robot, [rng], q0[None], x0[None], *args)[0]


def sample_goals(
    robot: Robot,
    rngs: list[np.random.Generator],
    q0: np.ndarray,
    x0: np.ndarray,
    distance: tuple[float, float],
    spread: float,
    batch: int = 16,
    max_batches: int = 1000,
    fk: Callable[[np.ndarray], np.ndarray] | None = None,
) -> np.ndarray:
    """:func:`sample_goal` for ``r`` tasks at once: ``q0 (r, n)``, ``x0 (r, m)``, task ``i``
    drawing from ``rngs[i]``; goals ``(r, m)``.

    Each task draws exactly what :func:`sample_goal` would (batches of ``batch`` from its own
    generator until one candidate is in range), but the candidates of all pending tasks go
    through one kinematics call per round.
    """
    low, high = distance
    lo = np.where(robot.limited, np.maximum(robot.lower, q0 - spread), q0 - spread)
    hi = np.where(robot.limited, np.minimum(robot.upper, q0 + spread), q0 + spread)
    goals = np.empty((q0.shape[0], robot.goal_dim))
    pending = np.arange(q0.shape[0])
    for _ in range(max_batches):
        if pending.size == 0:
            return goals
        qg = np.stack([rngs[i].uniform(lo[i], hi[i], size=(batch, robot.n)) for i in pending])
        flat = qg.reshape(-1, robot.n)
        xg = (robot.fk(flat) if fk is None else fk(flat)).reshape(pending.size, batch, -1)
        dist = task_distance(x0[pending, None, :], xg, robot)
        ok = (dist >= low) & (dist <= high)
        found = ok.any(axis=1)
        first = np.argmax(ok, axis=1)
        rows = np.flatnonzero(found)
        goals[pending[rows]] = wrap_task(xg[rows, first[rows]], robot)
        pending = pending[~found]
    if pending.size == 0:
        return goals
    raise InvalidInputError(
        f"no goal at a task distance in `goal_distance` {distance} from the start found for "
        f"{robot.name!r} in {batch * max_batches} draws within `goal_spread` {spread:g} of it "
        "per joint; widen `goal_distance` or `goal_spread`"
    )


@contextmanager
def rng_rollback(env: Any) -> Iterator[None]:
    """Put a Gymnasium env's generator back (object, seed and state) if the block raises.

    ``gym.Env.reset(seed=...)`` replaces ``env._np_random`` and drawing advances it; a reset that
    fails after that (a goal range no candidate reaches) must leave the env as it was.
    """
    keys = ("_np_random", "_np_random_seed")
    saved = {key: env.__dict__[key] for key in keys if key in env.__dict__}
    gen = saved.get("_np_random")
    state = None if gen is None else gen.bit_generator.state
    try:
        yield
    except BaseException:
        for key in keys:  # as before: the instance's own values or the class defaults
            env.__dict__.pop(key, None)
        env.__dict__.update(saved)
        if gen is not None:
            gen.bit_generator.state = state
        raise


def reseeded(
    current: list[np.random.Generator] | None, seeds: list[int | None], mask: np.ndarray
) -> list[np.random.Generator]:
    """A vector env's sub-env generators after ``reset(seed=...)``: a new list, in which the
    masked sub-envs given a seed get a new generator and the others keep theirs (``current``
    None: the first reset, every sub-env gets one)."""
    if current is None:
        return [seeding.np_random(s)[0] for s in seeds]
    return [
        seeding.np_random(s)[0] if s is not None and mask[i] else rng
        for i, (s, rng) in enumerate(zip(seeds, current))
    ]


@contextmanager
def rngs_rollback(rngs: list[np.random.Generator]) -> Iterator[None]:
    """Put every generator of ``rngs`` back to its state if the block raises."""
    states = [rng.bit_generator.state for rng in rngs]
    try:
        yield
    except BaseException:
        for rng, state in zip(rngs, states):
            rng.bit_generator.state = state
        raise
