"""Properties of solve() over its whole option grid, on both engines (hypothesis).

Profiles: ``fast`` (CI) and ``long`` (``--hypothesis-profile=long``: 10 000 cases per property
and robot); see ``tests/conftest.py``. Each case solves a small batch of seeded tasks, some of
them unreachable (goals beyond the workspace), with options drawn from the grid.
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from jacobian_ik.models import ROBOTS, InvalidInputError, load
from jacobian_ik.solvers import METHODS, STATUSES, solve

ROBOT_NAMES = tuple(ROBOTS)
_ROBOTS = {name: load(name) for name in ROBOT_NAMES}
BATCH = 6


def _tasks(robot, seed: int, far: float):
    """Starts within the limits; goals = FK of nearby configurations, the last one pushed
    ``far`` (relative) outside the reachable set."""
    rng = np.random.default_rng(seed)
    q0 = robot.random_q(rng, BATCH)
    q_goal = robot.clip(q0 + rng.normal(0.0, 0.6, q0.shape))
    goal = robot.fk(q_goal)
    goal[-1, : min(2, robot.m)] *= 1.0 + far * 10.0  # may be unreachable
    return q0, goal


kernel_options = st.fixed_dictionaries(
    {
        "method": st.sampled_from(["levenberg", "lm"]),
        "damping": st.one_of(st.none(), st.floats(1e-4, 1.0)),
        "tol": st.sampled_from([1e-3, 1e-6, 1e-9]),
        "max_iter": st.one_of(st.none(), st.integers(0, 60)),
        "joint_limits": st.booleans(),
        "patience": st.one_of(st.none(), st.integers(1, 40)),
        "restarts": st.integers(0, 3),
        "seed": st.integers(0, 2**31),
    }
)

numpy_options = st.fixed_dictionaries(
    {
        "method": st.sampled_from(list(METHODS)),
        "step": st.one_of(st.none(), st.floats(1e-3, 0.5)),
        "step_space": st.sampled_from(["task", "joint"]),
        "tol": st.sampled_from([1e-3, 1e-6]),
        "max_iter": st.integers(0, 80),
        "joint_limits": st.booleans(),
        "backtrack": st.booleans(),
        "fallback": st.sampled_from([None, "transpose"]),
    }
)


def _check_result(robot, res, q0, goal, opts) -> None:
    """The invariants every result must satisfy."""
    for field in (res.q, res.error, res.iterations):
        assert np.isfinite(field).all()
    assert set(res.status.tolist()) <= set(STATUSES)
    err = np.linalg.norm(goal - robot.fk(res.q), axis=-1)
    np.testing.assert_allclose(res.error, err, rtol=1e-9, atol=1e-12)
    conv = res.status == "converged"
    assert np.all(err[conv] <= opts["tol"])
    limits = opts["joint_limits"] and robot.limited.any()
    if limits:
        assert robot.within_limits(res.q).all()
    else:
        assert not np.any(res.status == "limit")
    if (opts.get("max_iter") or 0) == 0 and opts.get("max_iter") is not None:
        np.testing.assert_array_equal(res.q, robot.clip(q0) if limits else q0)


@pytest.mark.parametrize("name", ROBOT_NAMES)
@given(opts=kernel_options, seed=st.integers(0, 2**31), far=st.floats(0.0, 1.0))
def test_engines_agree_with_backtracking(name: str, opts: dict, seed: int, far: float) -> None:
    """With backtracking (the default), the compiled kernel and the numpy reference converge on
    the same tasks, with iterations within 10 there (without restarts; measured worst 6 of
    970 000), give the same
    status on every failing task unless one of them stopped at the budget (``max_iter``:
    rounding moves the iteration where a creeping error last met the 1 % progress rule, by up
    to ~150), and both satisfy every invariant (finite, converged => FK error <= tol, limits)."""
    robot = _ROBOTS[name]
    q0, goal = _tasks(robot, seed, far)
    ours = solve(robot, q0, goal, engine="numba", **opts)
    ref = solve(robot, q0, goal, engine="numpy", **opts)
    for res in (ours, ref):
        _check_result(robot, res, q0, goal, opts)
    conv = ref.status == "converged"
    np.testing.assert_array_equal(ours.status == "converged", conv)
    if opts["restarts"] == 0:  # (with restarts the count includes failed attempts)
        assert np.all(np.abs(ours.iterations - ref.iterations)[conv] <= 10)
    # a failing task's stop may fall on either side of the budget (rounding moves the iteration
    # at which the stall rule fires): then one of the two says max_iter
    differ = ours.status != ref.status
    at_budget = (ours.status == "max_iter") | (ref.status == "max_iter")
    assert np.all(~differ | at_budget), (ours.status, ref.status)


@pytest.mark.parametrize("name", ROBOT_NAMES)
@given(opts=kernel_options, seed=st.integers(0, 2**31), far=st.floats(0.0, 1.0))
def test_kernel_without_backtracking_keeps_the_invariants(name, opts, seed, far) -> None:
    """Without backtracking (chaotic full steps) both engines still satisfy every invariant,
    and the same seed gives identical results."""
    robot = _ROBOTS[name]
    q0, goal = _tasks(robot, seed, far)
    first = solve(robot, q0, goal, backtrack=False, **opts)
    again = solve(robot, q0, goal, backtrack=False, **opts)
    _check_result(robot, first, q0, goal, opts)
    for a, b in ((first.q, again.q), (first.status, again.status), (first.error, again.error)):
        np.testing.assert_array_equal(a, b)
    ref = solve(robot, q0, goal, backtrack=False, engine="numpy", **opts)
    _check_result(robot, ref, q0, goal, opts)


@pytest.mark.parametrize("name", ROBOT_NAMES)
@given(opts=numpy_options, seed=st.integers(0, 2**31), far=st.floats(0.0, 1.0))
def test_every_method_and_step_rule(name: str, opts: dict, seed: int, far: float) -> None:
    """Every method, step rule, fallback and backtracking choice: the invariants hold, and
    ``iterations`` equals the number of recorded updates that moved q."""
    robot = _ROBOTS[name]
    q0, goal = _tasks(robot, seed, far)
    res = solve(robot, q0, goal, record=True, **opts)
    _check_result(robot, res, q0, goal, opts)
    assert res.trajectory is not None and res.task_trajectory is not None
    assert res.trajectory.shape[:1] == (BATCH,) and res.trajectory.shape[2] == robot.n
    moves = np.any(np.diff(res.trajectory, axis=1) != 0, axis=-1).sum(axis=-1)
    np.testing.assert_array_equal(moves, res.iterations)
    np.testing.assert_allclose(res.task_trajectory[:, -1], robot.fk(res.q), atol=1e-12)


bad_options = st.sampled_from(
    [
        {"tol": "1e-6"},
        {"tol": 0.0},
        {"tol": np.nan},
        {"max_iter": np.inf},
        {"max_iter": 2.5},
        {"max_iter": -1},
        {"max_iter": 10**9},
        {"patience": 0},
        {"patience": 2.5},
        {"restarts": -1},
        {"restarts": True},
        {"seed": -3},
        {"fallback": "foo"},
        {"method": "newton"},
        {"damping": -1.0},
        {"damping": "big"},
        {"alpha": "a9", "method": "approx1"},
        {"alpha": 0.5, "method": "pinv"},
        {"step": 0.0},
        {"step_space": "cartesian"},
        {"engine": "gpu"},
        {"record": "yes"},
        {"joint_limits": None},
        {"record": True, "restarts": 2},
    ]
)


@pytest.mark.parametrize("name", ROBOT_NAMES)
@given(bad=bad_options, seed=st.integers(0, 2**31), row=st.integers(0, BATCH - 1))
def test_bad_input_raises_naming_the_parameter_and_changes_nothing(name, bad, seed, row) -> None:
    """A bad option, or a NaN / oversized / complex entry in q0 or goal, raises InvalidInputError
    or TypeError naming the parameter, and leaves the caller's arrays unchanged."""
    robot = _ROBOTS[name]
    q0, goal = _tasks(robot, seed, 0.0)
    keep = q0.copy(), goal.copy()
    key = next(k for k in bad if k != "method") if len(bad) > 1 else next(iter(bad))
    with pytest.raises(InvalidInputError, match=f"`{key}`|{key}"):
        solve(robot, q0, goal, **bad)
    for value, field in ((np.nan, "q0"), (1e300, "goal"), (1j, "q0")):
        arr_q, arr_g = q0.astype(complex) if value == 1j else q0.copy(), goal.copy()
        target = arr_q if field == "q0" else arr_g
        target[row, 0] = value
        with pytest.raises((InvalidInputError, TypeError), match=f"`{field}`"):
            solve(robot, arr_q, arr_g)
    np.testing.assert_array_equal(q0, keep[0])
    np.testing.assert_array_equal(goal, keep[1])
