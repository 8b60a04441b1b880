"""``jacobian-ik train-reach``: the command runs every algorithm and writes a usable model."""

from __future__ import annotations

import json

import gymnasium as gym
import numpy as np
import pytest

import jacobian_ik.envs
from jacobian_ik.envs import DEFAULTS, ENV_IDS
from jacobian_ik.train.cli import main
from jacobian_ik.train.configs import reach_env_kwargs

gym.register_envs(jacobian_ik.envs)

#: Training runs (a few seconds each).
pytestmark = pytest.mark.slow


def test_train_reach_sac_writes_a_model_that_runs_on_its_env(tmp_path):
    """The issue's acceptance command: SAC on planar3 for 1500 steps writes model.zip and a
    config.json from which the env is rebuilt; the model acts in that env's action space."""
    from stable_baselines3 import SAC

    out = tmp_path / "run"
    args = ["train-reach", "--robot", "planar3", "--algo", "sac", "--timesteps", "1500"]
    assert main([*args, "--out", str(out), "--no-progress"]) == 0
    config = json.loads((out / "config.json").read_text())
    assert config["control"] == "task" and config["tolerance"] == "rl"
    assert config["command"].startswith("jacobian-ik train-reach --robot planar3 --algo sac")
    env = gym.make(ENV_IDS["planar3"], **reach_env_kwargs(config))
    model = SAC.load(str(out / "model.zip"), device="cpu")
    obs, _ = env.reset(seed=3)
    action, _ = model.predict(obs, deterministic=True)
    assert action.shape == env.action_space.shape and np.all(np.abs(action) <= 1)
    assert env.unwrapped.tolerance == 0.25  # planar3's RL preset
    table = tmp_path / "table.json"
    evaluate = ["evaluate", "--robot", "planar3", "--episodes", "5", "--seed", "99"]
    assert main([*evaluate, "--model", str(out / "model.zip"), "--json", str(table)]) == 0
    doc = json.loads(table.read_text())
    assert [r["policy"] for r in doc["rows"]][-1] == "agent (sac, task)"
    assert doc["tolerance"] == 0.25 and doc["max_episode_steps"] == 100  # planar3's RL preset
    assert doc["agent"]["algo"] == "sac" and len(doc["rows"]) == 9


def test_the_agent_applies_the_saved_observation_normalizer(tmp_path):
    """train-reach normalises observations (VecNormalize) and saves the statistics beside the
    model; the loaded agent acts on raw observations exactly as the model on normalised ones.
    Without the statistics the model is refused (it would act on the wrong inputs)."""
    from jacobian_ik.models import InvalidInputError
    from jacobian_ik.train.reach_training import load_normalizer, load_reach_agent

    out = tmp_path / "run"
    args = ["train-reach", "--robot", "scara", "--timesteps", "400", "--eval-freq", "200"]
    assert main([*args, "--eval-episodes", "2", "--out", str(out), "--no-progress"]) == 0
    agent, config = load_reach_agent(out / "model.zip")
    assert config["normalize"] and config["max_episode_steps"] == DEFAULTS["scara"].rl_episode_steps
    env = gym.make(ENV_IDS["scara"], **reach_env_kwargs(config))
    stats = load_normalizer(out / "vecnormalize.json", env)  # JSON, no pickle
    obs = env.reset(seed=5)[0]
    by_hand = (obs - stats.obs_rms.mean) / np.sqrt(stats.obs_rms.var + stats.epsilon)
    expected = agent.model.predict(np.clip(by_hand, -10, 10), deterministic=True)[0]
    assert np.allclose(agent.predict(obs)[0], expected)
    assert not np.allclose(stats.obs_rms.mean, 0.0)  # statistics were gathered
    assert not (out / "vecnormalize.pkl").exists()
    (out / "vecnormalize.json").unlink()
    with pytest.raises(InvalidInputError, match=r"vecnormalize\.json"):
        load_reach_agent(out / "model.zip")


@pytest.mark.parametrize("robot", list(ENV_IDS))
def test_the_shipped_reach_agent_of_every_robot_solves_held_out_goals(tmp_path, robot: str):
    """``evaluate --agent`` runs the shipped agent of each robot (train/agents/reach-<robot>/)
    at the settings of its config.json and writes its row; on 40 goals from a seed no run was
    trained, validated or tested on, it solves nearly all (the README's >= 95 % comes from 200
    goals; 40 keep the test short, so the bar here is 85 %)."""
    table = tmp_path / "t.json"
    argv = ["evaluate", "--robot", robot, "--episodes", "40", "--seed", "7000000"]
    assert main([*argv, "--agent", "--json", str(table)]) == 0
    doc = json.loads(table.read_text())
    row = doc["rows"][-1]
    assert row["policy"] == "agent (sac, task)" and doc["agent"]["robot"] == robot
    assert doc["max_episode_steps"] == doc["agent"]["max_episode_steps"]
    assert row["success"] >= 0.85


