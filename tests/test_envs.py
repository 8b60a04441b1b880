"""Reach environments: checkers, determinism, pickling, backends, vector env, policies, errors."""

from __future__ import annotations

import pickle
import warnings

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env as gym_check_env
from stable_baselines3.common.env_checker import check_env as sb3_check_env

import jacobian_ik.envs
from jacobian_ik.envs import (
    DEFAULTS,
    ENV_IDS,
    JacobianPolicy,
    ReachVectorEnv,
    RecordMethod,
    VectorRecordMethod,
)
from jacobian_ik.models import ROBOTS, InvalidInputError, load
from jacobian_ik.solvers import METHODS

gym.register_envs(jacobian_ik.envs)

BACKENDS = ("analytic", "mujoco")


def _rollout(env: gym.Env, seed: int, steps: int, actions_seed: int = 7) -> list[np.ndarray]:
    rng = np.random.default_rng(actions_seed)
    obs, _ = env.reset(seed=seed)
    out = [np.asarray(obs, dtype=float)]
    for _ in range(steps):
        a = rng.uniform(-1, 1, env.action_space.shape).astype(np.float32)
        obs, reward, term, trunc, info = env.step(a)
        out.append(np.concatenate([np.asarray(obs, float), [reward, term, trunc], info["q"]]))
        if term or trunc:
            obs, _ = env.reset()
            out.append(np.asarray(obs, dtype=float))
    return out


@pytest.mark.parametrize("backend", BACKENDS)
@pytest.mark.parametrize("goal_conditioned", [False, True])
def test_checkers_pass_without_warnings(robot_name: str, backend: str, goal_conditioned: bool):
    """Gymnasium's and SB3's env checkers pass, with every warning an error."""
    env = gym.make(ENV_IDS[robot_name], backend=backend, goal_conditioned=goal_conditioned)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        gym_check_env(env.unwrapped, skip_render_check=True)
        sb3_check_env(env.unwrapped, warn=True)


@pytest.mark.parametrize("backend", BACKENDS)
def test_same_seed_same_episodes_and_pickles(robot_name: str, backend: str):
    """Two envs with one seed give identical episodes; a pickled env continues identically."""
    a = gym.make(ENV_IDS[robot_name], backend=backend)
    b = gym.make(ENV_IDS[robot_name], backend=backend)
    ra, rb = _rollout(a, 3, 60), _rollout(b, 3, 60)
    assert len(ra) == len(rb)
    for u, v in zip(ra, rb):
        np.testing.assert_array_equal(u, v)
    c = pickle.loads(pickle.dumps(a))
    act = np.full(a.action_space.shape, 0.3, dtype=np.float32)
    np.testing.assert_array_equal(a.step(act)[0], c.step(act)[0])


def test_backends_give_same_trajectories(robot_name: str):
    """Analytic and MuJoCo kinematics give the same episodes to 1e-9."""
    ra = _rollout(gym.make(ENV_IDS[robot_name], backend="analytic"), 11, 80)
    rm = _rollout(gym.make(ENV_IDS[robot_name], backend="mujoco"), 11, 80)
    assert len(ra) == len(rm)
    for u, v in zip(ra, rm):
        np.testing.assert_allclose(u, v, rtol=0, atol=1e-6)  # obs are float32
    ea, em = gym.make(ENV_IDS[robot_name]), gym.make(ENV_IDS[robot_name], backend="mujoco")
    pa, pm = JacobianPolicy(ea, "pinv"), JacobianPolicy(em, "pinv")
    oa, ia = ea.reset(seed=5)
    om, im = em.reset(seed=5)
    for _ in range(30):
        oa, _, ta, _, ia = ea.step(pa.predict(oa)[0])
        om, _, tm, _, im = em.step(pm.predict(om)[0])
        assert abs(ia["distance"] - im["distance"]) < 1e-9
        np.testing.assert_allclose(ia["q"], im["q"], rtol=0, atol=1e-9)
        if ta or tm:
            assert ta == tm
            break


