"""solve() from several Python threads at once gives what it gives alone (hypothesis).

The parallel driver is pinned (``kernel.pin_driver``), so that the property does not depend on
which driver the thread policy picks under the machine's load; a batch of at least
``kernel.PARALLEL_MIN`` tasks is what runs on it. Profiles as ``tests/conftest.py``: ``long``
runs 10 000 cases per property.
"""

from __future__ import annotations

from concurrent.futures import ThreadPoolExecutor

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from jacobian_ik.models import ROBOTS, example_arms, load
from jacobian_ik.solvers import kernel, solve

#: The paper's robots and two file arms on the compiled chain (a full pose at m = 6, and a
#: position task of a 7-joint arm: other buffer shapes, the chain's kinematics).
_ROBOTS = {name: load(name) for name in ROBOTS}
_ROBOTS["ur5e-pose"] = load(example_arms()["ur5e"], task="pose")
_ROBOTS["panda-position"] = load(example_arms()["panda"], task="position")
ROBOT_NAMES = tuple(_ROBOTS)
THREADS = 4
JOBS = 6


def _jobs(robot, seed: int, size: int):
    """``JOBS`` batches of reachable goals from starts within the limits (seeded)."""
    rng = np.random.default_rng(seed)
    return [(robot.random_q(rng, size), robot.fk(robot.random_q(rng, size))) for _ in range(JOBS)]


def _check_together(robot, jobs, **kw) -> None:
    """Every threaded call equals the same call made alone, and every task it reports converged
    has an error by the robot's own FK within tol."""
    with kernel.pin_driver("parallel"):
        alone = [solve(robot, q0, goal, **kw) for q0, goal in jobs]
        with ThreadPoolExecutor(THREADS) as pool:
            together = list(pool.map(lambda job: solve(robot, *job, **kw), jobs * 3))
    tol = kw.get("tol", 1e-6)
    for k, res in enumerate(together):
        ref = alone[k % len(jobs)]
        np.testing.assert_array_equal(res.q, ref.q)
        np.testing.assert_array_equal(res.iterations, ref.iterations)
        np.testing.assert_array_equal(res.status, ref.status)
        goal = jobs[k % len(jobs)][1]
        err = np.linalg.norm(robot.task_error(robot.fk(res.q), goal), axis=-1)
        assert np.all(err[res.converged] <= tol * (1 + 1e-9))


@pytest.mark.parametrize("name", ROBOT_NAMES)
@given(
    seed=st.integers(0, 2**31 - 1),
    size=st.integers(kernel.PARALLEL_MIN, 3 * kernel.PARALLEL_MIN),
    restarts=st.sampled_from([0, 0, 3]),
    method=st.sampled_from([None, "levenberg", "transpose", "mlm"]),
    tol=st.sampled_from([1e-4, 1e-6, 1e-9]),
)
def test_threaded_solves_equal_serial_ones(name, seed, size, restarts, method, tol):
    """Concurrent solve() calls on the pinned parallel driver return the same q, iterations
    and statuses as the same calls one after another, and never a false convergence."""
    robot = _ROBOTS[name]
    _check_together(robot, _jobs(robot, seed, size), method=method, tol=tol, restarts=restarts,
                    seed=seed)  # fmt: skip


def test_one_start_many_goals_runs_on_the_kernel():
    """One start broadcast against many goals (a read-only broadcast inside solve) runs on the
    compiled engine and equals the numpy engine's answer and the explicit repeated start."""
    for robot in _ROBOTS.values():
        rng = np.random.default_rng(3)
        goal = robot.fk(robot.random_q(rng, 2 * kernel.PARALLEL_MIN))
        one = solve(robot, robot.home, goal, engine="numba")
        many = solve(robot, np.repeat(robot.home[None], len(goal), axis=0), goal, engine="numba")
        reference = solve(robot, robot.home, goal, engine="numpy")
        np.testing.assert_array_equal(one.q, many.q)
        np.testing.assert_array_equal(one.status, reference.status)
        np.testing.assert_allclose(one.q, reference.q, atol=1e-6)


def test_pin_driver_refuses_an_unknown_mode():
    """pin_driver names its parameter for a mode other than serial, parallel or None."""
    with pytest.raises(ValueError, match="mode"), kernel.pin_driver("threads"):
        pass
