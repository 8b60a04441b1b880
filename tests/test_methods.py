"""Methods (eq 16): each B against an independent construction; degenerate input; errors."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from jacobian_ik.solvers import (
    ALPHAS,
    METHODS,
    SingularMatrixError,
    alpha_value,
    get_method,
    method_matrix,
)
from jacobian_ik.solvers.paper.measures import task_angle


def _random_jacobians(rng, count: int, m: int, n: int) -> np.ndarray:
    return rng.normal(size=(count, m, n))


def _gram(jac: np.ndarray) -> np.ndarray:
    return jac @ np.swapaxes(jac, -1, -2)


def _ben_israel_cohen(jac: np.ndarray, alpha: np.ndarray, steps: int) -> np.ndarray:
    """Eq 9: Y_0 = alpha J^T, Y_{k+1} = Y_k (2 I - J Y_k), written out independently."""
    y = alpha[:, None, None] * np.swapaxes(jac, -1, -2)
    eye = np.eye(jac.shape[-2])
    for _ in range(steps):
        y = y @ (2 * eye - jac @ y)
    return y


@pytest.mark.parametrize("m", [2, 3, 4, 6])
def test_pinv_inverts_m(m: int, rng) -> None:
    """pinv's B times M is the identity (eq 3)."""
    M = _gram(_random_jacobians(rng, 200, m, m + 2))
    assert np.allclose(method_matrix("pinv", M) @ M, np.eye(m), atol=1e-8)


@pytest.mark.parametrize("alpha", ALPHAS)
@pytest.mark.parametrize(("method", "steps", "factor"), [("approx1", 1, 2.0), ("approx2", 2, 4.0)])
def test_approximations_are_ben_israel_cohen_steps(method, steps, factor, alpha, rng) -> None:
    """J^T B equals Y_1 / (2 alpha) and Y_2 / (4 alpha) of the Ben-Israel-Cohen iteration."""
    jac = _random_jacobians(rng, 300, 3, 5)
    M = _gram(jac)
    a, ok = alpha_value(alpha, M)
    assert np.all(ok)
    y = _ben_israel_cohen(jac, a, steps)
    ours = np.swapaxes(jac, -1, -2) @ method_matrix(method, M, alpha=alpha)
    assert np.allclose(factor * a[:, None, None] * ours, y, rtol=1e-9, atol=1e-12)


def test_alpha_values_follow_eq21(rng) -> None:
    """a1..a5 equal 2/tr, 2m/tr, (m+1)/tr, (m+1)/(2 tr), 2/lambda_max; a4 == a1 for m = 3."""
    M = _gram(_random_jacobians(rng, 50, 3, 4))
    tr = np.trace(M, axis1=1, axis2=2)
    lam_max = np.array([np.linalg.svd(x, compute_uv=False)[0] for x in M])
    expect = {"a1": 2 / tr, "a2": 6 / tr, "a3": 4 / tr, "a4": 4 / (2 * tr), "a5": 2 / lam_max}
    for name, value in expect.items():
        assert np.allclose(alpha_value(name, M)[0], value)
    assert np.allclose(alpha_value("a4", M)[0], alpha_value("a1", M)[0])


def test_closed_forms_of_the_other_methods(rng) -> None:
    """adjoint = det M^-1, Levenberg and LM = explicit inverses, transpose = I, mLM = 1/diag."""
    M = _gram(_random_jacobians(rng, 100, 3, 4))
    inv = np.linalg.inv(M)
    det = np.linalg.det(M)
    assert np.allclose(method_matrix("adjoint", M), det[:, None, None] * inv)
    lam = 0.05
    assert np.allclose(
        method_matrix("levenberg", M, damping=lam), np.linalg.inv(M + lam * np.eye(3))
    )
    d = np.diagonal(M, axis1=1, axis2=2)
    lm_ref = np.linalg.inv(M + lam * np.einsum("ni,ij->nij", d, np.eye(3)))
    assert np.allclose(method_matrix("lm", M, damping=lam), lm_ref)
    assert np.array_equal(method_matrix("transpose", M), np.broadcast_to(np.eye(3), M.shape))
    assert np.allclose(method_matrix("mlm", M), np.einsum("ni,ij->nij", 1 / d, np.eye(3)))


