"""A run directory (``train/runs.py``) and the configs' command lines (``train/configs.py``)."""

from __future__ import annotations

import json
import zipfile
from dataclasses import asdict
from pathlib import Path

import pytest

from jacobian_ik.train.cli import build_parser
from jacobian_ik.train.configs import ReachTrainConfig, TrainConfig
from jacobian_ik.train.runs import RunDir, copy_portable, package_version


class _FakeModel:
    """Anything with SB3's ``save(path)``: writes a zip with a ``data`` member."""

    def __init__(self, text: str) -> None:
        self.text = text

    def save(self, path: str) -> None:
        with zipfile.ZipFile(path, "w") as z:
            z.writestr("data", self.text)


def test_a_run_directory_round_trips_its_config_and_models(tmp_path: Path) -> None:
    """A run is finished only with config.json and model.zip (and the files asked for); the
    config reads back as written; the best snapshot becomes model.zip, else the final one."""
    run = RunDir(tmp_path / "a" / "b").prepare()
    assert run.path.is_dir() and run.finished() is None and run.read_config() is None
    config = TrainConfig(robot="planar3", seed=4, env_kwargs={"step": 0.02})
    run.write_config(config)
    assert run.finished() is None  # no model yet
    (run.path / "best_model.zip").write_bytes(b"best")
    assert run.save_models(_FakeModel('{"x": 1}')) is True
    assert run.model_path.read_bytes() == b"best" and not (run.path / "best_model.zip").exists()
    assert run.finished() == asdict(config) == json.loads(run.config_path.read_text())
    assert run.finished("test.json") is None
    (run.path / "test.json").write_text("{}")
    assert run.finished("test.json") == asdict(config)
    beside: list[tuple[Path, Path]] = []
    assert run.save_models(_FakeModel('{"y": 2}'), lambda f, k: beside.append((f, k))) is False
    assert run.model_path.read_bytes() == run.final_path.read_bytes()
    assert beside == [(run.final_path, run.model_path)]


def test_copy_portable_drops_only_the_log_path(tmp_path: Path) -> None:
    """The portable copy names no log directory; every other member is byte for byte."""
    src = tmp_path / "model.zip"
    with zipfile.ZipFile(src, "w") as z:
        z.writestr("data", '{"tensorboard_log": "/home/me/tb", "n": 3}')
        z.writestr("policy.pth", b"\x00\x01weights")
    copy_portable(src, tmp_path / "copy.zip")
    with zipfile.ZipFile(tmp_path / "copy.zip") as z:
        assert json.loads(z.read("data")) == {"tensorboard_log": None, "n": 3}
        assert z.read("policy.pth") == b"\x00\x01weights"


def test_the_version_is_the_installed_metadata(capsys) -> None:
    """``--version`` and a run's recorded versions say :func:`package_version`, the
    distribution's metadata."""
    from importlib.metadata import version

    pytest.importorskip("stable_baselines3")
    from jacobian_ik.train.runs import versions

    assert package_version() == version("jacobian-ik") == versions()["jacobian_ik"]
    from jacobian_ik.train.cli import main

    assert main(["--version"]) == 0
    assert capsys.readouterr().out.strip() == f"jacobian-ik {version('jacobian-ik')}"


def _again(config, command: str):
    args = build_parser().parse_args(config.command_line("runs/x").split()[1:])
    assert args.command == command and args.out == "runs/x"
    return type(config).from_args(args)


@pytest.mark.parametrize(
    "config",
    [
        TrainConfig(robot="planar3"),
        TrainConfig(robot="scara", algo="dqn", timesteps=1234, seed=7, n_envs=3, eval_freq=99,
                    eval_episodes=12, vec_env="dummy"),
        TrainConfig(robot="puma", algo_kwargs={"learning_rate": 2.5e-4},
                    env_kwargs={"cost": "flops", "methods": ["transpose", "mlm"], "step": 0.03}),
    ],
)  # fmt: skip
def test_a_train_config_round_trips_through_its_command_line(config: TrainConfig) -> None:
    """Its command line, parsed by ``jacobian-ik train``, makes the same config."""
    again = _again(config, "train")
    if config.algo == "ppo" and not config.algo_kwargs:  # the resolved rate is spelled out
        from jacobian_ik.train.algos import algo_kwargs

        config.algo_kwargs = {"learning_rate": algo_kwargs(config)["learning_rate"]}
    assert again == config


@pytest.mark.parametrize(
    "config",
    [
        ReachTrainConfig(robot="planar3"),
        ReachTrainConfig(robot="planar4", algo="tqc", control="joint", controller="mlm",
                         tolerance=0.01, reward_type="sparse", max_episode_steps=77,
                         timesteps=900, seed=2, eval_freq=300, eval_episodes=7),
        ReachTrainConfig(robot="puma", algo="ppo", her=False, tolerance="ik"),
    ],
)  # fmt: skip
def test_a_reach_config_round_trips_through_its_command_line(config: ReachTrainConfig) -> None:
    """Its command line, parsed by ``jacobian-ik train-reach``, makes the same run (HER and the
    episode length spelled out as resolved)."""
    from jacobian_ik.train.configs import episode_steps, uses_her

    again = _again(config, "train-reach")
    config.her = uses_her(config)
    config.max_episode_steps = episode_steps(config.robot, config.max_episode_steps)
    assert again == config