@pytest.mark.parametrize("goal_conditioned", [False, True])
def test_vector_env_equals_single_env(robot_name: str, goal_conditioned: bool):
    """The native vector env matches single envs (seed + i) step by step, autoreset included."""
    eid, k, seed = ENV_IDS[robot_name], 3, 20
    vec = gym.make_vec(
        eid, k, vectorization_mode="vector_entry_point", goal_conditioned=goal_conditioned
    )
    assert isinstance(vec.unwrapped, ReachVectorEnv)
    singles = [
        gym.make(eid, goal_conditioned=goal_conditioned, max_episode_steps=25) for _ in range(k)
    ]
    vec.unwrapped.max_episode_steps = 25  # short episodes exercise truncation and autoreset
    flat = gym.spaces.flatten
    vo, _ = vec.reset(seed=seed)
    for i, env in enumerate(singles):
        env.reset(seed=seed + i)
    rng = np.random.default_rng(0)
    done = [False] * k
    policy = JacobianPolicy(vec, "pinv")
    for t in range(80):
        if t % 2:
            acts = rng.uniform(-1, 1, vec.action_space.shape).astype(np.float32)
        else:
            acts = policy.predict(vo)[0]
        vo, vr, vterm, vtrunc, vinfo = vec.step(acts)
        for i, env in enumerate(singles):
            if done[i]:
                o, r, term, trunc = env.reset()[0], 0.0, False, False
            else:
                o, r, term, trunc, info = env.step(acts[i])
                assert info["distance"] == vinfo["distance"][i]
            done[i] = term or trunc
            vo_i = {key: val[i] for key, val in vo.items()} if goal_conditioned else vo[i]
            np.testing.assert_array_equal(
                flat(env.observation_space, o), flat(env.observation_space, vo_i)
            )
            assert (r, term, trunc) == (vr[i], vterm[i], vtrunc[i])
    assert vec.unwrapped.elapsed.max() <= 25


@pytest.mark.parametrize("robot", list(ENV_IDS))
def test_pinv_policy_reaches_random_goals(robot: str):
    """The pinv scripted policy reaches >= 99 % of 600 random goals within the episode limit."""
    n = 600
    limit = DEFAULTS[robot].max_episode_steps
    vec = ReachVectorEnv(n, max_episode_steps=limit, robot=robot)
    policy = JacobianPolicy(vec, "pinv")
    vec = VectorRecordMethod(vec, policy.label)
    obs, _ = vec.reset(seed=2024)
    success = np.zeros(n, dtype=bool)
    ended = np.zeros(n, dtype=bool)
    for _ in range(limit):
        obs, _, term, trunc, info = vec.step(policy.predict(obs)[0])
        success |= term & ~ended
        ended |= term | trunc
        assert np.all(np.isfinite(obs))
    assert ended.all()
    assert success.mean() >= 0.99, success.mean()
    assert set(info["method"]) == {"pinv"}


@pytest.mark.parametrize("method", list(METHODS))
def test_every_method_runs_in_evaluate_policy(method: str):
    """Every method runs in SB3's evaluate_policy; each return is -sum |goal - k(q)| recomputed."""
    from stable_baselines3.common.env_util import make_vec_env
    from stable_baselines3.common.evaluation import evaluate_policy

    alpha = "a3" if METHODS[method].uses_alpha else None
    label = JacobianPolicy(gym.make(ENV_IDS["puma"]), method, alpha=alpha).label
    venv = make_vec_env(
        ENV_IDS["puma"],
        n_envs=2,
        seed=0,
        wrapper_class=RecordMethod,
        wrapper_kwargs={"method": label},
    )
    policy = JacobianPolicy(venv, method, alpha=alpha)
    robot, m = load("puma"), 3
    running = np.zeros(2)
    returns: list[float] = []

    def check(local: dict, _globals: dict) -> None:
        i, info = local["i"], local["info"]
        obs = info["terminal_observation"] if local["done"] else local["new_observations"][i]
        goal = np.asarray(obs[-2 * m : -m], dtype=float)  # float32 in the observation
        running[i] -= np.linalg.norm(goal - robot.fk(info["q"]))
        assert info["method"] == label
        if local["done"]:
            returns.append(running[i])
            running[i] = 0.0

    episode_returns, _ = evaluate_policy(
        policy,  # type: ignore[arg-type]
        venv,
        n_eval_episodes=4,
        warn=False,
        callback=check,
        return_episode_rewards=True,
    )
    assert label.startswith(method)
    np.testing.assert_allclose(sorted(episode_returns), sorted(returns), rtol=0, atol=1e-4)
    obs = venv.reset()
    assert np.all(np.abs(policy.predict(obs)[0]) <= 1)


