"""Operation counts: formula 17 vs Table 1, and the instrumented scalar implementations."""

from __future__ import annotations

import numpy as np
import pytest

from jacobian_ik.solvers import method_matrix
from jacobian_ik.solvers.complexity import SCALAR_METHODS, counted_ops, formula17
from jacobian_ik.solvers.paper.paper_data import TABLE1


def test_formula17_equals_table1_exactly() -> None:
    """Eq 17 evaluated at m = 2..6 gives every cell of Table 1 (a) and (b)."""
    for method, cells in TABLE1.items():
        for m, (adds, muls) in cells.items():
            assert formula17(method, m) == (adds, muls), (method, m)


@pytest.mark.parametrize("m", [2, 3, 4, 5, 6])
def test_scalar_implementations_compute_the_right_b(m: int, rng) -> None:
    """The counted scalar code equals method_matrix for every method (so its counts are real)."""
    a = rng.normal(size=(m, m + 1))
    M = a @ a.T
    alpha = 2.0 / np.trace(M)
    for name, fn in SCALAR_METHODS.items():
        param = 0.05 if name in ("levenberg", "lm") else alpha
        ours = np.array([[float(v) for v in row] for row in fn(M.tolist(), param)])
        ref_name = "pinv" if name == "pinv_cholesky" else name
        ref = method_matrix(ref_name, M, alpha=alpha, damping=0.05)
        assert np.allclose(ours, ref, rtol=1e-9, atol=1e-12), name


def test_counted_operations_of_the_cheap_methods() -> None:
    """Counts: transpose 0; mLM m divisions; 1st approx m additions; 2nd approx m(m^2 + 2)
    additions as eq 17; the cofactor pinv grows factorially, the Cholesky pinv cubically."""
    for m in range(2, 7):
        assert counted_ops("transpose", m) == (0, 0)
        assert counted_ops("mlm", m) == (0, m)
        assert counted_ops("approx1", m)[0] == m
        assert counted_ops("approx2", m)[0] == m * (m * m + 2)
    assert counted_ops("pinv", 6)[1] > 10 * counted_ops("pinv_cholesky", 6)[1]
