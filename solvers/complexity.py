"""Operation counts (section 2.2): formula 17 and counts of an instrumented implementation.

:func:`formula17` is the paper's closed form, which Table 1 tabulates. :func:`counted_ops`
evaluates scalar reference implementations of every B (eq 16) on :class:`Counted` numbers that
tally each addition/subtraction and multiplication/division (a sign flip is free); the
scalar implementations are checked against :func:`jacobian_ik.solvers.method_matrix` in the
tests, so the counts are those of code that computes the right B. As in the paper, M and alpha
are inputs (computing M = J J^T and alpha is not counted) and symmetry of M is exploited.
:func:`iteration_ops` adds the work one whole iteration shares (M, B e, J^T B e, the step length):
the cost model of the method-selector env.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from math import factorial

__all__ = ["SCALAR_METHODS", "Counted", "OpCount", "counted_ops", "formula17", "iteration_ops"]


def formula17(method: str, m: int) -> tuple[int, int]:
    """(additions, multiplications) of eq 17 for ``method`` at task dimension ``m``."""
    if method == "pinv":
        f1, f = factorial(m + 1), factorial(m)
        adds = f1 // 2 - m * (m + 1) // 2 + f - 1
        muls = f1 * (m - 2) // 2 + m * (m + 1) // 2 + f * (m - 1)
        return adds, muls
    if method == "transpose":
        return 0, 0
    if method == "mlm":
        return 0, m
    if method == "approx1":
        return m, m * (m + 1) // 2
    if method == "approx2":
        return m * (m * m + 2), m * (m + 1) * (2 * m + 1) // 2
    raise ValueError(f"formula 17 covers pinv, transpose, mlm, approx1, approx2; not {method!r}")


@dataclass
class OpCount:
    """Tally of elementary operations."""

    adds: int = 0
    muls: int = 0


class Counted:
    """A float that counts the arithmetic done with it into a shared :class:`OpCount`."""

    __slots__ = ("counter", "v")

    def __init__(self, v: float, counter: OpCount) -> None:
        self.v = float(v)
        self.counter = counter

    def _val(self, other: object) -> float:
        return other.v if isinstance(other, Counted) else float(other)  # type: ignore[arg-type]

    def __add__(self, other: object) -> Counted:
        self.counter.adds += 1
        return Counted(self.v + self._val(other), self.counter)

    __radd__ = __add__

    def __sub__(self, other: object) -> Counted:
        self.counter.adds += 1
        return Counted(self.v - self._val(other), self.counter)

    def __rsub__(self, other: object) -> Counted:
        self.counter.adds += 1
        return Counted(self._val(other) - self.v, self.counter)

    def __mul__(self, other: object) -> Counted:
        self.counter.muls += 1
        return Counted(self.v * self._val(other), self.counter)

    __rmul__ = __mul__

    def __truediv__(self, other: object) -> Counted:
        self.counter.muls += 1
        return Counted(self.v / self._val(other), self.counter)

    def __rtruediv__(self, other: object) -> Counted:
        self.counter.muls += 1
        return Counted(self._val(other) / self.v, self.counter)

    def __neg__(self) -> Counted:
        return Counted(-self.v, self.counter)

    def __float__(self) -> float:
        return self.v


Matrix = list[list]  # square, symmetric; entries float or Counted


def _symmetric(m: int, entry: Callable[[int, int], object]) -> Matrix:
    out: Matrix = [[None] * m for _ in range(m)]
    for i in range(m):
        for j in range(i, m):
            out[i][j] = out[j][i] = entry(i, j)
    return out


def _det_laplace(a: Matrix) -> object:
    """Determinant by cofactor expansion along the first row."""
    m = len(a)
    if m == 1:
        return a[0][0]
    if m == 2:
        return a[0][0] * a[1][1] - a[0][1] * a[1][0]
    total = None
    for j in range(m):
        minor = [row[:j] + row[j + 1 :] for row in a[1:]]
        term = a[0][j] * _det_laplace(minor)
        if total is None:
            total = term
        elif j % 2:
            total = total - term
        else:
            total = total + term
    return total


def _cofactor(a: Matrix, i: int, j: int) -> object:
    minor = [row[:j] + row[j + 1 :] for k, row in enumerate(a) if k != i]
    c = _det_laplace(minor) if minor else 1.0
    return -c if (i + j) % 2 else c  # type: ignore[operator]


def _adjugate(a: Matrix) -> Matrix:
    return _symmetric(len(a), lambda i, j: _cofactor(a, j, i))


def pinv_laplace(M: Matrix, alpha: object = None) -> Matrix:
    """M^-1 = adj(M) / det(M) by cofactors ("straightforward", as the paper counts)."""
    adj = _adjugate(M)
    m = len(M)
    det = sum((M[0][j] * adj[j][0] for j in range(1, m)), M[0][0] * adj[0][0]) if m > 1 else M[0][0]
    inv_det = 1.0 / det
    return _symmetric(m, lambda i, j: adj[i][j] * inv_det)


def _cholesky(a: Matrix) -> Matrix:
    m = len(a)
    low: Matrix = [[0.0] * m for _ in range(m)]
    for j in range(m):
        s = a[j][j]
        for k in range(j):
            s = s - low[j][k] * low[j][k]
        low[j][j] = (
            Counted(float(s) ** 0.5, s.counter) if isinstance(s, Counted) else float(s) ** 0.5
        )
        if isinstance(s, Counted):
            s.counter.muls += 1  # the square root, counted as one multiplication
        inv = 1.0 / low[j][j]
        for i in range(j + 1, m):
            t = a[i][j]
            for k in range(j):
                t = t - low[i][k] * low[j][k]
            low[i][j] = t * inv
    return low


def inverse_cholesky(a: Matrix) -> Matrix:
    """Inverse of a symmetric positive-definite matrix via Cholesky, ``(L^-1)^T L^-1``."""
    m = len(a)
    low = _cholesky(a)
    inv_l: Matrix = [[0.0] * m for _ in range(m)]  # lower triangular
    for i in range(m):
        inv_l[i][i] = 1.0 / low[i][i]
        for j in range(i):
            s = None
            for k in range(j, i):
                t = low[i][k] * inv_l[k][j]
                s = t if s is None else s + t
            inv_l[i][j] = -(s * inv_l[i][i])

    def entry(i: int, j: int) -> object:
        s = None
        for k in range(j, m):  # i <= j
            t = inv_l[k][i] * inv_l[k][j]
            s = t if s is None else s + t
        return s

    return _symmetric(m, entry)


def pinv_cholesky(M: Matrix, alpha: object = None) -> Matrix:
    """M^-1 via Cholesky (O(m^3)), the way a numerical library inverts an SPD matrix."""
    return inverse_cholesky(M)


def adjoint_laplace(M: Matrix, alpha: object = None) -> Matrix:
    """adj(M) by cofactors."""
    return _adjugate(M)


def transpose_scalar(M: Matrix, alpha: object = None) -> Matrix:
    """B = I: nothing to compute."""
    m = len(M)
    return [[1.0 if i == j else 0.0 for j in range(m)] for i in range(m)]


def mlm_scalar(M: Matrix, alpha: object = None) -> Matrix:
    """B = diag(M)^-1: m reciprocals."""
    m = len(M)
    return [[(1.0 / M[i][i]) if i == j else 0.0 for j in range(m)] for i in range(m)]


def approx1_scalar(M: Matrix, alpha: object) -> Matrix:
    """B = I - (alpha / 2) M: one halving, m(m+1)/2 scalings, m subtractions from 1."""
    h = alpha * 0.5  # type: ignore[operator]
    return _symmetric(len(M), lambda i, j: 1.0 - h * M[i][i] if i == j else -(h * M[i][j]))


def _sym_product(a: Matrix, b: Matrix) -> Matrix:
    """a @ b for commuting symmetric a, b (the product is symmetric: upper triangle only)."""
    m = len(a)

    def entry(i: int, j: int) -> object:
        s = a[i][0] * b[0][j]
        for k in range(1, m):
            s = s + a[i][k] * b[k][j]
        return s

    return _symmetric(m, entry)


def approx2_scalar(M: Matrix, alpha: object) -> Matrix:
    """B = I + Ma (-3/2 I + Ma (I - Ma / 4)), Ma = alpha M, Horner form of row 4 of eq 16."""
    m = len(M)
    ma = _symmetric(m, lambda i, j: alpha * M[i][j])
    inner = _symmetric(m, lambda i, j: 1.0 - ma[i][i] * 0.25 if i == j else -(ma[i][j] * 0.25))
    p = _sym_product(ma, inner)
    mid = [[p[i][j] - 1.5 if i == j else p[i][j] for j in range(m)] for i in range(m)]
    q = _sym_product(ma, mid)
    return [[q[i][j] + 1.0 if i == j else q[i][j] for j in range(m)] for i in range(m)]


def levenberg_scalar(M: Matrix, alpha: object) -> Matrix:
    """(M + lambda I)^-1 via Cholesky; ``alpha`` carries lambda here."""
    m = len(M)
    return inverse_cholesky(
        [[M[i][j] + alpha if i == j else M[i][j] for j in range(m)] for i in range(m)]
    )


def lm_scalar(M: Matrix, alpha: object) -> Matrix:
    """(M + lambda diag M)^-1 via Cholesky; ``alpha`` carries lambda here."""
    m = len(M)
    return inverse_cholesky(
        [[M[i][j] + alpha * M[i][i] if i == j else M[i][j] for j in range(m)] for i in range(m)]
    )


#: Scalar reference implementations by name (the second argument is alpha, or lambda).
SCALAR_METHODS: dict[str, Callable[[Matrix, object], Matrix]] = {
    "pinv": pinv_laplace,
    "pinv_cholesky": pinv_cholesky,
    "adjoint": adjoint_laplace,
    "levenberg": levenberg_scalar,
    "lm": lm_scalar,
    "transpose": transpose_scalar,
    "mlm": mlm_scalar,
    "approx1": approx1_scalar,
    "approx2": approx2_scalar,
}


def counted_ops(method: str, m: int) -> tuple[int, int]:
    """(additions, multiplications) counted while the scalar implementation computes B."""
    counter = OpCount()
    M = _symmetric(m, lambda i, j: Counted((m + 1.0) if i == j else 1.0 / (1 + i + j), counter))
    SCALAR_METHODS[method](M, Counted(0.1, counter))
    return counter.adds, counter.muls


def iteration_ops(method: str, n: int, m: int) -> int:
    """Arithmetic operations (additions + multiplications) of one iteration of ``method``.

    Table 1's count of ``B`` from ``M`` (formula 17; :func:`counted_ops` for the methods Table 1
    omits) plus the work every method shares: ``M = J J^T`` where ``B`` needs
    it (``m(m+1)/2`` entries of ``n`` multiply-adds; only the diagonal for mLM, only the trace for
    the transpose), ``B e``, ``d = J^T B e`` and ``u = J d`` (``2 n m`` multiply-adds each
    product) and the step length ``|u|``, ``<e, u>`` (``4 m``). The forward kinematics and
    Jacobian are excluded (the same for every method).

    This is the cost model of the method-selector env (``cost="flops"`` of
    :class:`jacobian_ik.envs.MethodSelectEnv`) and of ``jacobian-ik evaluate-selector``.
    """
    try:
        adds, muls = formula17(method, m)
    except ValueError:
        adds, muls = counted_ops(method, m)
    if method == "transpose":
        gram, apply_b = 2 * n * m, 0  # tr M = sum of J_ij^2
    elif method == "mlm":
        gram, apply_b = 2 * n * m, m  # diag(M), then a diagonal B
    else:
        gram, apply_b = 2 * n * m * (m + 1) // 2, 2 * m * m
    return int(adds + muls + gram + apply_b + 4 * n * m + 4 * m)
