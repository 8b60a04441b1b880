"""The joint direction ``d = J^T B e`` of a method, with joints at a limit locked."""

from __future__ import annotations

import numpy as np

from ..models import Robot
from .limits import blocking
from .methods import Method
from .rules import LOCK_ATOL, LOCK_PUSH_RTOL

__all__ = ["dot", "gram", "limited_direction", "matvec", "method_direction", "tmatvec"]


# Products summed in index order (an elementwise product reduced over its contiguous last axis,
# which numpy sums left to right for these short axes, measured bit for bit): the compiled
# kernels (:mod:`.kernel`, :mod:`jacobian_ik.envs.select.kernel`) repeat exactly these sums, whereas
# ``@`` and ``einsum`` reorder them (BLAS, FMA, SIMD), which changes the last bits.
def dot(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """``sum_i a_i b_i`` over the last axis, in index order."""
    return np.sum(a * b, axis=-1)


def gram(J: np.ndarray) -> np.ndarray:
    """``M = J J^T`` ``(..., m, m)`` of ``J (..., m, n)``, each entry summed in index order."""
    return np.sum(J[..., :, None, :] * J[..., None, :, :], axis=-1)


def matvec(A: np.ndarray, v: np.ndarray) -> np.ndarray:
    """``A v`` ``(..., p)`` of ``A (..., p, q)`` and ``v (..., q)``, in index order."""
    return np.sum(A * v[..., None, :], axis=-1)


def tmatvec(A: np.ndarray, v: np.ndarray) -> np.ndarray:
    """``A^T v`` ``(..., q)`` of ``A (..., p, q)`` and ``v (..., p)``, in index order."""
    return np.sum(np.multiply(np.swapaxes(A, -1, -2), v[..., None, :], order="C"), axis=-1)


def method_direction(
    meth: Method,
    J: np.ndarray,
    e: np.ndarray,
    alpha: str | float,
    damping: float | np.ndarray,
    M: np.ndarray | None = None,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """M ``(k, m, m)``, ok ``(k,)``, ``d = J^T B e`` ``(k, n)`` and ``u = M B e`` ``(k, m)``.

    ``M = J J^T`` is computed unless given (callers that try several methods on one J pass it).
    """
    mm = gram(J) if M is None else M.copy()
    b, ok = meth.matrix(mm, alpha=alpha, damping=damping)
    be = matvec(b, e)
    return mm, ok, tmatvec(J, be), matvec(mm, be)


def limited_direction(
    meth: Method,
    robot: Robot,
    q: np.ndarray,
    J: np.ndarray,
    e: np.ndarray,
    alpha: str | float,
    damping: float | np.ndarray,
    atol: float = LOCK_ATOL,
    M: np.ndarray | None = None,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """:func:`method_direction` with an active set for the joint limits.

    A blocking joint (:func:`.limits.blocking`: limited, and not a hinge whose range is wider
    than a turn) within ``atol`` of a bound that ``d`` pushes further out is locked: its
    Jacobian column is zeroed and the direction recomputed without it; a task row that the
    locks leave without any free joint (the SCARA's z when its quill is locked) is dropped from
    that recomputation, so the other rows are still solved. ``M = J J^T`` may be passed
    precomputed.

    Returns:
        M, ok, d, u as :func:`method_direction`, and ``(k,)`` True where B was defined before
        locking but not after (the goal lies past a limit).
    """
    mm, ok, d, u = method_direction(meth, J, e, alpha, damping, M)
    push = LOCK_PUSH_RTOL * np.max(np.abs(d), axis=-1, keepdims=True)  # rounding is no push
    blocked = blocking(robot) & (
        ((q <= robot.lower + atol) & (d < -push)) | ((q >= robot.upper - atol) & (d > push))
    )
    rows = np.flatnonzero(np.any(blocked, axis=-1))
    past_limit = np.zeros(ok.shape, dtype=bool)
    if rows.size:
        jb = np.where(blocked[rows, None, :], 0.0, J[rows])
        lam = np.asarray(damping)
        lam_b = lam[rows] if lam.ndim else damping
        mm[rows], ok_b, d[rows], u[rows] = method_direction(meth, jb, e[rows], alpha, lam_b)
        retry = ~ok_b & np.any(np.diagonal(mm[rows], axis1=-2, axis2=-1) == 0.0, axis=-1)
        if retry.any():  # B undefined only because locking left a task row uncontrollable
            sub = rows[retry]
            lam_r = np.asarray(lam_b)[retry] if np.ndim(lam_b) else lam_b
            ok_b[retry], d[sub], u[sub] = _without_zero_rows(meth, jb[retry], e[sub], alpha, lam_r)
        past_limit[rows] = ok[rows] & ~ok_b
        ok[rows] = ok_b
    return mm, ok, d, u, past_limit


def _without_zero_rows(
    meth: Method, J: np.ndarray, e: np.ndarray, alpha: str | float, damping: float | np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """ok, d and u of the task without the rows of J that are zero (``diag(M) = 0``, dropped).

    A zero row of ``J`` (every joint that moves that task coordinate is locked) makes
    ``M = J J^T`` singular, so B of pinv, lm and mlm is undefined although the other rows are
    solvable. B is formed from M with the mean of the other diagonal entries on the zero rows'
    diagonal (so scale-free tests such as pinv's keep their meaning), a block that neither
    ``d = J^T B e`` nor ``u = M B e`` sees (the rows of J and M are zero there); the kernels do
    the same (:func:`jacobian_ik.solvers.kernel._step_direction`).
    """
    mm = gram(J)
    diag = np.diagonal(mm, axis1=-2, axis2=-1)
    zero = diag == 0.0
    fill = np.sum(diag, axis=-1) / np.maximum(np.sum(~zero, axis=-1), 1)  # their mean scale
    filled = mm + (zero * fill[..., None])[..., None, :] * np.eye(J.shape[-2])
    b, ok = meth.matrix(filled, alpha=alpha, damping=damping)
    be = matvec(b, e)
    return ok, tmatvec(J, be), matvec(mm, be)
