"""The paper's evaluation measure (eq 15), the task-space descent angle, and their statistics.

Two angles per (configuration, goal direction) pair:

* :func:`angle_15` — the paper's measure, eq 15: the angle between ``x_ref = M^-1 e`` (eq 14)
  and ``x_met = B e``.
* :func:`task_angle` — the angle between the error ``e`` and the first-order task motion
  ``J dq = M B e`` of the method. ``d/dxi |e - xi M B e|^2 = -2 <e, M B e>`` at ``xi = 0``, so a
  small step shortens the distance to the goal exactly when this angle is below 90 deg. It,
  not eq 15, decides descent (:func:`descent_check` verifies it by actual small steps).

Where a vector is zero (``B e = 0``: the method does not move), the angle is reported as
90 deg (no first-order progress), never NaN.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ...models import ROBOTS, InvalidInputError, Robot, spec
from ...models.jit import AVAILABLE, fast_fk, nb

__all__ = [
    "AngleStats",
    "Eq15Grid",
    "angle_15",
    "angle_between",
    "angle_stats",
    "descent_check",
    "goal_offsets",
    "random_nonsingular",
    "task_angle",
]


def angle_between(a: np.ndarray, b: np.ndarray, na: np.ndarray | None = None) -> np.ndarray:
    """Angle [rad] between vectors ``a`` and ``b`` along the last axis; pi/2 if either is 0.
    ``na`` is ``|a|`` if already known."""
    na = np.linalg.norm(a, axis=-1) if na is None else na
    nb = np.linalg.norm(b, axis=-1)
    dot = np.einsum("...i,...i->...", a, b)
    ok = (na > 0) & (nb > 0)
    cos = np.where(ok, dot / np.where(ok, na * nb, 1.0), 0.0)
    return np.arccos(np.clip(cos, -1.0, 1.0))


def angle_15(M: np.ndarray, B: np.ndarray, e: np.ndarray) -> np.ndarray:
    """Eq 15: angle [rad] between ``M^-1 e`` and ``B e``; shapes ``(..., m, m)``, ``(..., m)``.

    ``M`` must be non-singular (eq 14 is defined "outside singular configurations").
    """
    x_ref = np.linalg.solve(M, e[..., None])[..., 0]
    x_met = np.einsum("...ij,...j->...i", B, e)
    return angle_between(x_ref, x_met)


class Eq15Grid:
    """Eq 15 over a grid of configurations x goal offsets, for many methods.

    ``M (C, m, m)`` and ``e (G, m)``: the reference ``x_ref = M^-1 e`` (eq 14) of every pair and
    its norm are computed once; :meth:`angles` then needs only ``B e`` per method: the same
    arithmetic as :func:`angle_15` on the broadcast arrays, bit for bit for C-ordered method
    matrices (tested; numpy's einsum sums in an order that follows the operands' layout, so
    ``M``, ``e`` and every ``B`` are taken as C-ordered float arrays), at a fraction of the time
    (``jacobian-ik reproduce`` evaluates twelve rows on 1000 x 1296 pairs). :meth:`task_angles`
    is :func:`task_angle` to rounding (two products instead of one). ``B`` may be one matrix
    ``(m, m)`` or ``(1, m, m)`` for all configurations (broadcast).
    """

    def __init__(self, M: np.ndarray, e: np.ndarray, compiled: bool | None = None) -> None:
        M = np.ascontiguousarray(M, dtype=float)
        e = np.ascontiguousarray(e, dtype=float)
        self.M = M
        self.e = e
        self.x_ref = np.linalg.solve(M[:, None], e[None, ..., None])[..., 0]
        self.ref_norm = np.linalg.norm(self.x_ref, axis=-1)
        #: Cosines by the compiled loops (:func:`_grid_cosines`; the arccos stays numpy's),
        #: bit for bit the numpy expressions' (tested), 5-10x faster: the default where numba
        #: is on and m is 2 or 3 (the loops' sums are written for those).
        can = AVAILABLE and M.shape[-1] in (2, 3)
        if compiled and not can:
            raise InvalidInputError(
                f"`compiled=True` needs numba and m = 2 or 3, got m = {M.shape[-1]}"
                f"{'' if AVAILABLE else ' (numba is off)'}"
            )
        self.compiled = can if compiled is None else bool(compiled)

    def _matrices(self, B: np.ndarray) -> np.ndarray:
        """``B`` as C-ordered ``(C, m, m)`` floats (one matrix broadcast to every configuration);
        InvalidInputError naming ``B`` for another shape."""
        shape = self.M.shape
        try:
            full = np.broadcast_to(np.asarray(B, dtype=float), shape)
        except ValueError:
            raise InvalidInputError(
                f"`B` must have shape {shape} or broadcast to it, got {np.shape(B)}"
            ) from None
        return np.ascontiguousarray(full)

    def angles(self, B: np.ndarray) -> np.ndarray:
        """Eq 15 angles [rad] ``(C, G)`` of the method matrices ``B (C, m, m)``."""
        B = self._matrices(B)
        if self.compiled:
            return self._arccos(B, task=False)
        x_met = np.einsum("cij,gj->cgi", B, self.e)
        return angle_between(self.x_ref, x_met, self.ref_norm)

    def task_angles(self, B: np.ndarray) -> np.ndarray:
        """:func:`task_angle` [rad] ``(C, G)`` of the method matrices ``B (C, m, m)``."""
        B = self._matrices(B)
        if self.compiled:
            return self._arccos(B, task=True)
        u = np.einsum("cij,cgj->cgi", self.M, np.einsum("cjk,gk->cgj", B, self.e))
        return angle_between(np.broadcast_to(self.e, u.shape), u)

    def _arccos(self, B: np.ndarray, task: bool) -> np.ndarray:
        cos = np.empty(self.x_ref.shape[:2])
        _grid_cosines(B, self.M, self.e, self.x_ref, self.ref_norm, task, cos)
        return np.arccos(np.clip(cos, -1.0, 1.0, out=cos), out=cos)


if nb is not None:

    @nb.njit(cache=True, inline="always")
    def _pair_sum(a, b, m):
        """sum_j a(j) b(j) for m = 2 or 3 in the order of numpy's einsum on contiguous
        operands (two accumulators: (p0 + p2) + p1)."""
        if m == 3:
            return (a[0] * b[0] + a[2] * b[2]) + a[1] * b[1]
        return a[0] * b[0] + a[1] * b[1]

    # Serial and without the GIL: reproduce runs Tables 2-4 on two Python threads already (a
    # parallel kernel launched from two threads at once is not safe on every threading layer).
    # (error_model="numpy": a product of two tiny norms that underflows to 0 divides as numpy
    # does, to inf, instead of raising)
    @nb.njit(cache=True, nogil=True, error_model="numpy")
    def _grid_cosines(B, M, e, ref, ref_norm, task, out):
        """``out[c, g]`` = the cosine :func:`angle_between` takes the arccos of: between
        ``x_ref`` and ``B e`` (eq 15) or, with ``task``, between ``e`` and ``M B e``; every sum in
        numpy's order (``np.linalg.norm``: in index order; ``einsum``: :func:`_pair_sum`)."""
        C, G, m = ref.shape
        v = np.empty(3)
        w = np.empty(3)
        for c in range(C):
            for g in range(G):
                for i in range(m):
                    v[i] = _pair_sum(B[c, i], e[g], m)  # B e
                if task:
                    for i in range(m):
                        w[i] = _pair_sum(M[c, i], v, m)  # M B e
                    a, b = e[g], w
                    na = 0.0
                    for i in range(m):
                        na += a[i] * a[i]
                    na = np.sqrt(na)
                else:
                    a, b, na = ref[c, g], v, ref_norm[c, g]
                nb_ = 0.0
                for i in range(m):
                    nb_ += b[i] * b[i]
                nb_ = np.sqrt(nb_)
                dot = _pair_sum(a, b, m)
                out[c, g] = dot / (na * nb_) if (na > 0 and nb_ > 0) else 0.0