def test_an_agent_of_another_robot_is_refused(capsys):
    """--model of the PUMA's agent with --robot scara: exit 2, naming both robots."""
    from jacobian_ik.train.reach_training import shipped_reach_agent

    path = shipped_reach_agent("puma")
    assert main(["evaluate", "--robot", "scara", "--model", str(path)]) == 2
    err = capsys.readouterr().err
    assert "'puma'" in err and "scara" in err


@pytest.mark.parametrize(
    "extra",
    [
        ["--algo", "tqc", "--her"],
        ["--algo", "td3", "--control", "joint", "--tolerance", "0.5"],
        ["--algo", "td3", "--control", "joint", "--no-her"],
        ["--algo", "ppo", "--controller", "transpose", "--tolerance", "ik"],
    ],
)
def test_train_reach_runs_every_algorithm(tmp_path, extra: list[str]):
    """TQC (sb3-contrib) with HER, TD3 in joint mode, PPO with the transpose as controller: a
    tiny budget trains and saves (config.json records the settings), and the saved model loads
    and runs as ``evaluate``'s agent row (a HER model needs its env to load)."""
    out = tmp_path / "run"
    args = ["train-reach", "--robot", "puma", "--timesteps", "300", "--eval-freq", "200"]
    assert main([*args, *extra, "--eval-episodes", "2", "--out", str(out), "--no-progress"]) == 0
    config = json.loads((out / "config.json").read_text())
    # joint control with an off-policy algorithm trains with HER unless told otherwise
    her = "--her" in extra or ("joint" in extra and "--no-her" not in extra)
    assert (out / "model.zip").is_file() and config["her"] is her
    doc = tmp_path / "eval.json"
    evaluate = ["evaluate", "--robot", "puma", "--model", str(out / "model.zip")]
    assert main([*evaluate, "--episodes", "2", "--seed", "7", "--json", str(doc)]) == 0
    assert "agent" in doc.read_text()
    if "joint" in extra:  # joint control's own defaults: the log reward, a 3 x 256 network
        from jacobian_ik.train.reach_training import load_reach_agent

        assert config["reward_type"] == "log"  # recorded as trained
        actor = load_reach_agent(out / "model.zip")[0].model.actor.mu
        widths = [layer.out_features for layer in actor if hasattr(layer, "out_features")]
        assert widths == [256, 256, 256, 5]  # the PUMA's 5 joints


@pytest.mark.parametrize(
    ("args", "named"),
    [
        (["--algo", "ppo", "--her"], "--her"),
        (["--controller", "dls"], "controller"),
        (["--tolerance", "loose"], "--tolerance"),
    ],
)
def test_train_reach_refuses_bad_options_before_any_work(tmp_path, capsys, args, named):
    """Bad options exit 2 with one line naming them, and nothing is written."""
    out = tmp_path / "run"
    assert main(["train-reach", *args, "--out", str(out)]) == 2
    assert named in capsys.readouterr().err
    assert not (out / "model.zip").exists()


@pytest.mark.parametrize(
    ("control", "her", "reward"),
    [("task", False, "dense"), ("joint", False, "log"), ("task", True, "sparse"),
     ("joint", True, "log"), ("joint", None, "log"), ("task", None, "dense")],
)  # fmt: skip
def test_the_default_reward_depends_on_control_and_her(control: str, her: bool, reward: str):
    """A run that names no reward trains with the default of its control mode (an explicit
    reward wins); the saved config rebuilds the same env."""
    config = {"robot": "scara", "control": control, "controller": "levenberg", "tolerance": "rl"}
    assert reach_env_kwargs({**config, "her": her})["reward_type"] == reward
    explicit = {**config, "her": her, "reward_type": "dense"}
    assert reach_env_kwargs(explicit)["reward_type"] == "dense"


