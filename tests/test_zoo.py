"""rl-zoo3's hyperparameter files for the reach ids (``train/zoo/*.yml``): they hold
``train-reach``'s settings, and rl-zoo3 trains and evaluates with them."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import yaml

from jacobian_ik.envs import DEFAULTS, ENV_IDS
from jacobian_ik.train.configs import episode_steps
from jacobian_ik.train.reach_training import N_ENVS, OFF_POLICY_KWARGS

ZOO = Path(__file__).resolve().parents[1] / "train" / "zoo"


@pytest.mark.parametrize("algo", ["sac", "tqc"])
def test_the_zoo_files_hold_train_reachs_settings_for_every_reach_id(algo: str):
    """Every reach id has an entry whose settings are train-reach's (a second place that a
    change of one must follow)."""
    doc = yaml.safe_load((ZOO / f"{algo}.yml").read_text())
    for robot, env_id in ENV_IDS.items():
        entry = doc[env_id]
        assert entry["n_envs"] == N_ENVS[algo]
        for key in ("learning_starts", "learning_rate", "gamma", "batch_size"):
            assert entry[key] == OFF_POLICY_KWARGS[key], (env_id, key)
        net = OFF_POLICY_KWARGS["policy_kwargs"]["net_arch"]
        assert entry["policy_kwargs"] == f"dict(net_arch={net})"
        assert f"'gamma': {OFF_POLICY_KWARGS['gamma']}" in entry["normalize"]
        assert entry["env_kwargs"] == {
            "control": "task",
            "controller": "levenberg",
            "tolerance": "rl",
            "max_episode_steps": episode_steps(robot, None),
        }
        assert DEFAULTS[robot].rl_episode_steps == entry["env_kwargs"]["max_episode_steps"]


@pytest.mark.slow
def test_rl_zoo3_trains_and_evaluates_with_the_file(tmp_path):
    """The README's command with a tiny budget: rl-zoo3 trains SAC on Reach-Puma-v0 in task
    mode and its evaluations (on the same settings) run."""
    command = [
        sys.executable, "-m", "rl_zoo3.train", "--algo", "sac",
        "--env", "jacobian_ik/Reach-Puma-v0", "--gym-packages", "jacobian_ik.envs",
        "--conf-file", str(ZOO / "sac.yml"),
        "--eval-env-kwargs", "control:'task'", "tolerance:'rl'", "max_episode_steps:50",
        "-n", "1200", "--eval-freq", "300", "--eval-episodes", "2", "-f", str(tmp_path),
        "--seed", "3",
    ]  # fmt: skip
    done = subprocess.run(command, capture_output=True, text=True, timeout=600, cwd=tmp_path)
    assert done.returncode == 0, done.stderr[-2000:]
    runs = list((tmp_path / "sac").glob("jacobian_ik-Reach-Puma-v0_*"))
    assert len(runs) == 1 and (runs[0] / "jacobian_ik-Reach-Puma-v0.zip").is_file()
    with np.load(runs[0] / "evaluations.npz") as data:
        assert data["timesteps"].size >= 1  # the evaluations ran on the task-mode env
    assert "env_kwargs={'control': 'task'" in done.stdout