def task_angle(M: np.ndarray, B: np.ndarray, e: np.ndarray) -> np.ndarray:
    """Angle [rad] between ``e`` and the predicted task motion ``M B e`` (< pi/2: descent)."""
    u = np.einsum("...ij,...jk,...k->...i", M, B, e)
    return angle_between(e, u)


@dataclass(frozen=True)
class AngleStats:
    """Statistics of section 2.1 over a set of angles [deg].

    Attributes:
        e_max: Largest angle.
        e_mean: Mean angle.
        sigma: Population standard deviation.
        pct_over_90: Percentage of trials above 90 deg.
        histogram: Counts in ``K`` equal bins over [0, 180] deg.
    """

    e_max: float
    e_mean: float
    sigma: float
    pct_over_90: float
    histogram: tuple[int, ...]

    def as_dict(self) -> dict[str, float]:
        """The four table columns."""
        return {
            "e_max": self.e_max,
            "e_mean": self.e_mean,
            "sigma": self.sigma,
            "pct_over_90": self.pct_over_90,
        }


def angle_stats(angles_deg: np.ndarray, bins: int = 18) -> AngleStats:
    """e_max, mean, sigma, % > 90 and a ``bins``-bin histogram of ``angles_deg`` (pooled)."""
    a = np.asarray(angles_deg, dtype=float).ravel()
    hist, _ = np.histogram(a, bins=bins, range=(0.0, 180.0))
    return AngleStats(
        e_max=float(a.max()),
        e_mean=float(a.mean()),
        sigma=float(a.std()),
        pct_over_90=float(100.0 * np.mean(a > 90.0)),
        histogram=tuple(int(h) for h in hist),
    )


