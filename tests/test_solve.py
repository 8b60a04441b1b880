"""The IK solver: convergence on reachable goals, failure on unreachable ones, limits, errors."""

from __future__ import annotations

import numpy as np
import pytest

from jacobian_ik.models import load
from jacobian_ik.solvers import METHODS, solve


def _near_tasks(robot, rng, count: int, spread: float = 0.5):
    """Starts within limits and goals = fk of a configuration near the start (reachable)."""
    q0 = robot.random_q(rng, count)
    target = robot.clip(q0 + rng.normal(0, spread, q0.shape))
    target = np.clip(target, robot.lower, robot.upper)
    return q0, robot.fk(target)


def test_default_solver_converges_on_reachable_goals(robot_name: str, rng) -> None:
    """solve(robot, q0, goal, tol=1e-6) with its defaults converges on >= 99 % of near goals,
    with |e| <= tol wherever it says converged."""
    robot = load(robot_name)
    q0, goal = _near_tasks(robot, rng, 300)
    res = solve(robot, q0, goal, tol=1e-6)
    assert res.success_rate >= 0.99
    err = np.linalg.norm(goal - robot.fk(res.q), axis=-1)
    assert np.all(err[res.converged] <= 1e-6)
    assert np.allclose(err, res.error)


@pytest.mark.parametrize("method", sorted(set(METHODS) - {"mlm"}))
def test_every_method_converges_with_a_bounded_task_step(method: str, rng) -> None:
    """Every method whose step always descends (all but mLM, with alpha = a1) reaches >= 90 %
    of near PUMA goals with a 1 cm task-space step bound."""
    robot = load("puma")
    q0, goal = _near_tasks(robot, rng, 20, spread=0.2)
    res = solve(
        robot,
        q0,
        goal,
        method,
        step=0.01,
        step_space="task",
        tol=1e-4,
        max_iter=20_000,
        alpha="a1" if METHODS[method].uses_alpha else None,
    )
    assert res.success_rate >= 0.9
    assert np.all(np.isfinite(res.q))


def _puma_reach() -> float:
    """An upper bound on the PUMA's |k(q)| [m], tight at the stretched arm (typed from eq 20).

    ``(A, z)`` is ``a2 (c2, -s2) + d4 (s23, c23)`` plus the tool's in-plane part of length
    ``sqrt(d6^2 - t^2)``, and ``p = d2 + t`` with ``t = d6 s4 s5``; so ``|k|^2 <= (a2 + d4 +
    sqrt(d6^2 - t^2))^2 + (d2 + t)^2``, maximised over ``t`` on a fine grid.
    """
    a2, d2, d4, d6 = 0.432, 0.0745, 0.432, 0.056
    t = np.linspace(-d6, d6, 2_000_001)
    return float(np.sqrt(np.max((a2 + d4 + np.sqrt(d6**2 - t**2)) ** 2 + (d2 + t) ** 2)))


#: Goals 1 mm past the workspace boundary (reach typed independently: planar l = 1+2+3 and
#: 1+2+3+3; the SCARA's quill tops out at d1 + 0.8 = 1.6 m and reaches 0.8 m radially).
PAST = 1e-3
UNREACHABLE = [
    ("planar3", [6.0 + PAST, 0.0]),
    ("planar4", [0.0, 9.0 + PAST, 0.0]),
    ("scara", [0.2, 1.6 + PAST, 0.0]),
    ("scara", [0.8 + PAST, 1.0, 0.0]),
    ("puma", [_puma_reach() + PAST, 0.0, 0.0]),
]


@pytest.mark.parametrize(("robot_name", "goal"), UNREACHABLE)
@pytest.mark.parametrize("method", [None, "pinv", "mlm", "transpose"])
def test_unreachable_goal_is_reported_as_failure(robot_name, goal, method) -> None:
    """A goal just (1 mm) past the workspace boundary never ends 'converged', its error is at
    least its distance to the workspace, and nothing is NaN."""
    robot = load(robot_name)
    res = solve(
        robot, robot.home, goal, method, step=None if method is None else 0.05, max_iter=3000
    )
    assert str(res.status) != "converged"
    assert np.isfinite(res.error) and res.error >= PAST * (1 - 1e-6)
    assert np.all(np.isfinite(res.q))


