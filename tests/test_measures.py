"""Measures: eq 15, the task-space angle, and which of them predicts actual descent."""

from __future__ import annotations

import numpy as np
import pytest

from jacobian_ik.models import InvalidInputError, load
from jacobian_ik.solvers import get_method
from jacobian_ik.solvers.paper.measures import (
    Eq15Grid,
    angle_15,
    angle_stats,
    descent_check,
    goal_offsets,
    random_nonsingular,
    task_angle,
)


def test_goal_grids_follow_eqs_22_to_24() -> None:
    """36 planar goals on a circle of radius 0.1; 36 x 36 SCARA and PUMA goals."""
    g = goal_offsets("planar3")
    assert g.shape == (36, 2) and np.allclose(np.linalg.norm(g, axis=1), 0.1)
    s = goal_offsets("scara")
    assert s.shape == (1296, 3) and np.allclose(np.linalg.norm(s[:, :2], axis=1), 0.1)
    assert s[:, 2].min() == pytest.approx(-np.pi) and s[:, 2].max() < np.pi
    p = goal_offsets("puma")
    assert p.shape == (1296, 3) and np.allclose(np.linalg.norm(p, axis=1), 0.1)


def test_angle_stats_match_numpy() -> None:
    """e_max, mean, population sigma and % > 90 equal a direct computation."""
    a = np.array([0.0, 10.0, 95.0, 120.0, 45.0])
    s = angle_stats(a, bins=18)
    assert (s.e_max, s.e_mean) == (120.0, 54.0)
    assert s.sigma == pytest.approx(np.sqrt(np.mean((a - 54.0) ** 2)))
    assert s.pct_over_90 == 40.0 and sum(s.histogram) == 5


def test_pinv_has_zero_angle_and_transpose_stays_below_90(rng) -> None:
    """Eq 15 is 0 for pinv itself and below 90 deg for the transpose (M PD)."""
    robot = load("puma")
    q = random_nonsingular(robot, rng, 200)
    jac = robot.jacobian(q)
    M = jac @ np.swapaxes(jac, -1, -2)
    e = goal_offsets("puma")[None]
    b, _ = get_method("pinv").matrix(M)
    assert np.max(angle_15(M[:, None], b[:, None], e)) < 1e-6
    b, _ = get_method("transpose").matrix(M)
    assert np.max(angle_15(M[:, None], b[:, None], e)) < np.pi / 2


@pytest.mark.parametrize("robot_name", ["planar3", "scara", "puma"])
def test_task_angle_predicts_actual_descent_and_eq15_does_not(robot_name: str, rng) -> None:
    """A tiny actual step descends exactly where the task angle is below 90 deg; eq 15 below
    90 deg does not guarantee descent (mLM and the a2 approximations disagree with it)."""
    robot = load(robot_name)
    q = random_nonsingular(robot, rng, 300)
    jac = robot.jacobian(q)
    M = jac @ np.swapaxes(jac, -1, -2)
    e = goal_offsets(robot_name)[None]
    disagreements = 0
    for name, alpha in (("mlm", "a1"), ("approx1", "a2"), ("approx2", "a2"), ("transpose", "a1")):
        b, _ = get_method(name).matrix(M, alpha=alpha)
        descends = descent_check(robot, q, np.broadcast_to(e, (q.shape[0], *e.shape[1:])), b)
        ta = np.rad2deg(task_angle(M[:, None], b[:, None], e))
        clear = np.abs(ta - 90) > 1.0  # first order decides away from the boundary
        assert np.array_equal(descends[clear], (ta < 90)[clear])
        a15 = np.rad2deg(angle_15(M[:, None], b[:, None], e))
        disagreements += int(np.sum(((a15 < 90) != descends) & clear))
    assert disagreements > 0


@pytest.mark.parametrize("method", ["pinv", "mlm", "approx2"])
def test_eq15_grid_is_angle_15_and_task_angle_bit_for_bit(method: str, rng) -> None:
    """The grid's shortcuts (the reference computed once, B e by configuration) give exactly
    eq 15's broadcast formula, and the task angle to rounding; descent_check with k(q), J(q)
    given equals it without."""
    robot = load("puma")
    q = robot.random_q(rng, 40)
    jac = robot.jacobian(q)
    M = jac @ np.swapaxes(jac, -1, -2)
    e = goal_offsets("puma")[::7]
    b, _ = get_method(method).matrix(M)
    grid = Eq15Grid(M, e)
    np.testing.assert_array_equal(grid.angles(b), angle_15(M[:, None], b[:, None], e[None]))
    # M (B e) in two products, not one three-operand einsum: the same to rounding (an angle near
    # 0 is arccos of a cosine near 1, where 1e-16 becomes 2e-8 rad)
    np.testing.assert_allclose(
        grid.task_angles(b), task_angle(M[:, None], b[:, None], e[None]), rtol=0, atol=1e-6
    )
    e_all = np.broadcast_to(e, (q.shape[0], *e.shape))
    np.testing.assert_array_equal(
        descent_check(robot, q, e_all, b, at_q=robot.fk_jacobian(q)),
        descent_check(robot, q, e_all, b),
    )