def goal_offsets(
    robot_name: str, radius: float = 0.1, step: float = np.pi / 18, angle_scale: float = 1.0
) -> np.ndarray:
    """Goal offsets ``e = x_f - x_0`` of eqs 22-24, shape ``(G, m)``: the robot spec's grid.

    * planar3 (eq 22): ``R (cos psi, sin psi)``, psi in [-pi, pi) -> 36 goals.
    * scara (eq 23): ``(R cos psi, R sin psi, phi)``, psi, phi in [-pi, pi) -> 1296 goals
      (the angular offset phi spans the full circle, not the ball of radius R).
    * puma (eq 24): ``R (cos phi cos psi, cos phi sin psi, sin phi)``, phi in [-pi, pi),
      psi in [0, 2 pi) -> 1296 goals (eq 24's phi range covers the sphere twice).
    * planar4 (not in the paper's tables): treated like the SCARA (a position circle and a
      full-circle angular offset).

    ``angle_scale`` multiplies the angular offset phi (SCARA, planar4); eq 23 as printed is 1.

    Raises:
        InvalidInputError: unknown robot, or a robot without a goal grid.
    """
    grid = spec(robot_name).goal_grid
    if grid is None:
        with_grid = [name for name, s in ROBOTS.items() if s.goal_grid is not None]
        raise InvalidInputError(
            f"no goal grid for robot {robot_name!r}; known: {', '.join(with_grid)}"
        )
    return grid(radius, step, angle_scale)


def random_nonsingular(
    robot: Robot, rng: np.random.Generator, count: int, threshold: float = 1e-3
) -> np.ndarray:
    """``count`` configurations uniform within the limits with ``det(J J^T) > threshold``."""
    out: list[np.ndarray] = []
    have = 0
    chunk = max(2 * count, 10_000)
    while have < count:
        q = robot.random_q(rng, chunk)
        jac = robot.jacobian(q)
        det = np.linalg.det(jac @ np.swapaxes(jac, -1, -2))
        keep = q[det > threshold]
        out.append(keep)
        have += keep.shape[0]
        chunk = min(4 * chunk, 1_000_000)  # strict thresholds keep few draws (PUMA: ~0.7 %)
    return np.concatenate(out)[:count]


def descent_check(
    robot: Robot,
    q: np.ndarray,
    e_dir: np.ndarray,
    B: np.ndarray,
    h: float = 1e-7,
    at_q: tuple[np.ndarray, np.ndarray] | None = None,
) -> np.ndarray:
    """Whether an actual tiny step of the method shortens the distance to the goal.

    For each configuration ``q`` ``(N, n)``, unit-scale goal offset ``e_dir`` ``(N, G, m)``
    and method matrix ``B`` ``(N, m, m)``: the goal is ``x_f = k(q) + e``, the step is
    ``dq = h J^T B e / |J^T B e|``, and the result is True where
    ``|x_f - k(q + dq)| < |x_f - k(q)|`` — shape ``(N, G)``. ``at_q`` is ``(k(q), J(q))`` if
    already known (several methods at the same configurations).
    """
    x, jac = robot.fk_jacobian(q) if at_q is None else at_q
    be = np.einsum("njk,ngk->ngj", B, e_dir)
    d = np.einsum("nji,ngj->ngi", jac, be)  # J^T B e  (N, G, n)
    norm = np.linalg.norm(d, axis=-1, keepdims=True)
    d = np.where(norm > 0, d / np.where(norm > 0, norm, 1.0), 0.0)
    q_new = q[:, None, :] + h * d
    x_new = fast_fk(robot, q_new)
    goal = x[:, None, :] + e_dir
    before = np.linalg.norm(goal - x[:, None, :], axis=-1)
    after = np.linalg.norm(goal - x_new, axis=-1)
    return after < before