def test_mlm_without_fallback_stalls_instead_of_ascending(rng) -> None:
    """Without a fallback an mLM step that would ascend (or crawl below floating-point
    resolution) ends the task as 'stalled'; with the transpose fallback every task converges,
    fallback steps are taken; without the fallback the distance never grows."""
    robot = load("puma")
    q0, goal = _near_tasks(robot, rng, 40, spread=0.3)
    kw = {"step": 0.01, "tol": 1e-4, "max_iter": 3000, "record": True}
    plain = solve(robot, q0, goal, "mlm", **kw)
    gated = solve(robot, q0, goal, "mlm", fallback="transpose", **kw)
    assert np.any(plain.status == "stalled")
    assert np.all(gated.status == "converged")
    assert np.sum(gated.fallbacks) > 0 and np.sum(plain.fallbacks) == 0
    dist = np.linalg.norm(goal[:, None, :] - plain.task_trajectory, axis=-1)
    assert np.all(np.diff(dist, axis=1) <= 1e-9)


def test_batch_equals_one_at_a_time(rng) -> None:
    """N tasks solved in lockstep give the same result as N separate calls."""
    robot = load("scara")
    q0, goal = _near_tasks(robot, rng, 8)
    batch = solve(robot, q0, goal, "mlm", step=0.01, max_iter=2000)
    for k in range(8):
        one = solve(robot, q0[k], goal[k], "mlm", step=0.01, max_iter=2000)
        assert np.allclose(one.q, batch.q[k]) and one.iterations == batch.iterations[k]
        assert one.status == batch.status[k]


def test_joint_limits_are_respected(rng) -> None:
    """Every recorded PUMA configuration stays within the joint limits."""
    robot = load("puma")
    q0 = robot.random_q(rng, 100)
    goal = robot.fk(robot.random_q(rng, 100))
    res = solve(robot, q0, goal, record=True, max_iter=100)
    assert res.trajectory is not None
    assert np.all(robot.within_limits(res.trajectory, atol=1e-12))


def test_record_gives_trajectories() -> None:
    """record=True returns (T+1, n) and (T+1, m) paths starting at q0 and fk(q0)."""
    robot = load("planar4")
    res = solve(robot, robot.home, [3.0, 3.0, 0.5], "pinv", step=0.05, record=True)
    assert res.trajectory.shape[-1] == 4 and res.task_trajectory.shape[-1] == 3
    assert np.allclose(res.trajectory[0], robot.home)
    assert np.allclose(res.task_trajectory[0], robot.fk(robot.home))
    assert res.trajectory.shape[0] >= int(res.iterations) + 1


def test_singular_start_is_reported_not_nan() -> None:
    """pinv from the stretched planar3 arm (singular M) ends 'singular' with finite output."""
    robot = load("planar3")
    res = solve(robot, np.zeros(3), [3.0, 1.0], "pinv")
    assert str(res.status) == "singular"
    assert np.all(np.isfinite(res.q)) and np.isfinite(res.error)


