"""Training the selector (``jacobian-ik train``): when to use modified LM, when the transpose.

Stable-Baselines3 trains PPO (default) or DQN on ``jacobian_ik/MethodSelect-<Robot>-v1``
(:class:`jacobian_ik.envs.MethodSelectEnv`) with SB3's own pieces: the envs are the native vector
env behind SB3's ``VecEnv`` interface (:mod:`jacobian_ik.train.vec_env`, one compiled call per
step for all envs; ``vec_env="dummy"`` gives SB3's ``make_vec_env`` DummyVecEnv of single envs,
the same episodes), ``VecMonitor``, ``CheckpointCallback``, TensorBoard logging and the progress
bar. Validation is :class:`jacobian_ik.train.validation.SelectionCallback` instead of SB3's
``EvalCallback``: every ``eval_freq`` steps the policy runs on ``eval_episodes`` separately seeded
tasks at once (the batched rollout of ``evaluate-selector``), and the snapshot that solves the most
(then with the fewest mean iterations) is kept.
``torch`` runs single-threaded (with two threads and another process on the other
core, PPO's update became 15-35x slower on this kind of machine).

The output directory holds ``model.zip`` (the snapshot with the best validation success, which
``evaluate-selector`` loads), ``final_model.zip``, ``config.json`` (everything needed to rebuild
the env and repeat the run), ``evaluations.npz``, ``checkpoints/`` and ``tb/``.
"""

from __future__ import annotations

import os
import sys
import time
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

from ..envs import SELECT_DEFAULTS, SELECT_IDS
from ..models import InvalidInputError
from ..models.atomic import atomic_copy, atomic_path, atomic_write_json
from ..models.checks import check_int

__all__ = [
    "ALGOS",
    "VEC_ENVS",
    "TrainConfig",
    "algo_class",
    "algo_kwargs",
    "copy_portable",
    "train",
]

ALGOS = ("ppo", "dqn")

#: How the training envs are vectorised: the native vector env (default) or SB3's DummyVecEnv.
VEC_ENVS = ("native", "dummy")

#: PPO settings used for the shipped models (SB3 defaults except where noted).
PPO_KWARGS: dict[str, Any] = {
    "n_steps": 256,  # x 8 envs = 2048 per update, SB3's default batch of experience
    "batch_size": 256,
    "gamma": 0.995,  # episodes last 10-300 steps; a per-step cost needs a long horizon
    "ent_coef": 0.01,
    # chosen per robot on validation tasks (five seeds per setting, the sweep's 500 common
    # validation tasks from seed 500 000; docs/selector.md): 1e-4 where its median seed solved
    # more than SB3's 3e-4 (planar3 97.0 vs 96.2 %, planar4 61.0 vs 60.6 %, SCARA 97.0 vs
    # 96.4 %); a robot's own is its SelectDefaults.learning_rate (the PUMA's: 3e-4)
    "learning_rate": 1e-4,
    "policy_kwargs": {"net_arch": [64, 64]},
}

DQN_KWARGS: dict[str, Any] = {
    "learning_starts": 2_000,
    "buffer_size": 100_000,
    "exploration_fraction": 0.2,
    "gamma": 0.995,
    "target_update_interval": 2_000,
    "train_freq": 4,
    "policy_kwargs": {"net_arch": [64, 64]},
}


@dataclass
class TrainConfig:
    """A training run (written to ``config.json``)."""

    robot: str
    algo: str = "ppo"
    timesteps: int = 300_000
    seed: int = 0
    n_envs: int = 8
    eval_freq: int = 25_000
    eval_episodes: int = 1000
    vec_env: str = "native"
    env_kwargs: dict[str, Any] = field(default_factory=dict)
    algo_kwargs: dict[str, Any] = field(default_factory=dict)
    command: str = ""
    seconds: float = 0.0
    versions: dict[str, str] = field(default_factory=dict)
    validation: dict[str, Any] = field(default_factory=dict)


def algo_class(algo: str) -> Any:
    """The SB3 (or sb3-contrib, for TQC) class of an algorithm name of ``train`` or
    ``train-reach``; InvalidInputError for another name."""
    import stable_baselines3 as sb3

    if algo == "tqc":
        from sb3_contrib import TQC

        return TQC
    classes = {"ppo": sb3.PPO, "dqn": sb3.DQN, "sac": sb3.SAC, "td3": sb3.TD3}
    if algo not in classes:
        known = ", ".join([*classes, "tqc"])
        raise InvalidInputError(f"unknown algo {algo!r}; known: {known}")
    return classes[algo]


def _versions() -> dict[str, str]:
    import gymnasium
    import numpy
    import stable_baselines3
    import torch

    return {
        "python": sys.version.split()[0],
        "numpy": numpy.__version__,
        "gymnasium": gymnasium.__version__,
        "stable_baselines3": stable_baselines3.__version__,
        "torch": torch.__version__,
    }