@pytest.mark.parametrize("vector", [False, True])
def test_policy_does_not_write_into_the_env(vector: bool):
    """Building the policy and predicting leave the env's state byte for byte unchanged."""
    if vector:
        env = gym.make_vec(ENV_IDS["scara"], 3, vectorization_mode="vector_entry_point")
    else:
        env = gym.make(ENV_IDS["scara"])
    obs, _ = env.reset(seed=4)
    before = pickle.dumps(vars(env.unwrapped))
    policy = JacobianPolicy(env, "mlm")
    for _ in range(3):
        policy.predict(obs)
    assert pickle.dumps(vars(env.unwrapped)) == before
    assert not hasattr(env.unwrapped, "method")


def test_record_method_adds_only_the_method():
    """RecordMethod adds info["method"] and leaves observations, rewards and other infos alone."""
    plain = gym.make(ENV_IDS["planar4"])
    policy = JacobianPolicy(plain, "approx1")
    wrapped = RecordMethod(gym.make(ENV_IDS["planar4"]), policy.label)
    (o1, i1), (o2, i2) = plain.reset(seed=8), wrapped.reset(seed=8)
    assert i2.pop("method") == "approx1(a1)" and "method" not in i1
    for _ in range(20):
        np.testing.assert_array_equal(o1, o2)
        assert i1.keys() == i2.keys() and i1["distance"] == i2["distance"]
        action = policy.predict(o1)[0]
        o1, r1, t1, u1, i1 = plain.step(action)
        o2, r2, t2, u2, i2 = wrapped.step(action)
        assert (r1, t1, u1) == (r2, t2, u2) and i2.pop("method") == policy.label


def test_paper_tasks_are_expressible():
    """The paper's Tasks 1 and 3 are set by reset options and pinv solves them."""
    tasks = {
        "planar4": (np.deg2rad([15, -30, 45, 10]), [-2.0, -2.0, np.pi / 2]),
        "puma": (np.deg2rad([-45, -15, 25, 50, -10]), [0.803, -0.06, 0.018]),
    }
    for robot, (q0, goal) in tasks.items():
        env = gym.make(ENV_IDS[robot], goal_mode="fixed", max_episode_steps=400)
        obs, info = env.reset(seed=0, options={"q0": q0, "goal": goal})
        np.testing.assert_allclose(info["q"], q0)
        np.testing.assert_allclose(obs[-2 * len(goal) : -len(goal)], goal, atol=1e-6)
        policy = JacobianPolicy(env, "pinv")
        for _ in range(400):
            obs, _, term, trunc, info = env.step(policy.predict(obs)[0])
            if term or trunc:
                break
        assert term and info["distance"] <= env.unwrapped.tolerance
        env.reset()  # fixed mode keeps the goal
        np.testing.assert_allclose(env.unwrapped.goal, goal, atol=1e-12)


def test_policy_does_not_overshoot_a_close_goal():
    """With the goal closer than a full step the pinv action reaches it in one step."""
    env = gym.make(ENV_IDS["planar3"], goal_mode="fixed")
    q0 = np.array([0.3, 0.6, 0.9])
    goal = env.unwrapped.robot.fk(q0 + np.array([0.004, -0.003, 0.002]))
    obs, _ = env.reset(options={"q0": q0, "goal": goal})
    action = JacobianPolicy(env, "pinv").predict(obs)[0]
    assert np.max(np.abs(action)) < 1
    _, _, term, _, info = env.step(action)
    assert term and info["distance"] < 1e-4


def test_goal_conditioned_reward_matches_compute_reward():
    """Sparse, dense and log rewards equal the vectorised compute_reward used by HER."""
    for reward_type in ("dense", "sparse", "log"):
        env = gym.make(ENV_IDS["scara"], goal_conditioned=True, reward_type=reward_type)
        obs, _ = env.reset(seed=1)
        obs, reward, *_, info = env.step(env.action_space.sample())
        batch = env.unwrapped.compute_reward(
            np.stack([obs["achieved_goal"]] * 3), np.stack([obs["desired_goal"]] * 3), [info] * 3
        )
        assert batch.shape == (3,) and np.all(batch == reward)