@pytest.mark.parametrize("robot_name", ["planar3", "scara", "puma"])
def test_compiled_eq15_grid_is_the_numpy_grid_bit_for_bit(robot_name: str, rng) -> None:
    """The compiled cosines (``Eq15Grid(compiled=True)``, the default with numba) give exactly
    the numpy expressions' angles, eq 15 and the task angle, for every row of Tables 2-4 (the
    transpose's B is a broadcast view, the others arrays) on m = 2 and m = 3: reproduce's
    numbers do not depend on which path ran. (A numpy whose einsum sums in another order would
    fail here, not change the tables silently.) With numba off (``JACOBIAN_IK_DISABLE_NUMBA``)
    the numpy path is the default and the compiled one is refused."""
    from jacobian_ik.models.jit import AVAILABLE
    from jacobian_ik.solvers.paper.paper_data import STATS_ROWS

    robot = load(robot_name)
    q = robot.random_q(rng, 30)
    jac = robot.jacobian(q)
    M = jac @ np.swapaxes(jac, -1, -2)
    e = goal_offsets(robot_name)[::5]
    if not AVAILABLE:
        assert not Eq15Grid(M, e).compiled
        with pytest.raises(InvalidInputError, match="numba is off"):
            Eq15Grid(M, e, compiled=True)
        return
    fast, ref = Eq15Grid(M, e), Eq15Grid(M, e, compiled=False)
    assert fast.compiled and not ref.compiled
    for label, method, alpha in STATS_ROWS:
        b, _ = get_method(method).matrix(M, alpha=alpha or "a1")
        np.testing.assert_array_equal(fast.angles(b), ref.angles(b), err_msg=label)
        np.testing.assert_array_equal(fast.task_angles(b), ref.task_angles(b), err_msg=label)
    zero = np.zeros_like(M)  # B e = 0: the angle is pi/2 on both paths, never NaN
    np.testing.assert_array_equal(fast.angles(zero), np.full(fast.x_ref.shape[:2], np.pi / 2))
    np.testing.assert_array_equal(fast.task_angles(zero), ref.task_angles(zero))
    with pytest.raises(InvalidInputError, match="compiled=True"):  # m = 4: no compiled sums
        Eq15Grid(np.broadcast_to(np.eye(4), (3, 4, 4)), np.ones((2, 4)), compiled=True)


def test_eq15_grid_takes_any_layout_and_broadcasts_one_b(rng) -> None:
    """The grid gives the same bits whatever the layout of M and e (both taken as C-ordered:
    einsum's summation order follows the layout), one B ``(m, m)`` or ``(1, m, m)`` is every
    configuration's, and a B of another shape is refused naming ``B`` (the compiled loop would
    read past its end)."""
    robot = load("puma")
    q = robot.random_q(rng, 12)
    jac = robot.jacobian(q)
    M = jac @ np.swapaxes(jac, -1, -2)
    e = goal_offsets("puma")[::40]
    b, _ = get_method("mlm").matrix(M)
    for compiled in (True, False) if Eq15Grid(M, e).compiled else (False,):
        base = Eq15Grid(M, e, compiled=compiled)
        odd = Eq15Grid(np.asfortranarray(M), np.asfortranarray(e), compiled=compiled)
        for name in ("angles", "task_angles"):
            ref = getattr(base, name)(b)
            np.testing.assert_array_equal(getattr(odd, name)(np.asfortranarray(b)), ref)
        one = np.eye(3) * 2.0
        full = np.broadcast_to(one, M.shape)
        np.testing.assert_array_equal(base.angles(one), base.angles(full))
        np.testing.assert_array_equal(base.angles(one[None]), base.angles(full))
        with pytest.raises(InvalidInputError, match="`B`"):
            base.angles(np.ones((2, 3, 3)))