def _check(config: TrainConfig) -> None:
    """Raise InvalidInputError for an unknown robot or algo, a budget below one or a bad seed."""
    if config.robot not in SELECT_IDS:
        raise InvalidInputError(f"unknown robot {config.robot!r}; known: {', '.join(SELECT_IDS)}")
    if config.algo not in ALGOS:
        raise InvalidInputError(f"unknown algo {config.algo!r}; known: {', '.join(ALGOS)}")
    if config.vec_env not in VEC_ENVS:
        raise InvalidInputError(f"unknown vec_env {config.vec_env!r}; known: {', '.join(VEC_ENVS)}")
    for name in ("timesteps", "n_envs", "eval_freq", "eval_episodes"):
        check_int(name, getattr(config, name), 1)
    # the validation tasks use seeds from seed + 10 000; NumPy's legacy seed stops at 2**32 - 1
    check_int("seed", config.seed, 0, 2**32 - 1 - 10_000 - max(config.n_envs, config.eval_episodes))


def algo_kwargs(config: TrainConfig) -> dict[str, Any]:
    """The algorithm's settings for ``config``: its defaults (PPO's with the robot's own learning
    rate, ``SelectDefaults.learning_rate``, where it has one) updated by ``config.algo_kwargs``;
    PPO's batch <= one rollout."""
    defaults = dict(PPO_KWARGS if config.algo == "ppo" else DQN_KWARGS)
    select = SELECT_DEFAULTS.get(config.robot)
    if config.algo == "ppo" and select is not None and select.learning_rate is not None:
        defaults["learning_rate"] = select.learning_rate
    algo_kwargs = {**defaults, **config.algo_kwargs}
    if config.algo == "ppo":
        algo_kwargs["batch_size"] = min(
            algo_kwargs["batch_size"], algo_kwargs["n_steps"] * config.n_envs
        )
    return algo_kwargs


def _tensorboard_dir(out: Path) -> str | None:
    """``out/tb`` when tensorboard is installed, else None (no logging)."""
    try:
        import tensorboard  # noqa: F401
    except ImportError:
        return None
    return str(out / "tb")


def _callbacks(config: TrainConfig, out: Path) -> list[Any]:
    """Validation every ``eval_freq`` steps (keeps the best snapshot) and checkpoints."""
    from stable_baselines3.common.callbacks import CheckpointCallback

    from .validation import SelectionCallback

    freq = max(config.eval_freq // config.n_envs, 1)
    validation = SelectionCallback(
        config.robot, config.env_kwargs, config.eval_episodes, config.seed + 10_000, freq, out
    )
    return [
        validation,
        CheckpointCallback(save_freq=max(5 * freq, 1), save_path=str(out / "checkpoints")),
    ]


def copy_portable(src: str | Path, dst: str | Path) -> None:
    """Copy an SB3 ``model.zip`` to ``dst`` without the machine's paths: the saved
    ``tensorboard_log`` (an absolute log directory of the training machine) becomes null; every
    other member, the weights included, is copied byte for byte. For shipping a trained model."""
    import re
    import zipfile

    with atomic_path(dst) as tmp, zipfile.ZipFile(src) as zin:
        with zipfile.ZipFile(tmp, "w", zipfile.ZIP_DEFLATED) as zout:
            for info in zin.infolist():
                data = zin.read(info.filename)
                if info.filename == "data":
                    data = re.sub(rb'"tensorboard_log": "[^"]*"', b'"tensorboard_log": null', data)
                zout.writestr(info, data)


def _save(model: Any, config: TrainConfig, out: Path) -> Path:
    """``final_model.zip``, ``model.zip`` (the best validated one) and ``config.json``; a
    ``distilled.json`` of an earlier run in ``out`` is removed (it was distilled from the model
    this run replaces)."""
    from .distill import FILE_NAME

    (out / FILE_NAME).unlink(missing_ok=True)
    with atomic_path(out / "final_model.zip") as tmp:
        model.save(str(tmp))
    best = out / "best_model.zip"
    if best.is_file():
        os.replace(best, out / "model.zip")  # a rename: atomic
    else:  # the run was shorter than one evaluation period
        atomic_copy(out / "final_model.zip", out / "model.zip")
    atomic_write_json(out / "config.json", asdict(config))
    return out / "model.zip"


def train(config: TrainConfig, out: str | Path, progress_bar: bool = True) -> Path:
    """Train a selector; returns the path of ``model.zip`` in ``out``.

    The validation tasks are ``reset(seed=seed + 10_000 + i)``; the held-out tasks of
    ``evaluate-selector`` start at seed 1 000 000, so validation and test never share tasks.
    """
    import torch
    from stable_baselines3.common.env_util import make_vec_env

    from .vec_env import make_vec

    _check(config)
    torch.set_num_threads(1)
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    env_id = SELECT_IDS[config.robot]
    kwargs = dict(config.env_kwargs)
    maker = make_vec if config.vec_env == "native" else make_vec_env
    env = maker(env_id, n_envs=config.n_envs, seed=config.seed, env_kwargs=kwargs)
    config.algo_kwargs = algo_kwargs(config)
    cls = algo_class(config.algo)
    model = cls(
        "MlpPolicy",
        env,
        seed=config.seed,
        device="cpu",
        verbose=0,
        tensorboard_log=_tensorboard_dir(out),
        **config.algo_kwargs,
    )
    callbacks = _callbacks(config, out)
    start = time.perf_counter()
    model.learn(config.timesteps, callback=callbacks, progress_bar=progress_bar)
    config.seconds = round(time.perf_counter() - start, 1)
    config.validation = callbacks[0].kept()
    config.versions = _versions()
    path = _save(model, config, out)
    env.close()
    return path