def test_rgb_array_frame(robot_name: str):
    """An rgb_array frame has the requested shape and is not blank."""
    env = gym.make(ENV_IDS[robot_name], render_mode="rgb_array", width=160, height=120)
    env.reset(seed=0)
    for _ in range(3):
        env.step(env.action_space.sample())
    frame = env.render()
    assert frame.shape == (120, 160, 3) and frame.dtype == np.uint8
    assert frame.std() > 5 and frame.max() > 50
    env.close()


def test_bad_input_raises():
    """Bad actions, options and names raise ValueError naming what was expected."""
    env = gym.make(ENV_IDS["puma"])
    env.reset(seed=0)
    with pytest.raises(ValueError, match="shape"):
        env.step(np.zeros(4, dtype=np.float32))
    with pytest.raises(ValueError, match="finite"):
        env.step(np.array([0, np.nan, 0, 0, 0], dtype=np.float32))
    with pytest.raises(ValueError, match="finite"):
        env.step(np.array([0, np.inf, 0, 0, 0], dtype=np.float32))
    with pytest.raises(ValueError, match="joint limits"):
        env.reset(options={"q0": np.deg2rad([170, 0, 0, 0, 0])})
    with pytest.raises(ValueError, match="shape"):
        env.reset(options={"goal": [0.5, 0.2]})
    with pytest.raises(ValueError, match=", ".join(ROBOTS)):
        jacobian_ik.envs.ReachEnv(robot="pumma")
    with pytest.raises(ValueError, match="analytic, mujoco"):
        gym.make(ENV_IDS["puma"], backend="pybullet")
    with pytest.raises(ValueError, match="mlm"):
        JacobianPolicy(env, "newton")
    with pytest.raises(ValueError, match="dense, sparse"):
        gym.make(ENV_IDS["puma"], reward_type="shaped")
    with pytest.raises(ValueError, match="fixed"):
        gym.make(ENV_IDS["puma"], goal_mode="fixed").reset(seed=0)
    vec = ReachVectorEnv(2, robot="puma")
    vec.reset(seed=0)
    with pytest.raises(ValueError, match="shape"):
        vec.step(np.zeros((3, 5), dtype=np.float32))


@pytest.mark.slow
def test_evaluate_writes_table_and_json(tmp_path, capsys):
    """`jacobian-ik evaluate` prints every policy and writes a JSON with one row per policy."""
    from jacobian_ik.envs.reach.evaluate import POLICIES
    from jacobian_ik.train.cli import main

    out = tmp_path / "eval.json"
    assert main(["evaluate", "--robot", "planar3", "--episodes", "8", "--json", str(out)]) == 0
    text = capsys.readouterr().out
    assert all(method in text for method, _ in POLICIES)
    import json

    rows = json.loads(out.read_text())["rows"]
    assert len(rows) == len(POLICIES) and all(0 <= r["success"] <= 1 for r in rows)


@pytest.mark.parametrize("reward_type", ["dense", "sparse", "log"])
def test_scalar_and_batched_rewards_agree(reward_type: str):
    """The single env's scalar reward equals the batched rule, bit for bit, around the tolerance."""
    from jacobian_ik.envs.common.rewards import distance_reward, step_reward

    tol = 2e-3
    dist = np.array([0.0, np.nextafter(tol, 0), tol, np.nextafter(tol, 1), 0.3, 7.0])
    batch = distance_reward(dist, tol, reward_type)
    scalar = [step_reward(float(d), tol, reward_type) for d in dist]
    assert all(type(r) is float for r in scalar)
    np.testing.assert_array_equal(scalar, batch)
    if reward_type == "sparse":
        np.testing.assert_array_equal(batch, [0, 0, 0, -1, -1, -1])
    if reward_type == "log":  # 0 within tolerance, then minus the halvings to it, times ln 2
        np.testing.assert_array_equal(batch[:3], [0, 0, 0])
        np.testing.assert_allclose(batch[4:], [-np.log2(150) * np.log(2), -np.log(3500)])


def test_log_reward_in_every_env_path():
    """reward_type="log" gives -log(max(|e|, tol) / tol) of the env's own distance in the single
    env (compiled and numpy steps) and in the native vector env."""
    env = gym.make(ENV_IDS["puma"], reward_type="log")
    slow = gym.make(ENV_IDS["puma"], reward_type="log", engine="numpy")
    mode = "vector_entry_point"
    vec = gym.make_vec(ENV_IDS["puma"], 3, vectorization_mode=mode, reward_type="log")
    tol = env.unwrapped.tolerance
    env.reset(seed=4)
    slow.reset(seed=4)
    _, vinfo = vec.reset(seed=4)
    for _ in range(3):
        a = env.action_space.sample()
        _, r, *_, info = env.step(a)
        _, r_slow, *_ = slow.step(a)
        assert r == r_slow == -np.log(max(info["distance"], tol) / tol) < 0
        _, rv, *_, vinfo = vec.step(np.stack([a] * 3))
        np.testing.assert_allclose(rv, -np.log(np.maximum(vinfo["distance"], tol) / tol))


