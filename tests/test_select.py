"""The method-selector env, its gates, training and evaluation."""

from __future__ import annotations

import itertools
import json
import warnings

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env as gym_check_env
from stable_baselines3.common.env_checker import check_env as sb3_check_env

import jacobian_ik.envs  # noqa: F401  (registers the ids)
from jacobian_ik.envs import ENV_IDS, SELECT_DEFAULTS, SELECT_IDS, GatePolicy, MethodSelectEnv
from jacobian_ik.models import InvalidInputError
from jacobian_ik.solvers.complexity import iteration_ops
from jacobian_ik.solvers.paper.paper_data import TABLE1
from jacobian_ik.train.cli import main
from jacobian_ik.train.configs import TrainConfig
from jacobian_ik.train.rollout import held_out_tasks, load_model, rollout
from jacobian_ik.train.selector import BASELINES, evaluate_selector, shipped_model
from jacobian_ik.train.training import train


def test_checkers_pass(robot_name: str):
    """Gymnasium's and SB3's checkers pass; the id's episode limit is the robot's default."""
    env = gym.make(SELECT_IDS[robot_name])
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        gym_check_env(env.unwrapped, skip_render_check=True)
        sb3_check_env(env.unwrapped)
    assert env.spec.max_episode_steps == SELECT_DEFAULTS[robot_name].max_episode_steps


@pytest.mark.parametrize("methods", [("transpose", "mlm"), ("pinv", "approx2", "levenberg")])
def test_observations_finite_and_inside_the_space(methods):
    """Observations stay inside the bounded space and rewards stay finite for any action set."""
    env = MethodSelectEnv("scara", methods=methods)
    rng = np.random.default_rng(0)
    for seed in range(5):
        obs, _ = env.reset(seed=seed)
        for _ in range(60):
            assert env.observation_space.contains(obs)
            obs, reward, term, _trunc, info = env.step(int(rng.integers(len(methods))))
            assert np.isfinite(reward) and np.all(np.isfinite(info["q"]))
            if term:
                break


def _direction(robot, q, e, method):
    """Independent d = J^T B e and u = J d with numpy.linalg (no limits active)."""
    jac = robot.jacobian(q)
    mm = jac @ jac.T
    b = np.eye(robot.m) if method == "transpose" else np.diag(1.0 / np.diag(mm))
    d = jac.T @ b @ e
    return d, jac @ d


@pytest.mark.parametrize("method", ["transpose", "mlm"])
def test_step_rule_moves_the_predicted_task_motion_by_h(method):
    """One step equals min(h / |u|, xi*) d computed with numpy.linalg; |J dq| = h."""
    env = MethodSelectEnv("planar3", methods=(method,))
    robot, h = env.robot, SELECT_DEFAULTS["planar3"].step
    env.reset(seed=3, options={"q0": [0.3, 0.8, -0.5], "goal": [3.0, 2.0]})
    q = env.core.q[0].copy()
    e = env.core.e[0].copy()
    d, u = _direction(robot, q, e, method)
    xi_star = (e @ u) / (u @ u)
    expected = q + min(h / np.linalg.norm(u), xi_star) * d
    env.step(0)
    np.testing.assert_allclose(env.core.q[0], expected, atol=1e-12)
    assert np.linalg.norm(robot.jacobian(q) @ (expected - q)) == pytest.approx(h)


def test_full_step_and_joint_step_options():
    """step="full" drops the bound; step_space="joint" bounds |dq| by h."""
    env = MethodSelectEnv("puma", step="full")
    assert env.core.h is None
    env = MethodSelectEnv("puma", step=0.01, step_space="joint")
    env.reset(seed=0)
    q = env.core.q[0].copy()
    env.step(1)
    assert np.linalg.norm(env.core.q[0] - q) <= 0.01 + 1e-12


def test_cost_models():
    """Costs are 1 per step or iteration_ops relative to the cheapest; the reward uses them."""
    it = MethodSelectEnv("puma")
    fl = MethodSelectEnv("puma", cost="flops", methods=("transpose", "mlm", "pinv"))
    np.testing.assert_array_equal(it.step_costs(), [1.0, 1.0])
    n, m = 5, 3
    ops = [iteration_ops(k, n, m) for k in ("transpose", "mlm", "pinv")]
    np.testing.assert_allclose(fl.step_costs(), np.array(ops) / ops[0])
    # Table 1's count of B is part of each iteration's count; the shared work is the same
    pinv_b = sum(TABLE1["pinv"][m])
    assert ops[2] - pinv_b > ops[0]
    assert ops[1] - ops[0] == sum(TABLE1["mlm"][m]) + m
    _, info0 = fl.reset(seed=1)
    _, reward, *_, info = fl.step(2)
    floor = 0.1 * fl.tolerance
    progress = np.log(max(info0["distance"], floor) / max(info["distance"], floor))
    assert info["ops"] == ops[2]
    assert reward == pytest.approx(progress - 0.05 * ops[2] / ops[0], rel=1e-12, abs=1e-15)


