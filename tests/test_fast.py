"""The compiled solver path against the numpy reference, and restarts."""

from __future__ import annotations

import numpy as np
import pytest

from jacobian_ik.models import InvalidInputError, load
from jacobian_ik.solvers import fast, solve

pytestmark = pytest.mark.skipif(not fast.AVAILABLE, reason="numba is a dependency; not importable")


def _tasks(robot, count: int, seed: int = 0):
    rng = np.random.default_rng(seed)
    return robot.random_q(rng, count), robot.fk(robot.random_q(rng, count))


@pytest.mark.parametrize("method", ["levenberg", "lm"])
def test_kernel_matches_the_numpy_reference(robot_name: str, method: str):
    robot = load(robot_name)
    q0, goal = _tasks(robot, 300)
    ref = solve(robot, q0, goal, method, tol=1e-6, engine="numpy")
    out = solve(robot, q0, goal, method, tol=1e-6, engine="numba")
    np.testing.assert_array_equal(out.status, ref.status)
    # rounding (LAPACK vs a Gauss-Jordan inverse) may shift a stalled task's last iterations
    assert np.mean(out.iterations == ref.iterations) >= 0.8
    ok = ref.converged
    np.testing.assert_allclose(out.q[ok], ref.q[ok], atol=1e-6)
    # the kernel's reported error is the true distance at its q (independent FK)
    np.testing.assert_allclose(
        out.error, np.linalg.norm(goal - robot.fk(out.q), axis=-1), atol=1e-12
    )
    assert np.all(out.error[out.converged] <= 1e-6)
    assert np.all(robot.within_limits(out.q, atol=1e-12))


def test_fixed_damping_and_single_task():
    robot = load("puma")
    q0, goal = _tasks(robot, 50, seed=3)
    ref = solve(robot, q0, goal, "levenberg", damping=0.01, tol=1e-6, engine="numpy")
    out = solve(robot, q0, goal, "levenberg", damping=0.01, tol=1e-6, engine="numba")
    np.testing.assert_array_equal(out.status, ref.status)
    one = solve(robot, q0[0], goal[0], tol=1e-6)
    assert one.q.shape == (5,) and one.status.shape == ()
    assert one.status == solve(robot, q0[0], goal[0], tol=1e-6, engine="numpy").status


def test_engine_numba_refuses_what_it_cannot_do():
    robot = load("puma")
    with pytest.raises(InvalidInputError, match="engine"):
        solve(robot, robot.home, robot.fk(robot.home), "mlm", engine="numba")
    with pytest.raises(InvalidInputError, match="engine"):
        solve(load("puma", backend="mujoco"), robot.home, robot.fk(robot.home), engine="numba")
    with pytest.raises(InvalidInputError, match="engine"):
        solve(robot, robot.home, robot.fk(robot.home), engine="cuda")


def test_restarts_reach_the_goals_the_local_method_misses():
    robot = load("puma")
    q0, goal = _tasks(robot, 300, seed=1)
    plain = solve(robot, q0, goal, tol=1e-6)
    assert plain.success_rate < 0.9  # limits: about a quarter need another arm branch
    again = solve(robot, q0, goal, tol=1e-6, restarts=10, seed=0)
    assert again.success_rate >= 0.99
    assert np.all(again.iterations >= plain.iterations)
    np.testing.assert_array_equal(again.q[plain.converged], plain.q[plain.converged])
    same = solve(robot, q0, goal, tol=1e-6, restarts=10, seed=0)
    np.testing.assert_array_equal(same.q, again.q)
    assert np.all(np.linalg.norm(goal - robot.fk(again.q), axis=-1)[again.converged] <= 1e-6)
    with pytest.raises(InvalidInputError, match="restarts"):
        solve(robot, q0, goal, restarts=-1)
    with pytest.raises(InvalidInputError, match="record"):
        solve(robot, q0, goal, restarts=2, record=True)


def test_compiled_kinematics_match_the_numpy_models(robot_name: str, rng):
    from jacobian_ik.models.compiled import fkj, kernel_spec

    for task in ("xzphi", "xyphi") if robot_name == "scara" else (None,):
        robot = load(robot_name, task=task)
        kind, par = kernel_spec(robot)
        q = rng.uniform(robot.lower, robot.upper, size=(200, robot.n))
        x_ref, j_ref = robot.fk_jacobian(q)
        x, jac = np.empty(robot.m), np.empty((robot.m, robot.n))
        for i in range(q.shape[0]):
            fkj(kind, par, q[i], x, jac)
            np.testing.assert_allclose(x, x_ref[i], atol=1e-12)
            np.testing.assert_allclose(jac, j_ref[i], atol=1e-12)
    assert kernel_spec(load(robot_name, backend="mujoco")) is None
