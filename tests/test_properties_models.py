"""Properties of the kinematics and the methods over generated inputs (hypothesis).

Profiles: ``fast`` (CI) and ``long`` (``--hypothesis-profile=long``: 10 000 cases per property
and robot); see ``tests/conftest.py``.
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from jacobian_ik.models import BACKENDS, MAX_ABS, ROBOTS, InvalidInputError, load
from jacobian_ik.solvers import ALPHAS, METHODS, SingularMatrixError, method_matrix

ROBOT_NAMES = tuple(ROBOTS)
finite = st.floats(-MAX_ABS, MAX_ABS, allow_nan=False, allow_infinity=False)
moderate = st.floats(-20.0, 20.0, allow_nan=False, allow_infinity=False)
bad_value = st.sampled_from([np.nan, np.inf, -np.inf, 2 * MAX_ABS, -1e308])

_ROBOTS = {
    (name, backend): load(name, backend=backend) for name in ROBOT_NAMES for backend in BACKENDS
}


def _q(robot, elements, batch: int = 3):
    return arrays(float, (batch, robot.n), elements=elements)


@pytest.mark.parametrize("backend", BACKENDS)
@pytest.mark.parametrize("name", ROBOT_NAMES)
@given(data=st.data())
def test_fk_and_jacobian_finite_for_every_accepted_q(name: str, backend: str, data) -> None:
    """For any q within +-MAX_ABS both backends return finite k(q) and J(q) of the right shape."""
    robot = _ROBOTS[(name, backend)]
    q = data.draw(_q(robot, finite))
    x, jac = robot.fk_jacobian(q)
    assert x.shape == (3, robot.m) and jac.shape == (3, robot.m, robot.n)
    assert np.isfinite(x).all() and np.isfinite(jac).all()


@pytest.mark.parametrize("name", ROBOT_NAMES)
@given(data=st.data())
def test_backends_agree_and_jacobian_is_the_derivative(name: str, data) -> None:
    """At moderate q the analytic and MuJoCo backends agree to 1e-9, and J matches central
    differences of k to 1e-5."""
    analytic, mj = _ROBOTS[(name, "analytic")], _ROBOTS[(name, "mujoco")]
    q = data.draw(_q(analytic, moderate, batch=2))
    xa, ja = analytic.fk_jacobian(q)
    xm, jm = mj.fk_jacobian(q)
    assert np.max(np.abs(xa - xm)) < 1e-9 and np.max(np.abs(ja - jm)) < 1e-9
    h = 1e-6
    eye = np.eye(analytic.n) * h
    fd = np.stack(
        [(analytic.fk(q + eye[j]) - analytic.fk(q - eye[j])) / (2 * h) for j in range(analytic.n)],
        axis=-1,
    )
    assert np.max(np.abs(fd - ja)) < 1e-5


@pytest.mark.parametrize("name", ROBOT_NAMES)
@given(data=st.data())
def test_bad_q_raises_naming_q(name: str, data) -> None:
    """A q with one NaN, inf or too-large entry raises InvalidInputError naming `q`."""
    robot = _ROBOTS[(name, "analytic")]
    q = data.draw(_q(robot, moderate))
    q[data.draw(st.integers(0, 2)), data.draw(st.integers(0, robot.n - 1))] = data.draw(bad_value)
    with pytest.raises(InvalidInputError, match="`q`"):
        robot.fk(q)


@st.composite
def manipulability(draw, m: int):
    """M = J J^T of a random J (m, n) with entries of mixed scale (PSD, possibly singular)."""
    n = draw(st.integers(m - 1, m + 3))
    scale = draw(st.sampled_from([1e-6, 1e-2, 1.0, 1e2, 1e4]))
    jac = draw(arrays(float, (m, n), elements=st.floats(-1, 1))) * scale
    return jac @ jac.T


@pytest.mark.parametrize("m", [2, 3, 6])
@pytest.mark.parametrize("method", METHODS)
@given(data=st.data())
def test_method_matrix_is_finite_or_refuses(method: str, m: int, data) -> None:
    """For any M = J J^T, method_matrix returns a finite (m, m) B or raises SingularMatrixError;
    never NaN or inf."""
    M = data.draw(manipulability(m))
    alpha = data.draw(st.sampled_from(ALPHAS))
    try:
        b = method_matrix(method, M, alpha=alpha)
    except SingularMatrixError:
        return
    assert b.shape == (m, m) and np.isfinite(b).all()


@pytest.mark.parametrize("method", METHODS)
def test_method_matrix_refuses_subnormal_manipulability(method: str) -> None:
    """Regression (long profile): an M of subnormal entries gave numpy warnings and overflowing
    inverses; it is singular for every method now (or B = I for the transpose)."""
    M = np.array([[4.1e-311, 4.1e-311], [4.1e-311, 1e-4]])
    try:
        b = method_matrix(method, M, alpha="a1")
    except SingularMatrixError:
        return
    assert np.isfinite(b).all()