def test_unreachable_goal_never_succeeds():
    """A goal beyond the reach is never reported as reached, and nothing becomes non-finite."""
    env = MethodSelectEnv("planar3")
    obs, info = env.reset(seed=0, options={"goal": [6.4, 0.0]})  # reach is 6 m
    for _ in range(300):
        obs, reward, term, _trunc, info = env.step(1)
        assert not term and not info["is_success"]
        assert np.all(np.isfinite(obs)) and np.isfinite(reward)
    assert info["distance"] > 0.3


def test_bad_input_raises():
    """Bad method names, costs, robots, steps and actions raise, naming the parameter."""
    with pytest.raises(InvalidInputError, match="method"):
        MethodSelectEnv("puma", methods=("transpose", "newton"))
    with pytest.raises(InvalidInputError, match="distinct"):
        MethodSelectEnv("puma", methods=("mlm", "mlm"))
    with pytest.raises(InvalidInputError, match="cost"):
        MethodSelectEnv("puma", cost="joules")
    with pytest.raises(InvalidInputError, match="robot"):
        MethodSelectEnv("kuka")
    with pytest.raises(InvalidInputError, match="step"):
        MethodSelectEnv("puma", step=-1.0)
    env = MethodSelectEnv("puma")
    with pytest.raises(gym.error.ResetNeeded):
        env.step(0)
    env.reset(seed=0)
    with pytest.raises(InvalidInputError, match="action"):
        env.step(2)
    with pytest.raises(InvalidInputError, match="action"):
        env.step("mlm")
    with pytest.raises(InvalidInputError, match="gate"):
        GatePolicy(("pinv",), MethodSelectEnv("puma", methods=("pinv",)).layout, "safeguard")


def _run_gate(robot: str, rule: str, episodes: int = 40):
    env = MethodSelectEnv(robot)
    gate = GatePolicy.for_env(env, rule)
    steps = []
    for seed in range(episodes):
        obs, info = env.reset(seed=seed)
        for _ in range(SELECT_DEFAULTS[robot].max_episode_steps):
            core = env.core
            facts = {
                "episode": seed,
                "dist": float(core.dist[0]),
                "obs": obs,
                "uphill": core.predicted_ascent()[0].copy(),
                "cos": [
                    (core.e[0] @ core.u[0, k])
                    / (np.linalg.norm(core.e[0]) * np.linalg.norm(core.u[0, k]) + 1e-300)
                    for k in range(core.k)
                ],
            }
            action = int(gate.predict(obs)[0])
            obs, _, term, _, info = env.step(action)
            steps.append((facts, action, info))
            if term:
                break
    return env, steps


@pytest.mark.parametrize("robot", ["scara", "puma"])
def test_safeguard_never_takes_an_uphill_step(robot):
    """The safeguard takes mLM unless <e, u_mlm> <= 0 and never a predicted-uphill step."""
    _env, steps = _run_gate(robot, "safeguard")
    switched = 0
    for facts, action, info in steps:
        assert not info["predicted_ascent"]
        # mLM unless its direction points uphill
        assert action == (0 if facts["uphill"][1] else 1)
        switched += action == 0
    assert switched > 0  # the test has teeth: mLM does point uphill on these tasks


def test_paper_gate_switches_after_a_step_without_progress():
    """The paper's gate takes one transpose step right after an mLM step that did not help."""
    _, steps = _run_gate("scara", "paper_gate")
    switched = 0
    for (f_prev, a_prev, info_prev), (facts, action, _) in itertools.pairwise(steps):
        if facts["episode"] != f_prev["episode"]:
            assert action == 1  # a new episode starts with mLM
            continue
        stuck = a_prev == 1 and not info_prev["distance"] < f_prev["dist"]
        assert action == (0 if stuck else 1)
        switched += stuck
    assert switched > 0


def test_greedy_takes_the_better_aligned_direction():
    """Greedy picks the candidate whose predicted motion has the larger cosine with e."""
    _, steps = _run_gate("planar3", "greedy")
    for facts, action, _ in steps:
        cos = facts["cos"]
        if abs(cos[0] - cos[1]) > 1e-6:
            assert action == int(np.argmax(cos))