# ------------------------------------------------------------------ task-space control
@pytest.mark.parametrize("backend", BACKENDS)
@pytest.mark.parametrize("goal_conditioned", [False, True])
def test_task_control_passes_both_checkers(robot_name: str, backend: str, goal_conditioned: bool):
    """control="task" (with the RL tolerance): both checkers pass, every warning an error; the
    action space is one entry per task coordinate."""
    env = gym.make(
        ENV_IDS[robot_name],
        backend=backend,
        goal_conditioned=goal_conditioned,
        control="task",
        tolerance="rl",
    )
    assert env.action_space.shape == (env.unwrapped.robot.m,)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        gym_check_env(env.unwrapped, skip_render_check=True)
        sb3_check_env(env.unwrapped, warn=True)


@pytest.mark.parametrize("controller", ["levenberg", "pinv", "transpose", "mlm"])
def test_task_action_moves_the_end_effector_by_task_step(controller: str):
    """A small task action moves k(q) by about ``task_step * action`` (first order; checked with
    the forward kinematics, not the controller's own prediction), every joint moves by at most
    ``step_size``, and the limits hold."""
    env = gym.make(ENV_IDS["puma"], control="task", controller=controller)
    u = env.unwrapped
    rng = np.random.default_rng(3)
    for seed in range(20):
        env.reset(seed=seed)
        a = rng.uniform(-0.2, 0.2, u.robot.m).astype(np.float32)
        q0, x0 = u.q.copy(), u.robot.fk(u.q)
        env.step(a)
        moved = u.robot.fk(u.q) - x0
        assert np.max(np.abs(u.q - q0)) <= u.step_size * (1 + 1e-12)
        assert np.all(u.robot.within_limits(u.q, atol=1e-12))
        if controller in ("levenberg", "pinv") and np.max(np.abs(u.q - q0)) < u.step_size:
            # an uncapped Newton-like step: the motion is the asked displacement to first order
            np.testing.assert_allclose(moved, u.task_step * a, atol=0.1 * np.abs(u.task_step).max())
        else:  # a capped step, or a method that may not descend (mLM then stays: xi = 0)
            assert np.dot(moved, u.task_step * a) >= -1e-9


def _straight_line(error, task_step):
    """The straight-line task policy: ``a = e / task_step``, clipped into the action box."""
    return np.clip(error / task_step, -1, 1).astype(np.float32)


def test_straight_line_task_actions_reach_rl_and_ik_goals():
    """Task control is a usable action space: the straight-line policy ``a = e / task_step``
    (clipped) reaches >= 95 % of PUMA goals at both the RL and the IK tolerance."""
    for tolerance in ("rl", "ik"):
        env = gym.make(ENV_IDS["puma"], control="task", tolerance=tolerance)
        u, solved = env.unwrapped, 0
        for seed in range(40):
            env.reset(seed=seed)
            for _ in range(200):
                _, _, terminated, truncated, info = env.step(
                    _straight_line(u.goal - u.x, u.task_step)
                )
                if terminated or truncated:
                    break
            solved += bool(info["is_success"])
        assert solved >= 0.95 * 40, (tolerance, solved)


def test_task_vector_env_equals_single_envs():
    """The native vector env in task mode matches single envs (seed + i) step by step, with
    autoreset; random actions."""
    eid, k, seed = ENV_IDS["scara"], 3, 7
    kwargs = dict(control="task", tolerance="rl")
    vec = gym.make_vec(eid, k, vectorization_mode="vector_entry_point", **kwargs)
    vec.unwrapped.max_episode_steps = 15
    singles = [gym.make(eid, max_episode_steps=15, **kwargs) for _ in range(k)]
    vo, _ = vec.reset(seed=seed)
    for i, env in enumerate(singles):
        env.reset(seed=seed + i)
    rng, done = np.random.default_rng(1), [False] * k
    for _ in range(50):
        acts = rng.uniform(-1, 1, vec.action_space.shape).astype(np.float32)
        vo, vr, vterm, vtrunc, _ = vec.step(acts)
        for i, env in enumerate(singles):
            if done[i]:
                o, r, term, trunc = env.reset()[0], 0.0, False, False
            else:
                o, r, term, trunc, _ = env.step(acts[i])
            done[i] = term or trunc
            np.testing.assert_array_equal(o, vo[i])
            assert (r, term, trunc) == (vr[i], vterm[i], vtrunc[i])


