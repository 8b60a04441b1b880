"""Training is deterministic for a seed: train twice, compare (as SB3's test_deterministic)."""

from __future__ import annotations

import numpy as np
import pytest

pytest.importorskip("stable_baselines3")

from jacobian_ik.envs import MethodSelectEnv
from jacobian_ik.train.configs import TrainConfig
from jacobian_ik.train.rollout import load_model
from jacobian_ik.train.training import train


def _train(tmp_path, name: str, seed: int):
    config = TrainConfig(robot="planar3", timesteps=256, n_envs=2, seed=seed, eval_freq=128)
    config.eval_episodes = 2
    config.algo_kwargs = {"n_steps": 64, "batch_size": 64}
    return load_model(train(config, tmp_path / name, progress_bar=False))[0]


def _actions_and_params(model) -> tuple[np.ndarray, np.ndarray]:
    env = MethodSelectEnv("planar3")
    obs = np.stack([env.reset(seed=s)[0] for s in range(32)])
    actions, _ = model.predict(obs, deterministic=True)
    params = np.concatenate([p.detach().numpy().ravel() for p in model.policy.parameters()])
    return np.asarray(actions), params


def test_training_twice_with_one_seed_gives_the_same_model(tmp_path) -> None:
    """Two runs with one seed give identical network weights and identical sampled actions; a
    different seed gives different weights (so the comparison can fail)."""
    a_actions, a_params = _actions_and_params(_train(tmp_path, "a", seed=3))
    b_actions, b_params = _actions_and_params(_train(tmp_path, "b", seed=3))
    np.testing.assert_array_equal(a_params, b_params)
    np.testing.assert_array_equal(a_actions, b_actions)
    _, c_params = _actions_and_params(_train(tmp_path, "c", seed=4))
    assert not np.array_equal(a_params, c_params)


def test_the_kept_snapshot_is_the_best_validated_one(tmp_path) -> None:
    """``model.zip`` is the snapshot with the most validation successes (then the fewest
    iterations): measured again by ``evaluate_selector``, which draws the same tasks itself, it
    scores exactly the best entry of ``evaluations.npz``; the snapshots differ (so keeping the
    wrong one would show), the final policy is validated too, and ``config.json`` names the kept
    snapshot."""
    import json

    from jacobian_ik.train.selector import evaluate_selector

    config = TrainConfig(robot="planar3", timesteps=1100, n_envs=2, seed=5, eval_freq=256)
    config.eval_episodes = 40
    config.algo_kwargs = {"n_steps": 64, "batch_size": 64, "learning_rate": 3e-3}
    path = train(config, tmp_path / "run", progress_bar=False)
    with np.load(tmp_path / "run" / "evaluations.npz") as data:
        steps, success, iterations = data["timesteps"], data["success"], data["mean_iterations"]
    # validations at 256, 512, 768, 1024 steps and at the end (SB3 stops after whole rollouts)
    np.testing.assert_array_equal(steps, [256, 512, 768, 1024, 1152])
    assert len(set(zip(success, iterations, strict=True))) > 1
    best = max(range(len(steps)), key=lambda i: (success[i], -iterations[i]))
    model, saved = load_model(path)
    row = evaluate_selector("planar3", model, 40, 5 + 10_000, {}, (), beam=0)[0]
    assert (row.success, row.mean_iterations) == (success[best], iterations[best])
    kept = json.loads((tmp_path / "run" / "config.json").read_text())["validation"]
    assert kept["kept_timesteps"] == steps[best] and kept["first_seed"] == 10_005
    assert saved["validation"] == kept


def test_learning_rate_per_robot_and_the_command_repeats_the_run() -> None:
    """PPO's learning rate is the robot's own where its SelectDefaults has one (the PUMA), else
    PPO_KWARGS'; a given one wins; the command written to config.json, parsed again by the CLI,
    makes a run with the same algorithm settings (so a shipped model's command repeats its
    rate)."""
    from jacobian_ik.envs import SELECT_DEFAULTS
    from jacobian_ik.train.algos import PPO_KWARGS, algo_kwargs
    from jacobian_ik.train.cli import build_parser

    own = SELECT_DEFAULTS["puma"].learning_rate
    assert own is not None and own != PPO_KWARGS["learning_rate"]
    assert SELECT_DEFAULTS["scara"].learning_rate is None
    assert algo_kwargs(TrainConfig(robot="puma"))["learning_rate"] == own == 3e-4
    assert algo_kwargs(TrainConfig(robot="scara"))["learning_rate"] == PPO_KWARGS["learning_rate"]
    given = TrainConfig(robot="scara", algo_kwargs={"learning_rate": 5e-4})
    assert algo_kwargs(given)["learning_rate"] == 5e-4
    for config in (
        TrainConfig(robot="scara", timesteps=600_000),
        TrainConfig(robot="puma", seed=3, algo_kwargs={"learning_rate": 2.5e-4}),
        TrainConfig(robot="planar3", algo="dqn", eval_episodes=50),
    ):
        line = config.command_line("runs/x")
        again = TrainConfig.from_args(build_parser().parse_args(line.split()[1:]))
        assert algo_kwargs(again) == algo_kwargs(config), line
        assert (again.robot, again.seed, again.timesteps, again.eval_episodes) == (
            config.robot,
            config.seed,
            config.timesteps,
            config.eval_episodes,
        )


def test_copy_portable_drops_the_log_path_and_keeps_the_weights(tmp_path) -> None:
    """A model copied for shipping loads with the same weights and no log directory of the
    training machine (SB3 saves ``tensorboard_log`` as an absolute path)."""
    import shutil
    import zipfile

    from jacobian_ik.train.runs import copy_portable

    _train(tmp_path, "run", seed=1)
    src, dst = tmp_path / "run" / "model.zip", tmp_path / "shipped.zip"
    copy_portable(src, dst)
    shutil.copy(src.with_name("config.json"), dst.with_name("config.json"))  # load_model needs it
    with zipfile.ZipFile(src) as z:
        assert str(tmp_path) in z.read("data").decode()  # the copy has something to remove
    with zipfile.ZipFile(dst) as z:
        assert str(tmp_path) not in z.read("data").decode()
    (_, a_params), (_, b_params) = (_actions_and_params(load_model(p)[0]) for p in (src, dst))
    np.testing.assert_array_equal(a_params, b_params)
    assert load_model(dst)[0].tensorboard_log is None


def test_shipped_models_name_no_path_of_the_training_machine() -> None:
    """Every shipped model (selectors and reach agents) runs anywhere: its command's output is
    written as ``DIR/...``, no string in its config.json is an absolute path, and its model.zip
    saves no log directory."""
    import json
    import zipfile
    from pathlib import Path

    root = Path(__file__).resolve().parents[1] / "train" / "agents"
    shipped = sorted(p for p in root.iterdir() if (p / "model.zip").is_file())
    assert len(shipped) >= 8

    def strings(value):
        if isinstance(value, str):
            yield value
        elif isinstance(value, dict):
            for v in value.values():
                yield from strings(v)
        elif isinstance(value, list):
            for v in value:
                yield from strings(v)

    for folder in shipped:
        config = json.loads((folder / "config.json").read_text())
        assert " --out DIR/" in config["command"], folder.name
        assert not [s for s in strings(config) if s.startswith("/")], folder.name
        with zipfile.ZipFile(folder / "model.zip") as z:
            assert json.loads(z.read("data"))["tensorboard_log"] is None, folder.name