def test_transpose_never_points_uphill():
    """The transpose direction never points uphill (<e, M e> >= 0)."""
    _, steps = _run_gate("puma", "transpose", episodes=20)
    assert not any(info["predicted_ascent"] for _, _, info in steps)


def test_baselines_on_held_out_tasks_match_the_single_env():
    """The batched evaluator replays exactly the single env's episodes."""
    env = MethodSelectEnv("planar3")
    tasks = held_out_tasks(env, 5, 77)
    out = rollout(env, GatePolicy.for_env(env, "mlm"), tasks, 200)
    for i in range(5):
        env.reset(seed=77 + i)
        np.testing.assert_array_equal(env.core.q[0], tasks[0][i])
        steps, term = 0, False
        while steps < 200 and not term:
            *_, term, _, _ = env.step(1)
            steps += 1
        assert out["iterations"][i] == steps
        assert out["success"][i] == term
    rows = evaluate_selector("planar3", None, episodes=20, seed=5)
    assert [r.policy for r in rows] == ["oracle", "search", *BASELINES]
    pinv, oracle, search = rows[-1], rows[0], rows[1]
    assert pinv.success == 1.0 and pinv.mean_iterations < rows[2].mean_iterations
    pure = [r for r in rows if r.policy in ("transpose", "mlm")]
    assert oracle.success >= max(r.success for r in pure)
    assert oracle.mean_iterations <= min(r.mean_iterations for r in pure)
    assert search.success >= oracle.success and search.mean_iterations <= oracle.mean_iterations


@pytest.mark.slow
def test_tiny_training_run_and_round_trip(tmp_path):
    """A tiny PPO run saves a model and config that load back and predict alike."""
    config = TrainConfig(robot="planar3", timesteps=256, n_envs=2, eval_freq=128, eval_episodes=2)
    config.algo_kwargs = {"n_steps": 64, "batch_size": 64}
    path = train(config, tmp_path, progress_bar=False)
    assert path.is_file() and (tmp_path / "final_model.zip").is_file()
    saved = json.loads((tmp_path / "config.json").read_text())
    assert saved["robot"] == "planar3" and saved["algo"] == "ppo"
    model, cfg = load_model(path)
    assert cfg["timesteps"] == 256
    env = MethodSelectEnv("planar3")
    obs, _ = env.reset(seed=0)
    a1, _ = model.predict(obs, deterministic=True)
    model2, _ = load_model(path)
    a2, _ = model2.predict(obs, deterministic=True)
    assert int(a1) == int(a2) and env.action_space.contains(int(a1))


@pytest.mark.slow
def test_dqn_trains(tmp_path):
    """DQN trains on the selector env and loads back as DQN."""
    config = TrainConfig(robot="puma", algo="dqn", timesteps=300, n_envs=1, eval_freq=10_000)
    config.algo_kwargs = {"learning_starts": 100}
    path = train(config, tmp_path, progress_bar=False)
    model, cfg = load_model(path)
    assert cfg["algo"] == "dqn" and type(model).__name__ == "DQN"


def test_shipped_models_exist(robot_name: str):
    """Every robot ships a model whose config records robot, seed and command."""
    _model, config = load_model(shipped_model(robot_name))
    assert config["robot"] == robot_name
    assert config["seed"] is not None and config["command"].startswith("jacobian-ik train")


@pytest.mark.slow
def test_evaluate_selector_cli_json(tmp_path, capsys):
    """`jacobian-ik evaluate-selector` writes one finite JSON row per policy and a plot."""
    out = tmp_path / "sel.json"
    plot = tmp_path / "sel.png"
    code = main(
        [
            "evaluate-selector",
            "--robot",
            "puma",
            "--episodes",
            "20",
            "--json",
            str(out),
            "--plot",
            str(plot),
        ]
    )
    assert code == 0
    payload = json.loads(out.read_text())
    assert payload["robot"] == "puma"
    policies = ["agent", "distilled", "universal", "universal_distilled"]  # (all shipped)
    policies += ["oracle", "search", *BASELINES]
    assert [r["policy"] for r in payload["rows"]] == policies
    for row in payload["rows"]:
        assert {"success", "mean_iterations", "median_iterations", "flops"} <= set(row)
        assert all(np.isfinite(v) for v in row.values() if isinstance(v, float))
    assert payload["rows"][0]["seeds"] == 1 and payload["rows"][0]["success_ci"] is None
    assert plot.stat().st_size > 0
    printed = capsys.readouterr().out
    assert "agent vs best" in printed and "universal vs best" in printed


