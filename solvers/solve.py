"""The iterative IK solver in one call: ``q <- q + xi J^T B e`` until ``|e| <= tol``.

:func:`solve` takes the settings as keywords and builds a :class:`~.solver.Solver` from them;
the solver and its settings objects are :mod:`.solver`'s.
"""

from __future__ import annotations

import dataclasses

from numpy.typing import ArrayLike

from ..models import InvalidInputError, Robot
from .limits import Limits
from .methods import Method, check_damping_setting
from .restarts import Restarts
from .rules import RESTART_PATIENCE, STALL_RTOL, STATUSES
from .solver import (
    DEFAULT_METHOD,
    ENGINES,
    NEEDS_FULL_RANK,
    Solver,
    SolveResult,
    as_method,
    pose_goals,
)
from .step import Step
from .tolerance import Tolerance

__all__ = [
    "DEFAULT_METHOD",
    "ENGINES",
    "NEEDS_FULL_RANK",
    "RESTART_PATIENCE",
    "STALL_RTOL",
    "STATUSES",
    "SolveResult",
    "Solver",
    "pose_goals",
    "solve",
]


def solve(
    robot: Robot,
    q0: ArrayLike,
    goal: ArrayLike,
    method: str | None = None,
    *,
    alpha: str | float | None = None,
    damping: float | str | None = None,
    step: float | None = None,
    step_space: str = "task",
    tol: float | None = None,
    max_iter: int | None = None,
    joint_limits: bool = True,
    backtrack: bool | None = None,
    patience: int | None = None,
    fallback: str | None = None,
    record: bool = False,
    restarts: int = 0,
    seed: int | None = None,
    engine: str = "auto",
    tol_pos: float | None = None,
    tol_rot: float | None = None,
) -> SolveResult:
    """Solve ``k(q) = goal`` from ``q0`` with one of the paper's methods.

    Each iteration computes ``e = goal - k(q)``, ``M = J J^T``, the method's ``B`` and
    ``dq = xi J^T B e`` with ``xi`` from the step rule (:mod:`jacobian_ik.solvers.step`).
    Many tasks are solved at once: ``q0`` of shape ``(N, n)`` and ``goal`` of shape ``(N, m)``
    (any broadcastable leading axes) run in lockstep, each task frozen once it has finished.

    With nothing but ``tol`` given, the robust practical default is used: damped least
    squares (``levenberg``) with error-scaled damping ``lambda = 0.1 |e|^2``
    (:data:`~.rules.DAMPING_SCALE`; Sugihara's ``E = e^T e / 2`` scaled down, chosen on
    validation tasks: large far from the goal, vanishing near it, so the last steps are
    Gauss-Newton steps), the full step, and backtracking (``xi`` halved up to 10 times while
    the actual error grows).
    The paper's experiments (``jacobian-ik reproduce``) instead pass their settings explicitly:
    a method, ``step=0.0005`` and no backtracking.

    Joint limits: after every update the limited joints are clipped into their range
    (projection onto the box); unlimited revolute joints are left unwrapped.

    Args:
        robot: A robot from :func:`jacobian_ik.models.load`.
        q0: Initial configurations ``(..., n)`` [rad, m]; must lie within the joint limits
            when ``joint_limits``.
        goal: Goal task positions ``(..., m)``; for a pose task, position and unit quaternion
            (w, x, y, z) ``(..., 7)``, or homogeneous transforms ``(..., 4, 4)`` (rotation
            orthonormal within 1e-6, last row ``0 0 0 1``).
        method: A method name of :data:`jacobian_ik.solvers.METHODS`; None for the default.
        alpha: For ``approx1``/``approx2``: ``"a1"``..``"a5"`` or a positive number (default
            ``"a1"``, the pessimistic value that always preserves convergence).
        damping: lambda of ``levenberg``/``lm``: a positive number or ``"adaptive"``
            (``rules.DAMPING_SCALE * |e|^2`` = ``0.1 |e|^2``, the default).
        step: Bound on each step (None: the full step).
        step_space: ``"task"`` (bound the predicted task motion ``|J dq|``) or ``"joint"``
            (bound ``|dq|``).
        tol: Stop when ``|e| <= tol`` (Euclidean norm over all task coordinates; default
            1e-6, the norm test).
        tol_pos: With ``tol_rot``, the parts test instead of the norm: stop when the position
            rows of e are within ``tol_pos`` [m] (Euclidean norm) and the rotation rows (a
            pose's rotation vector, or a planar angle) within ``tol_rot`` [rad]; a part not
            given is bounded by 1e-6. Not together with ``tol``. ``SolveResult.test`` says
            which test the tasks passed.
        tol_rot: The rotation rows' bound of the parts test [rad].
        max_iter: Iteration cap (default 500 for full steps, 200 000 for bounded steps).
        joint_limits: Clip the limited joints into range after each step.
        backtrack: Halve ``xi`` while the actual error grows (default: on for full steps,
            off for bounded steps).
        patience: A task whose error has not fallen below ``1 - STALL_RTOL`` (99 %) of its
            value at the last such improvement for this many iterations is
            ``stalled`` (or ``limit`` when a joint sits at a limit). Default 30 for full steps,
            20 000 for bounded steps.
        fallback: A method (e.g. ``"transpose"``) used for one step wherever ``method``'s
            step would not shorten the distance (``<e, M B e> <= 0``, or a step too small to
            change q in floating point), as the paper advises for mLM. Without it such a task
            ends ``stalled``.
        record: Keep the trajectories.
        restarts: Re-solve each task that did not converge from up to this many random
            configurations within the limits (drawn from ``seed``). Off by default: a local
            method that ends at a joint limit usually needs another arm branch, and only a new
            start finds it. ``iterations`` then counts all attempts. With restarts every attempt
            (the first one too, unless ``patience`` is given) gives up after
            ``rules.RESTART_PATIENCE`` (3) iterations without 1 % progress, and without
            ``rules.RESTART_LIMIT_RTOL`` (30 %) progress while a joint sits at a limit (except
            the last attempt, after which no start remains): a start that stops progressing, or
            creeps along a limit, is cheaper to replace than to wait on.
        seed: Seed of the restart configurations (task ``t`` of the batch gets the same starts
            for the same seed, whatever the other tasks do; None: fresh ones every call).
        engine: ``"auto"`` (the compiled kernel of :mod:`jacobian_ik.solvers.kernel` where it
            applies: numba installed, compiled kinematics for the robot, any method but
            ``adjoint``, alpha other than ``"a5"``, no fallback, a recording of at most
            ``kernel.RECORD_MAX_BYTES``; numpy otherwise), ``"numpy"`` (the reference
            implementation) or ``"numba"`` (raise, naming the options the kernel does not
            support, where it does not apply; :func:`.kernel.choose_engine`).

    The arguments are validated once into a :class:`~.solver.Solver` (the method with its
    ``alpha`` or ``damping``, a :class:`~.step.Step`, a :class:`~.tolerance.Tolerance`,
    :class:`~.restarts.Restarts`, :class:`~.limits.Limits`), whose :meth:`~.solver.Solver.solve`
    runs them: ``solve(robot, q0, goal, **kw)`` is the one-line form of
    ``Solver(...).solve(robot, q0, goal)``.

    Returns:
        A :class:`SolveResult`. An unreachable goal ends as ``stalled``, ``limit`` or
        ``max_iter``, never ``converged``; nothing returned is NaN or inf.

    Raises:
        InvalidInputError: an invalid argument, or a method of :data:`NEEDS_FULL_RANK` on a
            robot with fewer joints than task rows (``n < m``, e.g. a 5-joint arm's pose): its
            ``M = J J^T`` is singular at every configuration, so it could not take one step.
    """
    return Solver(
        _method(method, alpha, damping),
        # (None where every argument is its default: the shared default object)
        step=None if step is None and _is_task(step_space) else Step(step, step_space),
        tolerance=None if tol is tol_pos is tol_rot is None else Tolerance(tol, tol_pos, tol_rot),
        restarts=None if _no_restarts(restarts, seed) else Restarts(restarts, seed),
        limits=None if joint_limits is True else Limits(joint_limits),
        max_iter=max_iter,
        patience=patience,
        backtrack=backtrack,
        fallback=fallback,
        record=record,
        engine=engine,
    ).solve(robot, q0, goal)


def _is_task(step_space: object) -> bool:
    """True for the default step space."""
    return isinstance(step_space, str) and step_space == "task"


def _no_restarts(restarts: object, seed: object) -> bool:
    """True for the default restart policy (no restarts, no seed)."""
    return type(restarts) is int and restarts == 0 and seed is None


def _method(
    method: str | Method | None, alpha: str | float | None, damping: float | str | None
) -> Method:
    """The method named ``method`` (None: the default) carrying ``alpha`` (approx1/approx2
    only) and ``damping`` (validated for every method, carried by levenberg/lm; the others
    ignore it)."""
    meth = as_method("method", DEFAULT_METHOD if method is None else method)
    if alpha is not None:
        if not meth.uses_alpha:
            raise InvalidInputError(f"`alpha` applies to approx1/approx2 only, not {meth.name!r}")
        meth = dataclasses.replace(meth, alpha=alpha)  # type: ignore[call-arg]
    if damping is not None:
        damping = check_damping_setting(damping)
        if meth.uses_damping:
            meth = dataclasses.replace(meth, damping=damping)  # type: ignore[call-arg]
    return meth
