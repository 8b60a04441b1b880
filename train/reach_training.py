"""Training an agent on the reach envs (``jacobian-ik train-reach``): RL users' baselines.

Stable-Baselines3's SAC (default), TD3 and PPO, and sb3-contrib's TQC, on
``jacobian_ik/Reach-<Robot>-v0`` with the options an RL user wants: task-space control (the
action a task displacement, mapped to joints by a Jacobian method; see
:class:`jacobian_ik.envs.ReachEnv`), the RL tolerance preset, 50-step episodes (as Fetch and
panda-gym), and optionally HER (goal-conditioned observations, SB3's ``HerReplayBuffer``, sparse
reward). SB3's own pieces do the rest: ``Monitor``, ``EvalCallback`` (validation on separately
seeded goals, keeps the best model), TensorBoard logging and the progress bar. ``torch`` runs
single-threaded, as for the selector (:mod:`jacobian_ik.train.training`).

The output directory holds ``model.zip`` (the checkpoint with the best validation return,
as SB3's ``EvalCallback`` keeps it),
``final_model.zip``, ``config.json`` (the env settings and everything needed to repeat the run;
``jacobian-ik evaluate --model`` reads it), ``evaluations.npz`` (SB3's validation record: steps,
returns, successes) and ``tb/``.
"""

from __future__ import annotations

import copy
import json
import shutil
import time
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

from ..envs import ENV_IDS
from ..models import InvalidInputError
from ..models.checks import check_int
from .training import _tensorboard_dir, _versions, algo_class

__all__ = [
    "REACH_ALGOS",
    "ReachTrainConfig",
    "load_reach_agent",
    "reach_env_kwargs",
    "shipped_reach_agent",
    "train_reach",
]

#: The algorithms of ``train-reach`` (TQC from sb3-contrib).
REACH_ALGOS = ("sac", "td3", "tqc", "ppo")

#: Off-policy settings of the shipped runs (SB3 defaults except where noted).
OFF_POLICY_KWARGS: dict[str, Any] = {
    "learning_starts": 1_000,  # SB3: 100; a few episodes of random actions first
    "policy_kwargs": {"net_arch": [256, 256]},  # SB3's SAC/TQC default (TD3's is [400, 300])
}

#: PPO settings (8 envs x 256 steps per update).
PPO_KWARGS: dict[str, Any] = {"n_steps": 256, "batch_size": 256, "policy_kwargs": {}}


@dataclass
class ReachTrainConfig:
    """A ``train-reach`` run (written to ``config.json``).

    Attributes:
        robot: A reach robot of :data:`jacobian_ik.envs.ENV_IDS`.
        algo: One of :data:`REACH_ALGOS`.
        her: Goal-conditioned observations with HER (off-policy algorithms only).
        control: ``"task"`` (default) or ``"joint"``.
        controller: The Jacobian method of task control.
        tolerance: ``"rl"`` (default), ``"ik"`` or a number.
        max_episode_steps: Episode length (TimeLimit).
        reward_type: ``"dense"`` (default without HER) or ``"sparse"`` (the default with HER).
        timesteps: Environment steps of training.
        seed: Seed of the agent and of the training goals (validation: ``seed + 10_000``).
        eval_freq: Validate every this many steps.
        eval_episodes: Validation episodes.
    """

    robot: str
    algo: str = "sac"
    her: bool = False
    control: str = "task"
    controller: str = "levenberg"
    tolerance: str | float = "rl"
    max_episode_steps: int = 50
    reward_type: str | None = None
    timesteps: int = 50_000
    seed: int = 0
    eval_freq: int = 5_000
    eval_episodes: int = 50
    algo_kwargs: dict[str, Any] = field(default_factory=dict)
    command: str = ""
    seconds: float = 0.0
    versions: dict[str, str] = field(default_factory=dict)


def reach_env_kwargs(config: ReachTrainConfig | dict[str, Any]) -> dict[str, Any]:
    """The ``gym.make`` options of the run's env (from a config or its ``config.json``)."""
    c = asdict(config) if isinstance(config, ReachTrainConfig) else dict(config)
    reward = c.get("reward_type") or ("sparse" if c.get("her") else "dense")
    return {
        "control": c["control"],
        "controller": c["controller"],
        "tolerance": c["tolerance"],
        "reward_type": reward,
        "goal_conditioned": bool(c.get("her")),
        "max_episode_steps": int(c["max_episode_steps"]),
    }


def _check(config: ReachTrainConfig) -> None:
    """Raise InvalidInputError for a bad robot, algo, HER with PPO or a bad number."""
    if config.robot not in ENV_IDS:
        raise InvalidInputError(f"unknown robot {config.robot!r}; known: {', '.join(ENV_IDS)}")
    if config.algo not in REACH_ALGOS:
        known = ", ".join(REACH_ALGOS)
        raise InvalidInputError(f"unknown algo {config.algo!r}; known: {known}")
    if config.her and config.algo == "ppo":
        raise InvalidInputError("--her needs an off-policy algorithm (sac, td3, tqc), not ppo")
    for name in ("timesteps", "eval_freq", "eval_episodes", "max_episode_steps"):
        check_int(name, getattr(config, name), 1)
    check_int("seed", config.seed, 0, 2**32 - 1 - 10_000 - 8)