def test_evaluate_selector_rejects_wrong_robot(tmp_path):
    """A model of another robot or a missing model file exits with code 2."""
    assert (
        main(["evaluate-selector", "--robot", "scara", "--model", str(shipped_model("puma"))]) == 2
    )
    assert main(["evaluate-selector", "--robot", "scara", "--model", str(tmp_path / "x.zip")]) == 2


def test_rgb_array_frame():
    """An rgb_array frame has the requested shape and is not blank."""
    env = gym.make(SELECT_IDS["planar3"], render_mode="rgb_array", width=64, height=48)
    env.reset(seed=0)
    env.step(1)
    frame = env.render()
    assert frame.shape == (48, 64, 3) and frame.dtype == np.uint8
    assert frame.std() > 5 and frame.max() > 50
    env.close()


def test_registered_ids_are_unchanged():
    """The ids derived from the robot names are exactly the published ones."""
    names = {"planar3": "Planar3", "planar4": "Planar4", "scara": "Scara", "puma": "Puma"}
    assert ENV_IDS == {r: f"jacobian_ik/Reach-{n}-v0" for r, n in names.items()}
    assert SELECT_IDS == {r: f"jacobian_ik/MethodSelect-{n}-v2" for r, n in names.items()}


def test_gym_make_gives_the_selector_env(robot_name: str):
    """gym.make of each selector id builds MethodSelectEnv for that robot, equal to the class."""
    env = gym.make(SELECT_IDS[robot_name])
    assert isinstance(env.unwrapped, MethodSelectEnv)
    assert env.unwrapped.robot.name == robot_name
    direct = MethodSelectEnv(robot_name)
    (o1, i1), (o2, i2) = env.reset(seed=6), direct.reset(seed=6)
    for action in (1, 0, 1, 1):
        np.testing.assert_array_equal(o1, o2)
        np.testing.assert_array_equal(i1["q"], i2["q"])
        o1, r1, *_, i1 = env.step(action)
        o2, r2, *_, i2 = direct.step(action)
        assert r1 == r2 and i1["method"] == i2["method"] == direct.methods[action]


def test_paired_success_difference_and_its_interval():
    """The agent row's paired difference with the best single rule is the mean of (agent -
    rule) task by task, its bootstrap interval contains it and is a percentile interval of that
    difference (checked against a direct resampling of the tasks); one model bootstraps the
    tasks alone, several the seeds too; equal rollouts give exactly 0 with a zero-width interval."""
    from jacobian_ik.train.selector import _agent_row

    rng = np.random.default_rng(0)
    tasks = 1000
    rule = rng.random(tasks) < 0.9
    rule[:60] = False
    agent = rule.copy()
    agent[:60] = True  # the agent also solves 60 of the rule's failures ...
    agent[np.flatnonzero(rule)[:10]] = False  # ... and misses 10 of its successes

    def out(ok: np.ndarray) -> dict[str, np.ndarray]:
        zeros = np.zeros(tasks, dtype=int)
        iterations = np.where(ok, 20, 200)
        return {
            "success": ok,
            "iterations": iterations,
            "ops": 40 * iterations,
            **dict(ascents=zeros, mlm_steps=zeros),
        }

    baselines = {"transpose": out(rule), "mlm": out(np.zeros(tasks, dtype=bool))}
    row = _agent_row([out(agent)], 0, baselines)
    expect = float(np.mean(agent.astype(float) - rule))
    assert row.compared_with == "transpose" and row.success_diff == pytest.approx(expect)
    low, high = row.success_diff_ci
    assert low <= expect <= high and low > 0  # a clear gain: the interval excludes 0
    diff = agent.astype(float) - rule
    means = [diff[rng.integers(0, tasks, tasks)].mean() for _ in range(2000)]
    assert low == pytest.approx(np.percentile(means, 2.5), abs=0.004)
    assert high == pytest.approx(np.percentile(means, 97.5), abs=0.004)
    seeds = _agent_row([out(agent), out(rule)], 0, baselines)  # second seed = the rule itself
    assert seeds.success_diff == pytest.approx(expect / 2)
    assert seeds.success_diff_ci[0] <= expect / 2 <= seeds.success_diff_ci[1]
    same = _agent_row([out(rule)], 0, baselines)
    assert same.success_diff == 0.0 and same.success_diff_ci == (0.0, 0.0)


def test_a_single_task_has_no_interval():
    """With one task there is nothing to resample: no interval (None), not an error."""
    from jacobian_ik.train.rollout import bootstrap_interval as _interval

    assert _interval(np.array([[1.0], [0.0]])) is None
    assert _interval(np.array([[1.0, 0.0, 1.0]])) is not None
