"""The compiled solver path against the numpy reference, and restarts."""

from __future__ import annotations

import numpy as np
import pytest

from jacobian_ik.models import InvalidInputError, load
from jacobian_ik.solvers import fast, solve
from jacobian_ik.solvers.solve import RESTART_PATIENCE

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
    # with restarts every attempt gives up sooner; the first attempt is the plain solve with
    # that patience, and its converged tasks are kept as they are
    first = solve(robot, q0, goal, tol=1e-6, patience=RESTART_PATIENCE)
    assert np.all(again.iterations >= first.iterations)
    np.testing.assert_array_equal(again.q[first.converged], first.q[first.converged])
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


def test_compiled_env_step_equals_the_numpy_step(robot_name: str):
    import gymnasium as gym

    import jacobian_ik.envs
    from jacobian_ik.envs import ENV_IDS

    gym.register_envs(jacobian_ik.envs)
    env_id = ENV_IDS[robot_name]
    fast_env, ref_env = gym.make(env_id, engine="numba"), gym.make(env_id, engine="numpy")
    rng = np.random.default_rng(0)
    fast_env.reset(seed=1)
    ref_env.reset(seed=1)
    n = fast_env.unwrapped.robot.n
    for _ in range(300):
        action = rng.uniform(-1.5, 1.5, n).astype(np.float32)  # also outside the box
        a, b = fast_env.step(action), ref_env.step(action)
        np.testing.assert_array_equal(a[0], b[0])
        assert a[1:4] == b[1:4] and type(a[1]) is float and type(a[2]) is bool
        np.testing.assert_array_equal(a[4]["q"], b[4]["q"])
        if a[2] or a[3]:
            fast_env.reset()
            ref_env.reset()
    for bad in ([np.nan] * n, [0.0] * (n + 1), "x"):
        with pytest.raises(InvalidInputError, match="action"):
            fast_env.step(bad)
    vec = {
        e: gym.make_vec(env_id, 16, vectorization_mode="vector_entry_point", engine=e)
        for e in ("numba", "numpy")
    }
    obs = {e: v.reset(seed=5)[0] for e, v in vec.items()}
    np.testing.assert_array_equal(obs["numba"], obs["numpy"])
    for _ in range(250):  # long enough for autoresets
        action = rng.uniform(-1, 1, (16, n))
        a, b = vec["numba"].step(action), vec["numpy"].step(action)
        for x, y in zip(a[:4], b[:4]):
            np.testing.assert_array_equal(x, y)
    q_before = vec["numba"].unwrapped.q.copy()
    action = rng.uniform(-1, 1, (16, n))
    action[7, 0] = np.inf
    with pytest.raises(InvalidInputError, match="finite"):
        vec["numba"].step(action)
    np.testing.assert_array_equal(vec["numba"].unwrapped.q, q_before)  # nothing moved
    with pytest.raises(InvalidInputError, match="engine"):
        gym.make(env_id, engine="numba", goal_conditioned=True)


def test_restarts_numpy_and_compiled_try_the_same_starts():
    robot = load("puma")
    q0, goal = _tasks(robot, 120, seed=2)
    ref = solve(robot, q0, goal, tol=1e-6, restarts=5, seed=4, engine="numpy")
    out = solve(robot, q0, goal, tol=1e-6, restarts=5, seed=4, engine="numba")
    np.testing.assert_array_equal(out.status, ref.status)
    np.testing.assert_allclose(out.q[ref.converged], ref.q[ref.converged], atol=1e-6)
    assert np.mean(out.iterations == ref.iterations) >= 0.8