def _algo(config: ReachTrainConfig) -> tuple[Any, dict[str, Any]]:
    """The algorithm class and its keyword arguments (HER's replay buffer where asked)."""
    cls = algo_class(config.algo)
    if config.algo == "ppo":  # (copies: SB3 writes into policy_kwargs)
        return cls, copy.deepcopy({**PPO_KWARGS, **config.algo_kwargs})
    kwargs = copy.deepcopy({**OFF_POLICY_KWARGS, **config.algo_kwargs})
    if config.her:
        from stable_baselines3 import HerReplayBuffer

        kwargs["replay_buffer_class"] = HerReplayBuffer
        kwargs["replay_buffer_kwargs"] = {"n_sampled_goal": 4, "goal_selection_strategy": "future"}
    return cls, kwargs


def _envs(config: ReachTrainConfig) -> tuple[Any, Any]:
    """The training env (8 for PPO) and the validation env (seeded ``seed + 10_000``)."""
    from stable_baselines3.common.env_util import make_vec_env

    env_id, kwargs = ENV_IDS[config.robot], reach_env_kwargs(config)
    n_envs = 8 if config.algo == "ppo" else 1
    env = make_vec_env(env_id, n_envs=n_envs, seed=config.seed, env_kwargs=kwargs)
    eval_env = make_vec_env(env_id, n_envs=1, seed=config.seed + 10_000, env_kwargs=kwargs)
    return env, eval_env


def train_reach(config: ReachTrainConfig, out: str | Path, progress_bar: bool = True) -> Path:
    """Train an agent on a reach env; returns the path of ``model.zip`` in ``out``.

    Validation goals come from seeds ``seed + 10_000`` on; ``jacobian-ik evaluate`` draws its
    held-out goals from its own ``--seed`` (default 0 there, so pass a seed you did not train or
    validate on).
    """
    import torch
    from stable_baselines3.common.callbacks import EvalCallback

    _check(config)
    torch.set_num_threads(1)
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    env, eval_env = _envs(config)
    cls, algo_kwargs = _algo(config)
    config.algo_kwargs = copy.deepcopy(
        {k: v for k, v in algo_kwargs.items() if not k.startswith("replay_")}
    )
    policy = "MultiInputPolicy" if config.her else "MlpPolicy"
    model = cls(
        policy,
        env,
        seed=config.seed,
        device="cpu",
        verbose=0,
        tensorboard_log=_tensorboard_dir(out),
        **algo_kwargs,
    )
    n_envs = env.num_envs
    callback = EvalCallback(
        eval_env,
        n_eval_episodes=config.eval_episodes,
        eval_freq=max(config.eval_freq // n_envs, 1),
        best_model_save_path=str(out),
        log_path=str(out),
        deterministic=True,
        verbose=0,
    )
    start = time.perf_counter()
    model.learn(config.timesteps, callback=callback, progress_bar=progress_bar)
    config.seconds = round(time.perf_counter() - start, 1)
    config.versions = _versions()
    model.save(str(out / "final_model.zip"))
    best = out / "best_model.zip"
    if best.is_file():
        shutil.move(str(best), str(out / "model.zip"))
    else:  # shorter than one validation period
        shutil.copy(str(out / "final_model.zip"), str(out / "model.zip"))
    (out / "config.json").write_text(json.dumps(asdict(config), indent=2, default=str) + "\n")
    env.close()
    eval_env.close()
    return out / "model.zip"


def shipped_reach_agent(robot: str) -> Path:
    """Path of the reach agent shipped for ``robot`` (``train/models/reach-<robot>/model.zip``)."""
    from importlib import resources

    root = resources.files("jacobian_ik.train")
    path = Path(str(root.joinpath("models").joinpath(f"reach-{robot}").joinpath("model.zip")))
    if not path.is_file():
        raise InvalidInputError(
            f"no shipped reach agent for {robot!r} yet (looked at {path}); train one with "
            "`jacobian-ik train-reach` and pass --model DIR/model.zip"
        )
    return path


def load_reach_agent(path: str | Path) -> tuple[Any, dict[str, Any]]:
    """A ``train-reach`` model and its ``config.json`` (next to it; needed: it holds the env),
    loaded by :func:`jacobian_ik.train.selector.load_model`."""
    from .selector import load_model

    path = Path(path)
    config_file = path.parent / "config.json"
    if not config_file.is_file():
        raise InvalidInputError(
            f"--model {path}: no config.json beside it (written by `jacobian-ik train-reach`)"
        )
    config = json.loads(config_file.read_text())
    if config.get("algo") not in REACH_ALGOS or "control" not in config:
        raise InvalidInputError(f"--model {path}: config.json is not a train-reach config")
    return load_model(path)
