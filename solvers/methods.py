"""The paper's Jacobian methods as maps from the manipulability matrix M to the matrix B.

Every method of section 2 updates ``q <- q + xi * J^T B e`` with ``e = x_f - k(q)`` and
``M = J J^T`` (eq 4); they differ only in the ``(m, m)`` matrix ``B`` (eq 16). Each method below
is one small object whose :meth:`Method.matrix` maps ``M`` of shape ``(..., m, m)`` to
``B`` of the same shape together with a boolean mask ``ok`` of shape ``(...)`` that is False
where ``B`` is undefined (singular ``M`` for ``pinv``, a zero diagonal for ``mlm``,
``tr M = 0`` for the approximations). Where ``ok`` is False, ``B`` is set to zero, so no NaN
or inf ever leaves this module.

The approximation methods keep the paper's scaling: ``approx1`` is ``Y_1 / (2 alpha)`` and
``approx2`` is ``Y_2 / (4 alpha)`` of the Ben-Israel-Cohen iteration (eq 9), the factors the paper
absorbs into ``xi``. :meth:`Method.scale` returns that factor, so ``scale * B`` approximates
``M^-1`` and a full (``xi = 1``) step means the same thing for every method.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, ClassVar

import numpy as np
from numpy.typing import ArrayLike

from ..models import InvalidInputError, JacobianIKError, real_array
from ..models.checks import check_positive
from .kernel_methods import METHOD_CODES, alpha_spec
from .rules import DAMPING_SCALE, TINY

__all__ = [
    "ALPHAS",
    "METHODS",
    "AlphaMethod",
    "DampedMethod",
    "Method",
    "SingularMatrixError",
    "adaptive_damping",
    "alpha_numerator",
    "alpha_value",
    "check_manipulability",
    "get_method",
    "method_matrix",
]

#: The step sizes alpha of eq 21.
ALPHAS = ("a1", "a2", "a3", "a4", "a5")

#: det(M) below this fraction of (tr M / m)^m counts as singular (scale-free test).
SINGULAR_RTOL = 1e-12

#: An M whose trace is below this is singular for every method: the inverse of its entries (or of
#: its trace, for alpha) would overflow. (M = J J^T [m^2]: no configuration comes near.)
TINY_TRACE = 1e-200


class SingularMatrixError(JacobianIKError, ArithmeticError):
    """B is undefined for this M (singular M, zero diagonal or zero trace)."""


def adaptive_damping(distance: ArrayLike, scale: float = DAMPING_SCALE) -> np.ndarray:
    """Error-scaled damping of Levenberg/LM, ``lambda = scale * |e|^2``
    (:data:`~.rules.DAMPING_SCALE`, 0.1, by default; 0.5 is Sugihara's ``E = e^T e / 2``).

    Large far from the goal, vanishing near it (so the last steps are Gauss-Newton steps);
    floored at :data:`~.rules.TINY` so that B stays defined at the goal itself.
    """
    d = np.asarray(distance, dtype=float)
    return np.maximum(scale * d * d, TINY)


def check_manipulability(M: ArrayLike, name: str = "M") -> np.ndarray:
    """``M`` as a float array of shape ``(..., m, m)``, real, finite, within ``+-MAX_ABS``.

    Raises:
        InvalidInputError: wrong shape, non-real entries, NaN/inf or an entry beyond ``MAX_ABS``.
    """
    arr = np.asarray(M)
    if arr.ndim < 2 or arr.shape[-1] != arr.shape[-2]:
        raise InvalidInputError(f"`{name}` must have shape (..., m, m), got {arr.shape}")
    return real_array(arr, name)


def _eye_like(M: np.ndarray) -> np.ndarray:
    return np.broadcast_to(np.eye(M.shape[-1]), M.shape)


def _trace(M: np.ndarray) -> np.ndarray:
    return np.trace(M, axis1=-2, axis2=-1)


def _diag(M: np.ndarray) -> np.ndarray:
    return np.diagonal(M, axis1=-2, axis2=-1)


def _nonsingular(M: np.ndarray) -> np.ndarray:
    """(...) True where M (symmetric, PSD) is safely invertible."""
    m = M.shape[-1]
    tr = _trace(M)
    with np.errstate(all="ignore"):  # subnormal entries underflow inside det; masked below
        scale = (tr / m) ** m
        return (tr > TINY_TRACE) & (scale > 0) & (np.linalg.det(M) > SINGULAR_RTOL * scale)


def _safe_inv(M: np.ndarray, ok: np.ndarray) -> np.ndarray:
    """M^-1 where ok, zeros elsewhere, without raising on singular entries."""
    safe = np.where(ok[..., None, None], M, _eye_like(M))
    return np.where(ok[..., None, None], np.linalg.inv(safe), 0.0)


def alpha_numerator(alpha: str, m: int) -> float:
    """The numerator of the trace-based alphas of eq 21 (``alpha = numerator / tr M``):
    ``"a1"`` 2, ``"a2"`` 2m, ``"a3"`` m + 1, ``"a4"`` (m + 1) / 2 (``"a5"`` is not trace-based)."""
    return {"a1": 2.0, "a2": 2.0 * m, "a3": m + 1.0, "a4": (m + 1.0) / 2.0}[alpha]


def alpha_value(alpha: str | float, M: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The coefficient alpha of eq 21 for each M, and a mask of where it is defined.

    Args:
        alpha: ``"a1"`` = 2 / tr M (pessimistic), ``"a2"`` = 2m / tr M (optimistic),
            ``"a3"`` = (m + 1) / tr M (their mean), ``"a4"`` = (m + 1) / (2 tr M) (a3 damped by
            2), ``"a5"`` = 2 / lambda_max(M) (exact largest eigenvalue); or a positive number
            used as is.
        M: Manipulability matrices ``(..., m, m)``.

    Returns:
        ``alpha`` of shape ``(...)`` (0 where undefined) and ``ok`` of shape ``(...)``.
    """
    m = M.shape[-1]
    if isinstance(alpha, str):
        if alpha not in ALPHAS:
            raise InvalidInputError(f"unknown alpha {alpha!r}; known: {', '.join(ALPHAS)}")
        if alpha == "a5":
            denom = np.linalg.eigvalsh(M)[..., -1]
            num = 2.0
        else:
            denom = _trace(M)
            num = alpha_numerator(alpha, m)
        ok = denom > TINY_TRACE
        return np.where(ok, num / np.where(ok, denom, 1.0), 0.0), ok
    value = float(alpha)
    if not np.isfinite(value) or value <= 0:
        raise InvalidInputError(
            f"`alpha` must be one of {ALPHAS} or a positive number, got {alpha!r}"
        )
    return np.full(M.shape[:-2], value), np.ones(M.shape[:-2], dtype=bool)


@dataclass(frozen=True)
class Method:
    """One Jacobian method: the rule M -> B of eq 16.

    Attributes:
        name: Registry name.
        label: The paper's row label (Tables 2-4, 6).
        equation: Equation number in the paper.
        uses_alpha: The method takes ``alpha`` (eq 21).
        uses_damping: The method takes a damping ``lambda`` (eq 6).
    """

    name: ClassVar[str] = ""
    label: ClassVar[str] = ""
    equation: ClassVar[str] = ""
    uses_alpha: ClassVar[bool] = False
    uses_damping: ClassVar[bool] = False

    def matrix(
        self, M: np.ndarray, alpha: str | float = "a1", damping: float | np.ndarray = 1e-3
    ) -> tuple[np.ndarray, np.ndarray]:
        """B ``(..., m, m)`` and the mask ``ok`` ``(...)`` for validated ``M``."""
        raise NotImplementedError

    def scale(self, M: np.ndarray, alpha: str | float = "a1") -> np.ndarray:
        """Factor ``(...)`` that makes ``scale * B`` an approximation of ``M^-1`` (1 by default)."""
        return np.ones(M.shape[:-2])

    @property
    def alpha(self) -> str | float:
        """The alpha the solver runs this method with (``"a1"``, unused, for a method without
        alpha; :class:`AlphaMethod` carries its own)."""
        return "a1"

    @property
    def damping(self) -> float | str:
        """The damping the solver runs this method with (``"adaptive"``, unused, for a method
        without damping; :class:`DampedMethod` carries its own)."""
        return "adaptive"

    @property
    def adaptive(self) -> bool:
        """True for the error-scaled damping ``rules.DAMPING_SCALE * |e|^2``."""
        return isinstance(self.damping, str)

    def kernel_fields(self, m: int) -> dict[str, Any]:
        """This method's part of the kernel's options (:class:`.kernel.KernelOptions`) for a
        task of ``m`` rows: its code in :data:`.kernel_methods.METHOD_CODES`, the damping
        (the fixed lambda, or the scale of ``|e|^2`` when adaptive) and alpha
        (:func:`.kernel_methods.alpha_spec`; a1's for a method without alpha, unused)."""
        value, by_trace = alpha_spec(self.alpha, m)
        return {
            "code": METHOD_CODES.index(self.name),
            "adaptive": self.adaptive,
            "damping": DAMPING_SCALE if self.adaptive else float(self.damping),
            "alpha": value,
            "by_trace": by_trace,
        }


def check_damping_setting(damping: object) -> float | str:
    """``damping`` of a solve: a positive number (as a float) or ``"adaptive"``."""
    if isinstance(damping, str):
        if damping == "adaptive":
            return damping
        raise InvalidInputError(
            f"`damping` must be a positive number or 'adaptive', got {damping!r}"
        )
    return check_positive("damping", damping, np.inf)


def check_alpha_setting(alpha: object) -> str | float:
    """``alpha`` of a solve: one of :data:`ALPHAS` or a positive number (as a float)."""
    if isinstance(alpha, str):
        if alpha not in ALPHAS:
            raise InvalidInputError(f"unknown alpha {alpha!r}; known: {', '.join(ALPHAS)}")
        return str(alpha)  # (a numpy string as the plain one)
    return check_positive("alpha", alpha, np.inf)


@dataclass(frozen=True)
class DampedMethod(Method):
    """A method of eq 6, carrying its damping.

    Attributes:
        damping: lambda, a positive number, or ``"adaptive"``: ``rules.DAMPING_SCALE * |e|^2``
            (0.1 |e|^2) at each iteration.
    """

    damping: float | str = "adaptive"
    uses_damping: ClassVar[bool] = True

    def __post_init__(self) -> None:
        object.__setattr__(self, "damping", check_damping_setting(self.damping))


@dataclass(frozen=True)
class AlphaMethod(Method):
    """An approximation of eq 9, carrying its alpha.

    Attributes:
        alpha: ``"a1"``..``"a5"`` of eq 21 or a positive number (default ``"a1"``, the
            pessimistic value that always preserves convergence).
    """

    alpha: str | float = "a1"
    uses_alpha: ClassVar[bool] = True

    def __post_init__(self) -> None:
        object.__setattr__(self, "alpha", check_alpha_setting(self.alpha))


@dataclass(frozen=True)
class PseudoInverse(Method):
    """Jacobian pseudo-inverse, eq 3: ``B = M^-1`` (so ``J^T B = J^#``)."""

    name: ClassVar[str] = "pinv"
    label: ClassVar[str] = "pseudo-inverse"
    equation: ClassVar[str] = "3"

    def matrix(self, M, alpha="a1", damping=1e-3):
        ok = _nonsingular(M)
        return _safe_inv(M, ok), ok


@dataclass(frozen=True)
class Adjoint(Method):
    """Adjoint pseudo-inversion (section 2): ``B = adj(M) = det(M) M^-1``.

    Computed from the eigen-decomposition ``M = Q diag(l) Q^T`` as
    ``Q diag(prod_{j != i} l_j) Q^T``, which stays defined (rank-deficient) at singular M.
    It is zero only when two or more eigenvalues vanish.
    """

    name: ClassVar[str] = "adjoint"
    label: ClassVar[str] = "adjoint"
    equation: ClassVar[str] = "3 (adj)"

    def matrix(self, M, alpha="a1", damping=1e-3):
        lam, vec = np.linalg.eigh(M)
        m = M.shape[-1]
        others = np.stack([np.prod(np.delete(lam, i, axis=-1), axis=-1) for i in range(m)], axis=-1)
        b = (vec * others[..., None, :]) @ np.swapaxes(vec, -1, -2)
        ok = np.any(
            others > SINGULAR_RTOL * np.maximum(_trace(M)[..., None], 1e-300) ** (m - 1), axis=-1
        )
        return np.where(ok[..., None, None], b, 0.0), ok

    def scale(self, M, alpha="a1"):
        # adj(M) / det(M) = M^-1: the natural step of the adjoint is the pinv step
        with np.errstate(all="ignore"):  # subnormal entries underflow inside det; masked below
            det = np.linalg.det(M)
            ok = (det > 0) & (_trace(M) > TINY_TRACE)
            inv = 1.0 / np.where(ok, det, 1.0)
        return np.where(ok & np.isfinite(inv), inv, 0.0)


def _check_damping(damping: float | np.ndarray) -> np.ndarray:
    lam = np.asarray(damping, dtype=float)
    if not np.all(np.isfinite(lam)) or np.any(lam <= 0):
        raise InvalidInputError(f"`damping` must be positive and finite, got {damping!r}")
    return lam


def _damped_inverse(
    M: np.ndarray, A: np.ndarray, damping: float | np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """(M + lambda A)^-1 of eq 6 and its mask. With A = I the matrix is positive definite for
    any lambda > 0, however small (no relative singularity threshold applies); with
    A = diag(M) it is singular only where M has a zero row."""
    lam = _check_damping(damping)
    a = M + lam[..., None, None] * A
    with np.errstate(all="ignore"):  # subnormal entries underflow inside det; masked below
        ok = (_trace(a) > TINY_TRACE) & (np.linalg.det(a) > 0)
        b = _safe_inv(a, ok)
    ok &= np.all(np.isfinite(b), axis=(-2, -1))
    return np.where(ok[..., None, None], b, 0.0), ok


@dataclass(frozen=True)
class Levenberg(DampedMethod):
    """Levenberg's singularity-robust inverse, eq 6 with A = I: ``B = (M + lambda I)^-1``
    (``Levenberg(damping=0.01)``: a fixed lambda)."""

    name: ClassVar[str] = "levenberg"
    label: ClassVar[str] = "Levenberg"
    equation: ClassVar[str] = "6"

    def matrix(self, M, alpha="a1", damping=1e-3):
        return _damped_inverse(M, _eye_like(M), damping)


@dataclass(frozen=True)
class LevenbergMarquardt(DampedMethod):
    """Levenberg-Marquardt, eq 6 with A = diag(M): ``B = (M + lambda diag(M))^-1``."""

    name: ClassVar[str] = "lm"
    label: ClassVar[str] = "Levenberg-Marquardt"
    equation: ClassVar[str] = "6"

    def matrix(self, M, alpha="a1", damping=1e-3):
        return _damped_inverse(M, _diag(M)[..., None, :] * _eye_like(M), damping)


@dataclass(frozen=True)
class Transpose(Method):
    """Jacobian transpose, eq 7: ``B = I``."""

    name: ClassVar[str] = "transpose"
    label: ClassVar[str] = "Jacobian transp."
    equation: ClassVar[str] = "7"

    def matrix(self, M, alpha="a1", damping=1e-3):
        return np.array(_eye_like(M)), np.ones(M.shape[:-2], dtype=bool)

    def scale(self, M, alpha="a1"):
        # 1 / lambda_max would be exact for the dominant direction; tr M is its cheap bound
        tr = _trace(M)
        return np.where(tr > TINY_TRACE, 1.0 / np.where(tr > TINY_TRACE, tr, 1.0), 0.0)


@dataclass(frozen=True)
class ModifiedLM(Method):
    """Modified Levenberg-Marquardt (mLM), eq 8: ``B = diag(M)^-1``."""

    name: ClassVar[str] = "mlm"
    label: ClassVar[str] = "L-M modified"
    equation: ClassVar[str] = "8"

    def matrix(self, M, alpha="a1", damping=1e-3):
        d = _diag(M)
        tr = _trace(M)[..., None]
        ok = np.all((d > SINGULAR_RTOL * tr) & (tr > TINY_TRACE), axis=-1)
        inv = np.where(ok[..., None], 1.0 / np.where(ok[..., None], d, 1.0), 0.0)
        return inv[..., None, :] * _eye_like(M), ok


@dataclass(frozen=True)
class FirstApprox(AlphaMethod):
    """First-order approximation of ``J^#``, eq 12 / row 3 of eq 16: ``B = I - M_alpha / 2``
    with ``M_alpha = alpha M``; ``Y_1 = 2 alpha J^T B`` of eq 9 (``FirstApprox(alpha="a2")``)."""

    name: ClassVar[str] = "approx1"
    label: ClassVar[str] = "1st approx."
    equation: ClassVar[str] = "12"

    def matrix(self, M, alpha="a1", damping=1e-3):
        a, ok = alpha_value(alpha, M)
        b = _eye_like(M) - 0.5 * a[..., None, None] * M
        return np.where(ok[..., None, None], b, 0.0), ok

    def scale(self, M, alpha="a1"):
        return 2.0 * alpha_value(alpha, M)[0]


@dataclass(frozen=True)
class SecondApprox(AlphaMethod):
    """Second-order approximation of ``J^#``, eq 13 / row 4 of eq 16:
    ``B = I + M_a (-3/2 I + M_a (I - M_a / 4))``; ``Y_2 = 4 alpha J^T B`` of eq 9."""

    name: ClassVar[str] = "approx2"
    label: ClassVar[str] = "2nd approx."
    equation: ClassVar[str] = "13"

    def matrix(self, M, alpha="a1", damping=1e-3):
        a, ok = alpha_value(alpha, M)
        ma = a[..., None, None] * M
        eye = _eye_like(M)
        b = eye + ma @ (-1.5 * eye + ma @ (eye - 0.25 * ma))
        return np.where(ok[..., None, None], b, 0.0), ok

    def scale(self, M, alpha="a1"):
        return 4.0 * alpha_value(alpha, M)[0]


#: Every method by name, in the paper's order, with its default parameters.
METHODS: dict[str, Method] = {
    cls.name: cls()
    for cls in (
        PseudoInverse,
        Adjoint,
        Levenberg,
        LevenbergMarquardt,
        Transpose,
        ModifiedLM,
        FirstApprox,
        SecondApprox,
    )
}


def get_method(name: str) -> Method:
    """The :class:`Method` called ``name``, or InvalidInputError listing the known names."""
    try:
        return METHODS[name]
    except (KeyError, TypeError):
        raise InvalidInputError(f"unknown method {name!r}; known: {', '.join(METHODS)}") from None


def method_matrix(
    name: str, M: ArrayLike, alpha: str | float = "a1", damping: float = 1e-3
) -> np.ndarray:
    """The matrix B of method ``name`` for manipulability matrices ``M``.

    Args:
        name: One of :data:`METHODS`: ``pinv``, ``adjoint``, ``levenberg``, ``lm``,
            ``transpose``, ``mlm``, ``approx1``, ``approx2``.
        M: ``J J^T``, shape ``(..., m, m)``, symmetric non-negative definite.
        alpha: For ``approx1``/``approx2``: ``"a1"``..``"a5"`` of eq 21 or a positive number.
        damping: lambda of eq 6 for ``levenberg`` and ``lm`` (positive).

    Returns:
        B of shape ``(..., m, m)``.

    Raises:
        InvalidInputError: unknown method or alpha, bad shape, non-finite M, bad damping.
        SingularMatrixError: B is undefined for some M (the message says how many).
    """
    method = get_method(name)
    M = check_manipulability(M)
    b, ok = method.matrix(M, alpha=alpha, damping=damping)
    if not np.all(ok):
        bad = int(np.size(ok) - np.count_nonzero(ok))
        raise SingularMatrixError(
            f"method {name!r} is undefined for {bad} of {np.size(ok)} matrices M "
            "(singular M, zero diagonal or zero trace)"
        )
    return b