def test_batch_first_over_leading_axes(rng) -> None:
    """M of shape (2, 3, m, m) gives B of the same shape, equal to the per-matrix results."""
    M = _gram(_random_jacobians(rng, 6, 3, 5)).reshape(2, 3, 3, 3)
    for name in METHODS:
        b = method_matrix(name, M, alpha="a5")
        assert b.shape == M.shape
        assert np.allclose(b[1, 2], method_matrix(name, M[1, 2], alpha="a5"))


@st.composite
def _pd_and_error(draw):
    m = draw(st.integers(2, 6))
    a = draw(
        arrays(
            np.float64,
            (m, m + draw(st.integers(0, 3))),
            elements=st.floats(-10, 10, allow_subnormal=False),
        )
    )
    M = a @ a.T + 1e-3 * np.eye(m)
    e = draw(arrays(np.float64, (m,), elements=st.floats(-10, 10, allow_subnormal=False)))
    return M, e


@settings(max_examples=300, deadline=None)
@given(_pd_and_error())
def test_transpose_and_approx_a1_never_ascend(case) -> None:
    """For every PD M and e != 0, transpose and 1st approx a1 give <e, M B e> > 0 (< 90 deg)."""
    M, e = case
    if np.linalg.norm(e) < 1e-6:
        return
    for name, alpha in (("transpose", "a1"), ("approx1", "a1")):
        b = method_matrix(name, M, alpha=alpha)
        assert e @ M @ b @ e > 0
        assert np.rad2deg(task_angle(M, b, e)) < 90.0


def test_singular_m_is_an_error_not_nan() -> None:
    """Singular M for pinv, zero diagonal for mLM, tr M = 0 for approx: error, or ok=False
    with a zero B from Method.matrix; never NaN."""
    singular = np.array([[1.0, 1.0], [1.0, 1.0]])
    zero_diag = np.array([[1.0, 0.0], [0.0, 0.0]])
    zero = np.zeros((2, 2))
    cases = [
        ("pinv", singular),
        ("lm", zero_diag),
        ("mlm", zero_diag),
        ("approx1", zero),
        ("approx2", zero),
        ("adjoint", zero),
    ]
    for name, M in cases:
        with pytest.raises(SingularMatrixError, match=name):
            method_matrix(name, M)
        b, ok = get_method(name).matrix(M[None])
        assert not ok[0] and np.all(b == 0)
    # the adjoint stays defined at a rank-1 M; Levenberg is always defined
    assert np.all(np.isfinite(method_matrix("adjoint", singular)))
    assert np.all(np.isfinite(method_matrix("levenberg", zero, damping=1e-3)))


def test_bad_input_errors() -> None:
    """Unknown method/alpha, non-square or NaN M, and bad damping raise clear ValueErrors."""
    M = np.eye(3)
    with pytest.raises(ValueError, match="unknown method 'pinverse'; known: pinv"):
        method_matrix("pinverse", M)
    with pytest.raises(ValueError, match="unknown alpha 'a6'; known: a1, a2, a3, a4, a5"):
        method_matrix("approx1", M, alpha="a6")
    with pytest.raises(ValueError, match=r"\(\.\.\., m, m\)"):
        method_matrix("pinv", np.ones((3, 2)))
    with pytest.raises(ValueError, match="finite"):
        method_matrix("pinv", np.full((2, 2), np.nan))
    with pytest.raises(ValueError, match="damping"):
        method_matrix("levenberg", M, damping=-1.0)
    with pytest.raises(ValueError, match="alpha"):
        method_matrix("approx2", M, alpha=-0.5)