@pytest.mark.parametrize(
    ("kwargs", "named"),
    [
        (dict(control="cartesian"), "control"),
        (dict(control="task", controller="dls"), "controller"),
        (dict(control="task", task_step=(0.1, 0.1)), "task_step"),
        (dict(control="task", task_step=-0.1), "task_step"),
        (dict(control="task", task_step=float("nan")), "task_step"),
        (dict(tolerance="precise"), "tolerance"),
        (dict(control="task", engine="numba"), "control='joint'"),
    ],
)
def test_task_control_options_are_checked(kwargs: dict, named: str):
    """Bad control options raise an InvalidInputError naming the parameter."""
    with pytest.raises(InvalidInputError, match=named):
        gym.make(ENV_IDS["puma"], **kwargs)


def test_tolerance_presets_and_scripted_policies_in_task_mode():
    """``tolerance="ik"`` is the default, ``"rl"`` the robot's RL preset; a scripted joint-space
    policy refuses a task-control env (its controller is the method)."""
    from jacobian_ik.envs import DEFAULTS

    for name, eid in ENV_IDS.items():
        assert gym.make(eid, tolerance="ik").unwrapped.tolerance == DEFAULTS[name].tolerance
        assert gym.make(eid, tolerance="rl").unwrapped.tolerance == DEFAULTS[name].rl_tolerance
        assert gym.make(eid).unwrapped.tolerance == DEFAULTS[name].tolerance
    with pytest.raises(InvalidInputError, match="joint space"):
        JacobianPolicy(gym.make(ENV_IDS["puma"], control="task"), "pinv")


def test_camera_frames_the_goal_in_nearly_every_reset_frame(robot_name: str):
    """The default camera frames the reachable workspace: the goal marker is visible (MuJoCo's
    segmentation rendering: pixels whose object is the marker's geom) in >= 95 % of 100 seeded
    reset frames. The seeds are fresh: the scene settings were chosen on seeds 0-199 and
    1000-1199."""
    from jacobian_ik.envs.common.rendering import ReachRenderer

    env = gym.make(ENV_IDS[robot_name])
    u = env.unwrapped
    renderer = ReachRenderer(u.robot, "rgb_array", 240, 240)
    try:
        visible = 0
        for seed in range(5000, 5100):
            env.reset(seed=seed)
            visible += renderer.goal_pixels(u.q, u.goal) > 0
    finally:
        renderer.close()
    assert visible >= 95, visible


@pytest.mark.parametrize("name", sorted(ROBOTS))
def test_rl_episode_steps_is_the_shortest_length_the_straight_line_needs(name):
    """``rl_episode_steps`` follows its rule (``ReachDefaults``): the shortest of 50, 100, 150
    and 200 steps at which the straight-line task policy ``a = e / task_step`` (clipped) solves
    >= 99 % of 300 goals at the RL tolerance, so that the limit caps no agent by more than a
    point. First-success step of each goal, from a native vector env without a time limit."""
    from jacobian_ik.envs.common.sampling import task_error

    k = 300
    vec = gym.make_vec(
        ENV_IDS[name], k, vectorization_mode="vector_entry_point", control="task", tolerance="rl"
    )
    u = vec.unwrapped
    u.max_episode_steps = None
    vec.reset(seed=1000)
    first = np.full(k, np.inf)
    for t in range(1, 201):
        e = task_error(u.x, u.goal, u.robot)
        _, _, terminated, _, _ = vec.step(_straight_line(e, u.task_step))
        first[np.isinf(first) & terminated] = t
    solved = {length: float(np.mean(first <= length)) for length in (50, 100, 150, 200)}
    enough = [length for length, share in solved.items() if share >= 0.99]
    assert enough and DEFAULTS[name].rl_episode_steps == min(enough), solved