@pytest.mark.parametrize(
    ("control", "algo", "her", "expected"),
    [("joint", "sac", None, True), ("joint", "td3", None, True), ("joint", "ppo", None, False),
     ("task", "sac", None, False), ("joint", "sac", False, False), ("task", "tqc", True, True)],
)  # fmt: skip
def test_her_defaults_to_on_for_joint_control_with_an_off_policy_algorithm(
    control: str, algo: str, her: bool | None, expected: bool
):
    """``her=None`` resolves by control and algorithm; an explicit choice wins; the env of the
    run is goal-conditioned exactly when it uses HER."""
    from jacobian_ik.train.configs import ReachTrainConfig, uses_her

    config = ReachTrainConfig(robot="scara", control=control, algo=algo, her=her)
    assert uses_her(config) is expected
    assert reach_env_kwargs(config)["goal_conditioned"] is expected


def test_a_her_that_is_not_a_bool_is_refused_before_any_work(tmp_path):
    """``her="no"`` (truthy as a string) raises, naming ``her``, and writes nothing."""
    from jacobian_ik.models import InvalidInputError
    from jacobian_ik.train.configs import ReachTrainConfig
    from jacobian_ik.train.reach_training import train_reach

    with pytest.raises(InvalidInputError, match="her must be"):
        train_reach(ReachTrainConfig(robot="puma", her="no"), tmp_path / "run")  # type: ignore[arg-type]
    assert not (tmp_path / "run").exists()


def test_train_reach_records_the_resolved_her_and_its_command_repeats_it(tmp_path):
    """Joint control without ``--her``/``--no-her`` trains with HER (a Dict observation),
    ``config.json`` records ``her: true``, and the recorded command spells it out."""
    out = tmp_path / "run"
    args = ["train-reach", "--robot", "planar3", "--control", "joint", "--timesteps", "300"]
    assert main([*args, "--eval-freq", "200", "--eval-episodes", "2", "--out", str(out),
                 "--no-progress"]) == 0  # fmt: skip
    config = json.loads((out / "config.json").read_text())
    assert config["her"] is True and config["reward_type"] == "log"
    assert " --her " in config["command"]
    from jacobian_ik.train.reach_training import load_reach_agent

    model = load_reach_agent(out / "final_model.zip")[0].model
    assert set(model.observation_space.spaces) == {"observation", "achieved_goal", "desired_goal"}


def test_the_grid_retrains_a_run_whose_algorithm_settings_changed(tmp_path):
    """A finished grid run is kept only if it trained with the settings the grid would use now:
    the same config fields, the same resolved reward, HER and episode length, and the same
    resolved algorithm keywords (joint control's network included), so a change of the defaults
    retrains instead of reporting an old run."""
    from dataclasses import asdict

    from jacobian_ik.train.configs import ReachTrainConfig
    from jacobian_ik.train.reach_grid import _finished, _resolved_kwargs

    config = ReachTrainConfig(robot="planar4", control="joint", timesteps=100)
    run = tmp_path / "run"
    run.mkdir()
    (run / "model.zip").write_bytes(b"")
    (run / "test.json").write_text("{}")
    saved = {**asdict(config), "algo_kwargs": _resolved_kwargs(config)}
    (run / "config.json").write_text(json.dumps(saved))
    assert _finished(run, config)
    assert saved["algo_kwargs"]["policy_kwargs"]["net_arch"] == [256, 256, 256]
    old = {
        **saved,
        "algo_kwargs": {**saved["algo_kwargs"], "policy_kwargs": {"net_arch": [64, 64]}},
    }
    (run / "config.json").write_text(json.dumps(old))
    assert not _finished(run, config)
    (run / "config.json").write_text(json.dumps({**saved, "seed": 1}))
    assert not _finished(run, config)
    (run / "config.json").write_text(json.dumps({**saved, "reward_type": "log"}))
    assert _finished(run, config)  # the joint default, now named
    (run / "config.json").write_text(json.dumps({**saved, "reward_type": "dense"}))
    assert not _finished(run, config)
    (run / "config.json").write_text(json.dumps({**saved, "her": True}))
    assert _finished(run, config)  # joint control's default, now named
    (run / "config.json").write_text(json.dumps({**saved, "her": False}))
    assert not _finished(run, config)  # trained before HER became joint control's default
    (run / "config.json").write_text(json.dumps({**saved, "max_episode_steps": 150}))
    assert _finished(run, config)  # planar4's RL episode length, now named
    (run / "config.json").write_text(json.dumps({**saved, "max_episode_steps": 100}))
    assert not _finished(run, config)  # trained before planar4's episodes grew to 150 steps