@pytest.mark.parametrize("method", ["lm", "pinv", "mlm", "levenberg"])
def test_a_lock_that_leaves_a_task_row_without_joints_drops_that_row(method: str) -> None:
    """The SCARA's quill at its upper limit, pushed further by the error: locking it leaves the
    task row it alone moves with a zero Jacobian row (M singular). The direction is then that of
    the reduced problem (the other rows, the free joints), built here independently."""
    from jacobian_ik.solvers import get_method, limited_direction

    robot = load("scara")
    q = np.array([[0.3, 0.5, robot.upper[2], 0.2]])
    J = robot.jacobian(q)
    free_row = np.all(J[0][:, [0, 1, 3]] == 0.0, axis=-1)
    assert free_row.tolist() == [False, True, False]  # row 1 is the quill's alone
    e = np.array([[0.01, 1e-3, 0.02]])  # e[1] > 0 pushes the quill up, out of its range
    lam = 0.05
    _, ok, d, u, past = limited_direction(get_method(method), robot, q, J, e, "a1", lam)
    Jr = J[0][np.ix_([0, 2], [0, 1, 3])]
    Mr = Jr @ Jr.T
    B = {
        "lm": np.linalg.inv(Mr + lam * np.diag(np.diag(Mr))),
        "levenberg": np.linalg.inv(Mr + lam * np.eye(2)),
        "pinv": np.linalg.inv(Mr),
        "mlm": np.diag(1.0 / np.diag(Mr)),
    }[method]
    dr = Jr.T @ B @ e[0, [0, 2]]
    assert ok.all() and not past.any()
    np.testing.assert_allclose(d[0], [dr[0], dr[1], 0.0, dr[2]], rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(u[0], [(Mr @ B @ e[0, [0, 2]])[0], 0.0, (Mr @ B @ e[0, [0, 2]])[1]])


def test_goal_at_the_quill_limit_converges_on_both_engines() -> None:
    """Regression (found by the long property run): SCARA goals whose quill coordinate is the
    quill's limit, LM with tol 1e-9. The kernel locked the quill on a rounding-level push and
    reported ``limit`` where the numpy engine converged; both now drop the row and converge."""
    robot = load("scara")
    rng = np.random.default_rng(9840687)
    q0 = robot.random_q(rng, 6)
    goal = robot.fk(robot.clip(q0 + rng.normal(0.0, 0.6, q0.shape)))
    opts = {"method": "lm", "tol": 1e-9, "restarts": 0}
    ours = solve(robot, q0, goal, engine="numba", **opts)
    ref = solve(robot, q0, goal, engine="numpy", **opts)
    assert (ours.status == "converged").all() and (ref.status == "converged").all()
    assert np.all(np.linalg.norm(goal - robot.fk(ours.q), axis=-1) <= 1e-9)


def test_bad_input_errors() -> None:
    """Unknown method/alpha/step space, alpha for a method without one, bad shapes, NaN goal
    and q0 outside the limits raise ValueErrors that name the parameter."""
    robot = load("puma")
    q, g = robot.home, [0.5, 0.1, 0.1]
    with pytest.raises(ValueError, match="unknown method"):
        solve(robot, q, g, "newton")
    with pytest.raises(ValueError, match="unknown alpha"):
        solve(robot, q, g, "approx1", alpha="a9")
    with pytest.raises(ValueError, match="alpha"):
        solve(robot, q, g, "pinv", alpha="a1")
    with pytest.raises(ValueError, match="step_space"):
        solve(robot, q, g, step=0.1, step_space="cartesian")
    with pytest.raises(ValueError, match=r"`goal` must have shape \(\.\.\., 3\)"):
        solve(robot, q, [0.5, 0.1])
    with pytest.raises(ValueError, match="`q0`"):
        solve(robot, q[:3], g)
    with pytest.raises(ValueError, match="finite"):
        solve(robot, q, [np.nan, 0, 0])
    with pytest.raises(ValueError, match="joint limits"):
        solve(robot, np.full(5, 3.0), g)
    with pytest.raises(ValueError, match="tol"):
        solve(robot, q, g, tol=0)


def _settings(kind: str, **kwargs):
    """A settings object of :mod:`jacobian_ik.solvers` built from ``kwargs`` (for the table)."""
    from jacobian_ik.solvers import FirstApprox, Levenberg, Restarts, Solver, Tolerance

    makers = {
        "solver": Solver,
        "restarts": lambda **kw: Restarts(kw.pop("restarts")),
        "levenberg": Levenberg,
        "approx1": FirstApprox,
        "tolerance": Tolerance,
    }
    return makers[kind](**kwargs)


@pytest.mark.parametrize(
    ("kwargs", "name", "settings"),
    [
        (dict(max_iter=-1), "max_iter", ("solver", {})),
        (dict(max_iter=2.5), "max_iter", ("solver", {})),
        (dict(patience=-3), "patience", ("solver", {})),
        (dict(restarts=1.5), "restarts", ("restarts", {})),
        (dict(restarts=True), "restarts", ("restarts", {})),
        (dict(damping="large"), "damping", ("levenberg", {})),
        (dict(damping=-1.0), "damping", ("levenberg", {})),
        (dict(method="approx1", alpha=-2.0), "alpha", ("approx1", dict(alpha=-2.0))),
        (dict(fallback="newton"), "newton", ("solver", {})),
        (dict(engine="cuda"), "engine", ("solver", {})),
        (dict(tol=float("nan")), "tol", ("tolerance", {})),
    ],
)
def test_solve_options_name_the_bad_parameter(kwargs, name, settings) -> None:
    """The settings object that carries a value (a Solver, a method, Restarts, Tolerance)
    rejects a bad one when made, with an error naming it, and so does solve."""
    kind, own = settings
    with pytest.raises(ValueError, match=name):
        _settings(kind, **(own or kwargs))
    robot = load("puma")
    with pytest.raises(ValueError, match=name):
        solve(robot, robot.home, robot.fk(robot.home), **kwargs)


def test_solve_options_resolve_the_step_dependent_defaults() -> None:
    """Full steps default to 500 iterations, patience 30 and backtracking; bounded steps to
    200 000, 20 000 and none; restarts cap the patience at RESTART_PATIENCE."""
    from jacobian_ik.solvers import Levenberg, Restarts, Solver, Step
    from jacobian_ik.solvers.rules import RESTART_PATIENCE

    full, bounded = Solver(), Solver(step=Step(0.01))
    assert (full.max_iter, full.patience, full.backtrack) == (500, 30, True)
    assert (bounded.max_iter, bounded.patience, bounded.backtrack) == (200_000, 20_000, False)
    assert Solver(restarts=Restarts(2)).patience == RESTART_PATIENCE
    assert Solver(restarts=Restarts(2), patience=50).restart_patience == RESTART_PATIENCE
    assert full.method.adaptive and not Solver(Levenberg(damping=0.1)).method.adaptive
