"""The compiled solver path against the numpy reference, restarts, and the compiled kinematics."""

from __future__ import annotations

import itertools
import os
import subprocess
import sys
import textwrap

import numpy as np
import pytest

from jacobian_ik.models import ROBOTS, InvalidInputError, load
from jacobian_ik.models.jit import kernel_spec
from jacobian_ik.solvers import Restarts, Solver, Tolerance, kernel, rules, solve
from jacobian_ik.solvers.loop import iterate
from jacobian_ik.solvers.rules import RESTART_PATIENCE

pytestmark = pytest.mark.skipif(
    not kernel.AVAILABLE, reason="numba is a dependency; not importable"
)

ROBOT_NAMES = list(ROBOTS)

#: Every option the kernel supports, crossed; patience and max_iter cycle over the sets.
KERNEL_GRID = [
    dict(
        method=method,
        backtrack=backtrack,
        joint_limits=limits,
        damping=damping,
        restarts=restarts,
        seed=1,
        patience=(3, 10, 30)[i % 3],
        max_iter=(None, 5)[(i // 3) % 2],
    )
    for i, (method, backtrack, limits, damping, restarts) in enumerate(
        itertools.product(("levenberg", "lm"), (True, False), (True, False), (None, 0.05), (0, 3))
    )
]

#: Largest share of a robot's grid tasks whose iteration counts may differ between engines.
ITERATION_MISMATCH_SHARE = 0.01


def _tasks(robot, count: int, seed: int = 0):
    rng = np.random.default_rng(seed)
    return robot.random_q(rng, count), robot.fk(robot.random_q(rng, count))


@pytest.mark.parametrize("name", ROBOT_NAMES)
def test_engines_agree_over_the_kernel_option_grid(name: str):
    """Over every option the kernel supports (levenberg/lm, backtracking, limits, fixed and
    adaptive damping, patience 3/10/30, a max_iter exit, restarts), both engines give the same
    status on every task; iterations are equal on every task where patience <= 3 or max_iter
    ends the run, and differ on at most 1 % of the grid's tasks otherwise.

    Why not exact everywhere: the kernel inverts with the adjugate, numpy with LAPACK; the
    rounding-level difference decides, for a task that creeps (stalled or at a limit), at which
    iteration the 1 % progress rule last resets. Measured over four seeds: 0-0.5 % of tasks
    differ (planar4 with lm most), never in status; 0.6 % at worst over a 576-set grid."""
    robot = load(name)
    q0, goal = _tasks(robot, 100, seed=3)
    mismatched = total = 0
    for opts in KERNEL_GRID:
        ref = solve(robot, q0, goal, tol=1e-6, engine="numpy", **opts)
        out = solve(robot, q0, goal, tol=1e-6, engine="numba", **opts)
        np.testing.assert_array_equal(out.status, ref.status, err_msg=str(opts))
        same = out.iterations == ref.iterations
        if opts["patience"] <= 3 or opts["max_iter"] == 5:
            assert np.all(same), opts
        mismatched += int(np.sum(~same))
        total += same.size
        # full steps without backtracking are chaotic enough that a redundant arm's null-space
        # motion drifts by ~1e-5 even at equal iterations: compare q where steps are monotone
        ok = ref.converged & same & opts["backtrack"]
        np.testing.assert_allclose(out.q[ok], ref.q[ok], atol=1e-6, err_msg=str(opts))
        assert np.all(out.error[out.converged] <= 1e-6)
    assert mismatched <= ITERATION_MISMATCH_SHARE * total, (mismatched, total)


@pytest.mark.parametrize("name", ROBOT_NAMES)
def test_kernel_error_is_the_true_distance_within_limits(name: str):
    """The kernel's reported error is the distance at its q (independent numpy FK), and its q
    respects the joint limits."""
    robot = load(name)
    q0, goal = _tasks(robot, 200)
    out = solve(robot, q0, goal, "lm", tol=1e-6, engine="numba")
    dist = np.linalg.norm(goal - robot.fk(out.q), axis=-1)
    np.testing.assert_allclose(out.error, dist, atol=1e-12)
    assert np.all(robot.within_limits(out.q, atol=1e-12))


def test_fixed_damping_and_single_task():
    """A single task gives scalar-shaped results and the same status on both engines."""
    robot = load("puma")
    q0, goal = _tasks(robot, 50, seed=3)
    one = solve(robot, q0[0], goal[0], tol=1e-6, damping=0.01)
    assert one.q.shape == (5,) and one.status.shape == ()
    assert one.status == solve(robot, q0[0], goal[0], tol=1e-6, damping=0.01, engine="numpy").status


#: The methods the kernel runs besides Levenberg/LM (the grid above), crossed with the step rules
#: (full, bounded in task and in joint space) and the limits; the approximations cycle over the
#: alphas. Patience and max_iter are set: a bounded step's defaults (20 000, 200 000) would make
#: the numpy reference crawl.
STEP_GRID = [
    dict(
        method=method,
        step=None if rule is None else 0.02,
        step_space="task" if rule is None else rule,
        joint_limits=limits,
        alpha=("a1", "a2", "a3", "a4", 0.01)[i % 5] if method.startswith("approx") else None,
        patience=30,
        max_iter=300,
    )
    for i, (method, rule, limits) in enumerate(
        itertools.product(
            ("pinv", "transpose", "mlm", "approx1", "approx2"),
            (None, "task", "joint"),
            (True, False),
        )
    )
]

#: Methods whose B needs neither an inverse nor a matrix product: both engines do the same
#: arithmetic in the same order, so they agree bit for bit.
BIT_EXACT = ("transpose", "mlm", "approx1")


@pytest.mark.parametrize("name", ROBOT_NAMES)
def test_engines_agree_over_the_methods_and_step_rules(name: str):
    """pinv, transpose, mLM and the approximations, full and bounded steps, with and without
    limits: the kernel equals the numpy loop bit for bit (q, iterations, status, error) for the
    methods without an inverse; for pinv and approx2 (an adjugate and plain products here,
    LAPACK and BLAS there) the statuses agree on at least 99 % of the tasks and the converged
    tasks reach the tolerance on both."""
    robot = load(name)
    q0, goal = _tasks(robot, 100, seed=4)
    differ = total = 0
    for opts in STEP_GRID:
        ref = solve(robot, q0, goal, tol=1e-4, engine="numpy", **opts)
        out = solve(robot, q0, goal, tol=1e-4, engine="numba", **opts)
        if opts["method"] in BIT_EXACT:
            for field in ("q", "iterations", "status", "error"):
                np.testing.assert_array_equal(getattr(out, field), getattr(ref, field), str(opts))
        differ += int(np.sum(out.status != ref.status))
        total += out.status.size
        assert np.all(out.error[out.converged] <= 1e-4)
        assert np.all(np.isfinite(out.q)) and np.all(np.isfinite(out.error))
        if opts["joint_limits"]:
            assert np.all(robot.within_limits(out.q, atol=1e-12))
    assert differ <= 0.01 * total, (differ, total)


@pytest.mark.parametrize("method", ["transpose", "approx2"])
def test_kernel_records_the_numpy_loops_trajectories(method: str):
    """``record=True`` on the kernel gives the numpy loop's lockstep trajectories: one row per
    iteration of the slowest task, a finished task repeating its last row (bit for bit for the
    transpose, to rounding for approx2)."""
    robot = load("planar4")
    q0, goal = _tasks(robot, 7, seed=2)
    kwargs = dict(step=0.01, step_space="joint", tol=1e-3, max_iter=400, patience=50, record=True)
    ref = solve(robot, q0, goal, method, engine="numpy", **kwargs)
    out = solve(robot, q0, goal, method, engine="numba", **kwargs)
    assert out.trajectory.shape == ref.trajectory.shape
    assert out.task_trajectory.shape == ref.task_trajectory.shape
    np.testing.assert_array_equal(out.iterations, ref.iterations)
    atol = 0.0 if method == "transpose" else 1e-9
    np.testing.assert_allclose(out.trajectory, ref.trajectory, rtol=0, atol=atol)
    np.testing.assert_allclose(out.task_trajectory, ref.task_trajectory, rtol=0, atol=atol)
    np.testing.assert_allclose(out.task_trajectory[:, -1], robot.fk(out.q), atol=1e-12)


@pytest.mark.parametrize(
    ("options", "named"),
    [
        (dict(method="adjoint"), ["method='adjoint'"]),
        (dict(method="approx1", alpha="a5"), ["alpha='a5'"]),
        (dict(fallback="transpose"), ["fallback='transpose'"]),
        (dict(record=True, max_iter=2_000_000), ["record=True with 20 x 2000001 rows"]),
        (
            dict(method="adjoint", fallback="transpose"),
            ["method='adjoint'", "fallback='transpose'"],
        ),
    ],
)
def test_unsupported_options_fall_back_or_raise_naming_them(options, named):
    """With engine="numba" an option the kernel lacks raises, naming exactly the options given;
    with engine="auto" the same call runs the numpy reference (bit-identical result)."""
    robot = load("puma")
    q0, goal = _tasks(robot, 20, seed=5)
    kwargs = {"max_iter": 300, **options}
    with pytest.raises(InvalidInputError, match="engine") as info:
        solve(robot, q0, goal, engine="numba", **kwargs)
    given = str(info.value).split(" (the kernel")[0].split("cannot run: ")[1]
    assert given.split("; ") == named
    auto = solve(robot, q0, goal, engine="auto", **kwargs)
    ref = solve(robot, q0, goal, engine="numpy", **kwargs)
    np.testing.assert_array_equal(auto.q, ref.q)
    np.testing.assert_array_equal(auto.iterations, ref.iterations)


def test_engine_numba_refuses_robots_without_compiled_kinematics():
    """The MuJoCo backend has no compiled kinematics; an unknown engine is refused."""
    robot = load("puma")
    with pytest.raises(InvalidInputError, match="mujoco"):
        solve(load("puma", backend="mujoco"), robot.home, robot.fk(robot.home), engine="numba")
    with pytest.raises(InvalidInputError, match="engine"):
        solve(robot, robot.home, robot.fk(robot.home), engine="cuda")


def test_restarts_reach_the_goals_the_local_method_misses():
    """Restarts lift PUMA success to >= 99 %, keep the first attempt's converged tasks, count
    all attempts, and are reproducible from the seed."""
    robot = load("puma")
    q0, goal = _tasks(robot, 300, seed=1)
    plain = solve(robot, q0, goal, tol=1e-6)
    assert plain.success_rate < 0.9  # limits: about a quarter need another arm branch
    again = solve(robot, q0, goal, tol=1e-6, restarts=10, seed=0)
    assert again.success_rate >= 0.99
    # with restarts every attempt gives up sooner; the first attempt is the numpy loop's with
    # the restart rules (an independent engine), and its converged tasks are kept as they are
    opts = Solver(tolerance=Tolerance(1e-6), restarts=Restarts(10))
    first = iterate(robot, opts, q0.copy(), goal, opts.patience, True, opts.limit_rtol())
    first_converged = first.status == rules.CONVERGED
    assert opts.patience == RESTART_PATIENCE
    assert np.all(again.iterations >= first.iterations)
    assert np.all(again.iterations[first_converged] == first.iterations[first_converged])
    np.testing.assert_allclose(again.q[first_converged], first.q[first_converged], atol=1e-9)
    same = solve(robot, q0, goal, tol=1e-6, restarts=10, seed=0)
    np.testing.assert_array_equal(same.q, again.q)
    assert np.all(np.linalg.norm(goal - robot.fk(again.q), axis=-1)[again.converged] <= 1e-6)
    with pytest.raises(InvalidInputError, match="restarts"):
        solve(robot, q0, goal, restarts=-1)
    with pytest.raises(InvalidInputError, match="record"):
        solve(robot, q0, goal, restarts=2, record=True)


@pytest.mark.parametrize("name", ROBOT_NAMES)
def test_compiled_kinematics_match_the_numpy_models(name: str, rng):
    """Each robot's compiled fkj equals its numpy kinematics (SCARA: both tasks), and the
    MuJoCo backend has none."""
    for task in ("xzphi", "xyphi") if name == "scara" else (None,):
        robot = load(name, task=task)
        fkj, par = kernel_spec(robot)
        q = rng.uniform(robot.lower, robot.upper, size=(200, robot.n))
        x_ref, j_ref = robot.fk_jacobian(q)
        x, jac = np.empty(robot.m), np.empty((robot.m, robot.n))
        for i in range(q.shape[0]):
            fkj(par, q[i], x, jac)
            np.testing.assert_allclose(x, x_ref[i], atol=1e-12)
            np.testing.assert_allclose(jac, j_ref[i], atol=1e-12)
    assert kernel_spec(load(name, backend="mujoco")) is None


def test_kernel_options_carry_the_rules_the_method_and_alpha():
    """The kernel's named options hold the rules of ``rules.py`` and the methods' guards, the
    method's code, alpha as numerator over tr M (a1..a4, for the task dimension) or a number,
    the step bound (-1: full step) and the progress that counts at a limit (restarts: but in the
    last attempt), so the kernel retypes no constant."""
    from jacobian_ik.solvers import FirstApprox, LevenbergMarquardt, SecondApprox, Step
    from jacobian_ik.solvers.kernel_methods import METHOD_CODES
    from jacobian_ik.solvers.methods import SINGULAR_RTOL, TINY_TRACE

    opts = Solver(LevenbergMarquardt(damping=0.2))
    tup = opts.kernel_options(opts.patience, True, 3)
    assert {name: getattr(tup, name) for name in rules.KERNEL_RULES} == rules.KERNEL_RULES
    assert (tup.singular_rtol, tup.tiny_trace) == (SINGULAR_RTOL, TINY_TRACE)
    assert tup.damping == 0.2 and METHOD_CODES[tup.code] == "lm" and tup.step == -1.0
    assert tup.limit_rtol == rules.STALL_RTOL  # the progress that counts at a limit: no restarts
    restarting = Solver(restarts=Restarts(3))
    assert restarting.kernel_options(3, True, 3).limit_rtol == rules.RESTART_LIMIT_RTOL
    assert restarting.kernel_options(3, True, 3, last=True).limit_rtol == rules.STALL_RTOL
    approx = Solver(SecondApprox(alpha="a2"), step=Step(0.01, "joint"))
    tup = approx.kernel_options(approx.patience, True, 3)
    assert (tup.alpha, tup.by_trace, tup.step, tup.joint_step) == (6.0, True, 0.01, True)  # a2
    tup = Solver(FirstApprox(alpha=0.3)).kernel_options(5, True, 2)
    assert (tup.alpha, tup.by_trace) == (0.3, False)
    assert rules.STATUSES[rules.LIMIT] == "limit" and rules.CONVERGED == 0


def test_compiled_entry_points_are_cache_hits_in_a_new_process():
    """After a first process compiled them, a second process loads the solver drivers and the
    env step kernels from numba's cache (no compilation)."""
    script = textwrap.dedent(
        """
        import numpy as np
        import gymnasium as gym
        import jacobian_ik.envs
        from jacobian_ik.envs import ENV_IDS
        from jacobian_ik.envs.reach import kernel as env_fast
        from jacobian_ik.models import load
        from jacobian_ik.solvers import kernel, solve
        gym.register_envs(jacobian_ik.envs)
        robot = load("puma")
        q = robot.random_q(np.random.default_rng(0), 100)
        solve(robot, q[:10], robot.fk(q[:10][::-1]))
        solve(robot, q, robot.fk(q[::-1]))
        env = gym.make(ENV_IDS["puma"], engine="numba")
        env.reset(seed=0)
        env.step(np.zeros(robot.n, dtype=np.float32))
        for f in (kernel._solve_serial, kernel._solve_parallel, env_fast._step_single):
            print(f.__name__, sum(f.stats.cache_hits.values()), sum(f.stats.cache_misses.values()))
        """
    )
    env = {**os.environ, "MUJOCO_GL": os.environ.get("MUJOCO_GL", "egl")}
    run = [sys.executable, "-c", script]
    subprocess.run(run, check=True, capture_output=True, env=env)  # compiles if needed
    out = subprocess.run(run, check=True, capture_output=True, text=True, env=env).stdout
    lines = out.strip().splitlines()
    assert len(lines) == 3, out
    for line in lines:
        _, hits, misses = line.split()
        assert int(hits) >= 1 and int(misses) == 0, line


def test_compiled_env_step_equals_the_numpy_step(robot_name: str):
    """The compiled env step gives the numpy step's observations, rewards and q bit for bit,
    single and vectorised, and raises the same errors."""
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
    """With restarts both engines draw the same starts and keep the same attempt."""
    robot = load("puma")
    q0, goal = _tasks(robot, 120, seed=2)
    ref = solve(robot, q0, goal, tol=1e-6, restarts=5, seed=4, engine="numpy")
    out = solve(robot, q0, goal, tol=1e-6, restarts=5, seed=4, engine="numba")
    np.testing.assert_array_equal(out.status, ref.status)
    np.testing.assert_allclose(out.q[ref.converged], ref.q[ref.converged], atol=1e-6)
    np.testing.assert_array_equal(out.iterations, ref.iterations)


def _splitmix64(key: int, counter: int) -> float:
    """SplitMix64 (Steele, Lea & Flood 2014) in Python integers, an independent copy."""
    mask = (1 << 64) - 1
    z = (key + (counter + 1) * 0x9E3779B97F4A7C15) & mask
    z = ((z ^ (z >> 30)) * 0xBF58476D1CE4E5B9) & mask
    z = ((z ^ (z >> 27)) * 0x94D049BB133111EB) & mask
    return ((z ^ (z >> 31)) >> 11) / 2.0**53


def test_restart_starts_are_a_counter_based_draw_of_the_task_index():
    """The starts are SplitMix64 of (task index, restart, joint) under the seed's key: equal to
    an independent integer implementation, the compiled copy bit for bit, uniform, within the
    limits, and a task's starts do not depend on which other tasks needed restarts."""
    import numba

    from jacobian_ik.solvers.restarts import draw_starts, start_key, uniform_compiled, uniforms

    key = start_key(7)
    assert key == start_key(7) and key != start_key(8)
    counters = np.array([0, 1, 2, 10**6, 2**40 + 3], dtype=np.uint64)
    expect = [_splitmix64(int(key), int(c)) for c in counters]
    np.testing.assert_array_equal(uniforms(key, counters), expect)

    @numba.njit
    def compiled(key, counters):
        out = np.empty(counters.shape[0])
        for i in range(counters.shape[0]):
            out[i] = uniform_compiled(key, counters[i])
        return out

    many = np.arange(200_000, dtype=np.uint64)
    u = uniforms(key, many)
    np.testing.assert_array_equal(compiled(key, many), u)
    counts = np.histogram(u, bins=20, range=(0.0, 1.0))[0]
    assert np.all(np.abs(counts - 10_000) < 500)  # ~5 standard deviations
    assert abs(np.corrcoef(u[:-1], u[1:])[0, 1]) < 0.01
    robot = load("puma")
    starts = draw_starts(robot, np.arange(6), 4, key)
    assert starts.shape == (6, 4, robot.n)
    assert np.all((starts >= robot.lower) & (starts <= robot.upper))
    np.testing.assert_array_equal(draw_starts(robot, np.array([4, 1]), 4, key), starts[[4, 1]])


def test_restart_attempts_give_up_at_a_limit_but_the_last():
    """With restarts, an attempt with a joint at a limit must shrink its error by
    ``RESTART_LIMIT_RTOL`` within its patience, else it is given up (the PUMA's failing first
    attempts, which creep along a limit, end sooner); the last attempt keeps the ordinary
    ``STALL_RTOL``. Checked against the numpy loop run attempt by attempt, with restarts=1 (the
    one restart is the last attempt)."""
    from jacobian_ik.solvers.restarts import draw_starts, start_key

    robot = load("puma")
    q0, goal = _tasks(robot, 200, seed=8)
    opts = Solver(tolerance=Tolerance(1e-6), restarts=Restarts(1, seed=3))
    patience = opts.patience
    first = iterate(robot, opts, q0.copy(), goal, patience, True, opts.limit_rtol())
    creeping = iterate(robot, opts, q0.copy(), goal, patience, True, rules.STALL_RTOL)
    bad = np.flatnonzero(first.status != rules.CONVERGED)
    assert 20 <= bad.size and set(first.status[bad]) == {rules.LIMIT}
    assert first.iterations[bad].sum() < 0.8 * creeping.iterations[bad].sum()
    starts = draw_starts(robot, bad, 1, start_key(3))[:, 0]
    last = iterate(robot, opts, starts, goal[bad], opts.restart_patience, True, rules.STALL_RTOL)
    for engine in ("numpy", "numba"):
        out = solve(robot, q0, goal, tol=1e-6, restarts=1, seed=3, engine=engine)
        np.testing.assert_array_equal(out.iterations[bad], first.iterations[bad] + last.iterations)
        solved = bad[last.status == rules.CONVERGED]
        assert np.all(out.status[solved] == "converged")
        np.testing.assert_allclose(out.q[solved], last.q[last.status == rules.CONVERGED], atol=1e-9)


def test_thread_count_changes_nothing_but_the_driver():
    """``numba.set_num_threads(1)`` runs the serial driver (one thread's buffers), two threads
    the parallel one (a buffer per thread): the same results bit for bit, restarts included,
    on a batch large enough for the parallel path."""
    import numba

    robot = load("puma")
    q0, goal = _tasks(robot, 3 * kernel.PARALLEL_MIN, seed=5)
    before = numba.get_num_threads()
    out = {}
    try:
        for threads in sorted({1, min(2, numba.config.NUMBA_NUM_THREADS)}):
            numba.set_num_threads(threads)
            out[threads] = solve(robot, q0, goal, tol=1e-6, restarts=4, seed=3, engine="numba")
    finally:
        numba.set_num_threads(before)
    one = out[1]
    assert one.converged.mean() > 0.9
    for res in out.values():
        np.testing.assert_array_equal(res.q, one.q)
        np.testing.assert_array_equal(res.iterations, one.iterations)
        np.testing.assert_array_equal(res.status, one.status)


def test_pace_takes_the_faster_driver_and_probes_the_other():
    """Each driver's window filled first (a driver's first call is not counted), then the one
    with the lower mean seconds per iteration (a bimodal parallel window loses), the other
    as a probe PROBE calls after the choice changed and then at doubling intervals up to
    PROBE_MAX while it holds; small batches and one thread are always serial."""
    pace, window = kernel.Pace(), kernel.Pace.WINDOW
    assert pace.choose(kernel.PARALLEL_MIN - 1, 2) == "serial"
    assert pace.choose(10_000, 1) == "serial"
    modes = []
    for _ in range(2 * window + 2):
        mode = pace.choose(10_000, 2)
        modes.append(mode)
        pace.record(mode, {"parallel": 2.0, "serial": 1.0}[mode], 1000)
    assert modes == ["parallel"] * (window + 1) + ["serial"] * (window + 1)
    calls = 8 * kernel.Pace.PROBE_MAX
    chosen = [pace.choose(10_000, 2) for _ in range(calls)]
    probes = [i for i, mode in enumerate(chosen) if mode == "parallel"]
    gaps = np.diff(probes).tolist()
    probe = kernel.Pace.PROBE
    assert gaps[:4] == [probe, 2 * probe, 4 * probe, kernel.Pace.PROBE_MAX]
    assert set(gaps[4:]) == {kernel.Pace.PROBE_MAX}
    assert probes[0] <= kernel.Pace.PROBE  # the first probe: PROBE calls after the switch
    pace.record("parallel", 0.5, 1000)  # one fast call does not decide (the window's mean does)
    after = [pace.choose(10_000, 2) for _ in range(kernel.Pace.PROBE_MAX)]
    assert after.count("parallel") == 1  # the one probe of the interval
    for _ in range(window):  # the load goes away: parallel becomes the faster one
        pace.record("parallel", 0.1, 1000)
    assert pace.choose(10_000, 2) == "parallel"
    bimodal = kernel.Pace()  # parallel mostly faster but once slow (a descheduled thread): serial
    bimodal.record("serial", 1.0, 1000)  # (the first call of each driver is not counted)
    bimodal.record("parallel", 1.0, 1000)
    for k in range(window):
        bimodal.record("serial", 1.0, 1000)
        bimodal.record("parallel", 3.0 if k == 1 else 0.5, 1000)
    calls = kernel.Pace.PROBE - 1
    assert [bimodal.choose(10_000, 2) for _ in range(calls)] == ["serial"] * calls
    # the load goes: each probe now beats serial and is repeated at once, so the window holds
    # only fast calls after WINDOW probes and parallel is chosen (not after PROBE_MAX gaps)
    chosen = []
    for _ in range(kernel.Pace.PROBE + 2 * window + 2):
        mode = bimodal.choose(10_000, 2)
        chosen.append(mode)
        bimodal.record(mode, {"parallel": 0.5, "serial": 1.0}[mode], 1000)
    first = chosen.index("parallel")
    assert chosen[first : first + window + 1] == ["parallel"] * (window + 1)
    assert chosen[-1] == "parallel"


def test_restarts_try_the_nearest_start_first():
    """The restart order is by the distance of k(start) to the goal, ties in drawing order
    (checked against a plain sort per task); that the kernel follows the same order is
    ``test_restarts_numpy_and_compiled_try_the_same_starts`` (equal iterations per task)."""
    from jacobian_ik.solvers.restarts import nearest_first

    robot = load("puma")
    rng = np.random.default_rng(6)
    starts = robot.random_q(rng, (4, 6))
    starts[1, 4] = starts[1, 2]  # a tie: the earlier draw goes first
    goals = robot.fk(robot.random_q(rng, 4))
    ordered = nearest_first(robot, starts, goals)
    for k in range(4):
        dist = [float(np.linalg.norm(robot.fk(s) - goals[k])) for s in starts[k]]
        expect = sorted(range(6), key=lambda r: (dist[r], r))
        np.testing.assert_array_equal(ordered[k], starts[k][expect])


@pytest.mark.parametrize("method", ["pinv", "mlm"])
def test_an_undefined_direction_locks_nothing_whatever_the_buffers_hold(method: str):
    """Where B is undefined before locking (the SCARA at q = 0: J's x row is zero, the quill at
    its limit), the numpy loop locks nothing (its d is 0) and the task ends singular; the kernel
    must too, also after another task left its direction in the reused work buffers."""
    robot = load("scara")
    q0, goal = np.zeros(robot.n), np.array([0.5, 0.9, 0.3])
    ref = solve(robot, q0, goal, method, engine="numpy")
    fresh = solve(robot, q0, goal, method, engine="numba")
    solve(robot, [0.3, 0.9, 0.4, 0.0], [0.5, 0.5, 0.3], method, engine="numba", max_iter=1)
    dirty = solve(robot, q0, goal, method, engine="numba")
    assert ref.status == fresh.status == dirty.status == "singular"
    assert ref.iterations == fresh.iterations == dirty.iterations


@pytest.mark.parametrize("m", [2, 3])
def test_written_out_dls_direction_is_the_general_direction_bit_for_bit(m: int):
    """``kernel_methods.dls_direction`` (the unlocked levenberg/lm direction the kernel runs)
    gives exactly the general ``direction``'s flag, M, B e, d and u with every joint free, over
    random, rank-deficient, zero and non-finite Jacobians and damping 0 to 1."""
    from jacobian_ik.solvers import kernel_methods as km

    rng = np.random.default_rng(m)
    n = m + 2
    for trial in range(400):
        J = rng.normal(size=(m, n)) * 10.0 ** rng.integers(-3, 3)
        if trial % 7 == 1:
            J[1] = J[0]  # rank-deficient
        if trial % 11 == 2:
            J[:] = 0.0
        if trial % 13 == 3:
            J[0, 0] = np.nan
        e = rng.normal(size=m)
        lam = (0.0, 1e-9, 0.1, 1.0)[trial % 4]
        for code in (km.LEVENBERG, km.LM):
            general = [np.zeros((m, m)) for _ in range(5)] + [np.zeros(m), np.zeros(n), np.zeros(m)]
            written = [a.copy() for a in general]
            cols = np.ones(n, dtype=bool)
            rules = (1e-12, 1e-300)  # (SINGULAR_RTOL, TINY_TRACE): any values, the same for both
            ok = km.direction(J, e, lam, (code, 1.0, True), cols, False, tuple(general), rules)
            ok2 = km.dls_direction(J, e, lam, code == km.LM, rules[1], cols, tuple(written))
            assert ok == ok2, (trial, code)
            if ok:
                for k in (0, 5, 6, 7):  # M, B e, d, u
                    np.testing.assert_array_equal(written[k], general[k], err_msg=str(trial))
