"""Training an agent on the reach envs (``jacobian-ik train-reach``): RL users' baselines.

Stable-Baselines3's SAC (default), TD3 and PPO, and sb3-contrib's TQC, on
``jacobian_ik/Reach-<Robot>-v0`` with the options an RL user wants: task-space control (the
action a task displacement, mapped to joints by a Jacobian method; see
:class:`jacobian_ik.envs.ReachEnv`), the RL tolerance preset, the robot's RL episode length
(``ReachDefaults.rl_episode_steps``), and optionally HER (goal-conditioned observations, SB3's
``HerReplayBuffer``, sparse reward). Observations (and the dense reward) are normalised by SB3's
``VecNormalize``, as rl-zoo3 does for the Fetch and Panda reach tasks. SB3's own pieces do the
rest: ``Monitor``, ``EvalCallback`` (validation on separately seeded goals, keeps the best
model), TensorBoard logging and the progress bar. ``torch`` runs single-threaded, as for the
selector (:mod:`jacobian_ik.train.training`).

The output directory holds ``model.zip`` (the checkpoint with the best validation return,
as SB3's ``EvalCallback`` keeps it) and ``vecnormalize.pkl`` (the normalisation statistics of
that moment), ``final_model.zip`` and ``final_vecnormalize.pkl``, ``config.json`` (the env
settings and everything needed to repeat the run; ``jacobian-ik evaluate --model`` reads it),
``evaluations.npz`` (SB3's validation record: steps, returns, successes) and ``tb/``.
:func:`load_reach_agent` returns a :class:`ReachAgent` that takes raw observations.
"""

from __future__ import annotations

import copy
import json
import shutil
import time
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from ..envs import DEFAULTS, ENV_IDS
from ..models import InvalidInputError
from ..models.checks import check_int
from .training import _tensorboard_dir, _versions, algo_class

__all__ = [
    "JOINT_OFF_POLICY_KWARGS",
    "N_ENVS",
    "REACH_ALGOS",
    "ReachAgent",
    "ReachTrainConfig",
    "default_reward",
    "episode_steps",
    "load_reach_agent",
    "normalizer_path",
    "reach_env_kwargs",
    "resolved_kwargs",
    "shipped_reach_agent",
    "train_reach",
    "uses_her",
]

#: The algorithms of ``train-reach`` (TQC from sb3-contrib).
REACH_ALGOS = ("sac", "td3", "tqc", "ppo")

#: Off-policy settings (SAC, TD3, TQC), chosen on validation goals of training seed 0 (README,
#: "Reach baselines"): rl-zoo3's FetchReach settings (learning rate 1e-3, batch 256, a 64 x 64
#: network) except gamma 0.8 (FetchReach: 0.95): with the dense distance reward the greedy step
#: is nearly optimal, and a short horizon learns it several times faster (SCARA, 40 k steps:
#: 100 % validation success at 0.8, 10 % at 0.98). Four envs per gradient step so that a 50 k-step
#: run takes about two minutes here.
OFF_POLICY_KWARGS: dict[str, Any] = {
    "learning_starts": 1_000,  # SB3: 100; a few episodes of random actions first
    "learning_rate": 1e-3,
    "gamma": 0.8,
    "batch_size": 256,
    "policy_kwargs": {"net_arch": [64, 64]},
}

#: What joint control (``control="joint"``) changes in :data:`OFF_POLICY_KWARGS`, chosen on
#: validation goals of training seed 0 at the RL tolerance, 100 k steps (docs, "Reach
#: baselines"): a 256 x 256 x 256 network. The policy has to learn the inverse kinematics itself
#: (the joint step that moves the end effector towards the goal, a function of q): with the
#: 64 x 64 network of task control the planar4 reached 26 % and the PUMA 86 % validation success,
#: with 256 x 256 80 % and 98 %, with 256 x 256 x 256 and the log reward (:func:`default_reward`)
#: the planar4 96 %.
JOINT_OFF_POLICY_KWARGS: dict[str, Any] = {"policy_kwargs": {"net_arch": [256, 256, 256]}}

#: Training envs per algorithm (one gradient step per vector step for the off-policy ones).
N_ENVS = {"sac": 4, "td3": 4, "tqc": 4, "ppo": 8}

#: PPO settings (8 envs x 256 steps per update).
PPO_KWARGS: dict[str, Any] = {"n_steps": 256, "batch_size": 256, "policy_kwargs": {}}


@dataclass
class ReachTrainConfig:
    """A ``train-reach`` run (written to ``config.json``).

    Attributes:
        robot: A reach robot of :data:`jacobian_ik.envs.ENV_IDS`.
        algo: One of :data:`REACH_ALGOS`.
        her: Goal-conditioned observations with HER (off-policy algorithms only); None:
            :func:`uses_her` (on for joint control with an off-policy algorithm, else off).
        control: ``"task"`` (default) or ``"joint"``.
        controller: The Jacobian method of task control.
        tolerance: ``"rl"`` (default), ``"ik"`` or a number.
        max_episode_steps: Episode length (TimeLimit); None: the robot's
            ``rl_episode_steps`` (:func:`episode_steps`).
        reward_type: ``"dense"``, ``"sparse"`` or ``"log"``; None: :func:`default_reward` (log
            for joint control, else sparse with HER and dense without).
        timesteps: Environment steps of training.
        seed: Seed of the agent and of the training goals (validation: ``seed + 10_000``).
        eval_freq: Validate every this many steps.
        eval_episodes: Validation episodes.
        normalize: Normalise observations (and the dense reward) with SB3's ``VecNormalize``,
            as rl-zoo3 does for the Fetch and Panda reach tasks; its statistics are saved as
            ``vecnormalize.pkl`` beside ``model.zip`` (``final_vecnormalize.pkl`` beside
            ``final_model.zip``) and :func:`load_reach_agent` applies them.
        n_envs: Training envs (None: :data:`N_ENVS` of the algorithm).
    """

    robot: str
    algo: str = "sac"
    her: bool | None = None
    control: str = "task"
    controller: str = "levenberg"
    tolerance: str | float = "rl"
    max_episode_steps: int | None = None
    reward_type: str | None = None
    timesteps: int = 50_000
    seed: int = 0
    eval_freq: int = 5_000
    eval_episodes: int = 50
    normalize: bool = True
    n_envs: int | None = None
    algo_kwargs: dict[str, Any] = field(default_factory=dict)
    command: str = ""
    seconds: float = 0.0
    versions: dict[str, str] = field(default_factory=dict)


def episode_steps(robot: str, value: int | None) -> int:
    """``value``, or the robot's RL episode length (``DEFAULTS[robot].rl_episode_steps``;
    50 where it has none)."""
    if value is not None:
        return int(value)
    preset = DEFAULTS[robot].rl_episode_steps if robot in DEFAULTS else None
    return 50 if preset is None else int(preset)


def uses_her(config: ReachTrainConfig | dict[str, Any]) -> bool:
    """Whether a run (a config or its ``config.json``) trains with HER: its ``her`` where set,
    else on for joint control with an off-policy algorithm (sac, td3, tqc) and off otherwise.

    Chosen on validation goals (planar4, joint control, RL tolerance, SAC, log reward,
    256 x 256 x 256): HER's relabelled goals learn the joint policy faster, a mean validation
    success over the first 50 k steps of 40 % against 25 % (seed 0) and 40 % against 23 %
    (seed 1); by 100 k steps the two are close (87.5 % each on 200 further goals).
    Task control learns its straight line without it (>= 95 % in 50 k steps), so keeps the
    flat observation.
    """
    c = vars(config) if isinstance(config, ReachTrainConfig) else config  # (no copy)
    if c.get("her") is not None:
        return bool(c["her"])
    return c.get("control") == "joint" and c.get("algo", "sac") != "ppo"


def default_reward(control: str, her: bool) -> str:
    """The reward of a run that names none: ``"log"`` for joint control, else ``"sparse"``
    with HER and ``"dense"`` without.

    Chosen on validation goals of training seed 0 (planar4, joint control, RL tolerance, 100 k
    steps, SAC): with the same 256 x 256 x 256 network the log reward (every halving of the
    distance worth the same) reached 96 % at best and 92 % at the end, the dense one 88 % and
    86 %; the joint policy's
    failures were episodes hovering at one to two tolerances from the goal, which the dense
    reward hardly distinguishes from success. Joint control keeps the log reward with HER
    (:func:`uses_her`; the sparse one gave 28 % with task control's small network). Task control
    keeps the dense reward its settings were chosen with.
    """
    if control == "joint":
        return "log"
    return "sparse" if her else "dense"


def reach_env_kwargs(config: ReachTrainConfig | dict[str, Any]) -> dict[str, Any]:
    """The ``gym.make`` options of the run's env (from a config or its ``config.json``)."""
    c = asdict(config) if isinstance(config, ReachTrainConfig) else dict(config)
    her = uses_her(c)
    reward = c.get("reward_type") or default_reward(c["control"], her)
    return {
        "control": c["control"],
        "controller": c["controller"],
        "tolerance": c["tolerance"],
        "reward_type": reward,
        "goal_conditioned": her,
        "max_episode_steps": episode_steps(c["robot"], c.get("max_episode_steps")),
    }


def _check(config: ReachTrainConfig) -> None:
    """Raise InvalidInputError for a bad robot, algo, HER with PPO or a bad number."""
    if config.robot not in ENV_IDS:
        raise InvalidInputError(f"unknown robot {config.robot!r}; known: {', '.join(ENV_IDS)}")
    if config.algo not in REACH_ALGOS:
        known = ", ".join(REACH_ALGOS)
        raise InvalidInputError(f"unknown algo {config.algo!r}; known: {known}")
    if config.her is not None and not isinstance(config.her, bool):
        raise InvalidInputError(f"her must be True, False or None (default), not {config.her!r}")
    if config.her and config.algo == "ppo":
        raise InvalidInputError("--her needs an off-policy algorithm (sac, td3, tqc), not ppo")
    for name in ("timesteps", "eval_freq", "eval_episodes"):
        check_int(name, getattr(config, name), 1)
    if config.max_episode_steps is not None:
        check_int("max_episode_steps", config.max_episode_steps, 1)
    check_int("seed", config.seed, 0, 2**32 - 1 - 10_000 - 64)
    if config.n_envs is not None:
        check_int("n_envs", config.n_envs, 1, 64)


def _algo(config: ReachTrainConfig) -> tuple[Any, dict[str, Any]]:
    """The algorithm class and its keyword arguments (HER's replay buffer where asked)."""
    cls = algo_class(config.algo)
    if config.algo == "ppo":  # (copies: SB3 writes into policy_kwargs)
        return cls, copy.deepcopy({**PPO_KWARGS, **config.algo_kwargs})
    joint = JOINT_OFF_POLICY_KWARGS if config.control == "joint" else {}
    kwargs = copy.deepcopy({**OFF_POLICY_KWARGS, **joint, **config.algo_kwargs})
    if uses_her(config):
        from stable_baselines3 import HerReplayBuffer

        kwargs["replay_buffer_class"] = HerReplayBuffer
        kwargs["replay_buffer_kwargs"] = {"n_sampled_goal": 4, "goal_selection_strategy": "future"}
    return cls, kwargs


def _recorded(algo_kwargs: dict[str, Any]) -> dict[str, Any]:
    """The algorithm keywords as ``config.json`` records them (a copy, without HER's replay
    buffer class and options)."""
    return copy.deepcopy({k: v for k, v in algo_kwargs.items() if not k.startswith("replay_")})


def resolved_kwargs(config: ReachTrainConfig) -> dict[str, Any]:
    """The algorithm keywords a run of ``config`` trains with (defaults, joint control's, the
    run's own), as its ``config.json`` records them."""
    return _recorded(_algo(config)[1])


def _envs(config: ReachTrainConfig, gamma: float) -> tuple[Any, Any]:
    """The training envs (:data:`N_ENVS`) and the validation env (seeded ``seed + 10_000``),
    both behind ``VecNormalize`` when ``config.normalize`` (validation: frozen statistics,
    synchronised from training by ``EvalCallback``, raw rewards)."""
    from stable_baselines3.common.env_util import make_vec_env
    from stable_baselines3.common.vec_env import VecNormalize

    env_id, kwargs = ENV_IDS[config.robot], reach_env_kwargs(config)
    n_envs = config.n_envs or N_ENVS[config.algo]
    env = make_vec_env(env_id, n_envs=n_envs, seed=config.seed, env_kwargs=kwargs)
    eval_env = make_vec_env(env_id, n_envs=1, seed=config.seed + 10_000, env_kwargs=kwargs)
    if config.normalize:  # HER's rewards stay as they are (relabelled rewards are raw)
        env = VecNormalize(env, norm_reward=not uses_her(config), gamma=gamma)
        eval_env = VecNormalize(eval_env, training=False, norm_reward=False)
    return env, eval_env


def normalizer_path(model_path: str | Path) -> Path:
    """Where the ``VecNormalize`` statistics of a saved model are: ``model.zip`` ->
    ``vecnormalize.pkl``, ``final_model.zip`` -> ``final_vecnormalize.pkl``, beside it."""
    path = Path(model_path)
    return path.with_name(path.stem.replace("model", "vecnormalize") + ".pkl")


def _save_normalizer_callback(path: Path) -> Any:
    """A callback saving the training envs' ``VecNormalize`` (for ``callback_on_new_best``)."""
    from stable_baselines3.common.callbacks import BaseCallback

    class SaveNormalizer(BaseCallback):
        def _on_step(self) -> bool:
            vec = self.model.get_vec_normalize_env()
            if vec is not None:
                vec.save(str(path))
            return True

    return SaveNormalizer()


def train_reach(config: ReachTrainConfig, out: str | Path, progress_bar: bool = True) -> Path:
    """Train an agent on a reach env; returns the path of ``model.zip`` in ``out``.

    Validation goals come from seeds ``seed + 10_000`` on; ``jacobian-ik evaluate`` draws its
    held-out goals from its own ``--seed`` (default 0 there, so pass a seed you did not train or
    validate on).
    """
    import torch
    from stable_baselines3.common.callbacks import EvalCallback

    _check(config)
    config.max_episode_steps = episode_steps(config.robot, config.max_episode_steps)
    config.her = uses_her(config)  # recorded as trained, as the reward below
    # recorded as trained (config.json then names the reward even if the defaults change)
    config.reward_type = reach_env_kwargs(config)["reward_type"]
    torch.set_num_threads(1)
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    cls, algo_kwargs = _algo(config)
    env, eval_env = _envs(config, float(algo_kwargs.get("gamma", 0.99)))
    config.algo_kwargs = _recorded(algo_kwargs)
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
    on_best = _save_normalizer_callback(out / "vecnormalize.pkl") if config.normalize else None
    callback = EvalCallback(
        eval_env,
        n_eval_episodes=config.eval_episodes,
        eval_freq=max(config.eval_freq // env.num_envs, 1),
        best_model_save_path=str(out),
        log_path=str(out),
        deterministic=True,
        verbose=0,
        callback_on_new_best=on_best,
    )
    start = time.perf_counter()
    model.learn(config.timesteps, callback=callback, progress_bar=progress_bar)
    config.seconds = round(time.perf_counter() - start, 1)
    config.versions = _versions()
    _save(model, out, config.normalize)
    (out / "config.json").write_text(json.dumps(asdict(config), indent=2, default=str) + "\n")
    env.close()
    eval_env.close()
    return out / "model.zip"


def _save(model: Any, out: Path, normalize: bool) -> None:
    """``final_model.zip`` (and its normalizer); the best model becomes ``model.zip`` (the final
    one when no validation ran)."""
    model.save(str(out / "final_model.zip"))
    if normalize:
        model.get_vec_normalize_env().save(str(normalizer_path(out / "final_model.zip")))
    best = out / "best_model.zip"
    if best.is_file():
        shutil.move(str(best), str(out / "model.zip"))
        return
    shutil.copy(str(out / "final_model.zip"), str(out / "model.zip"))
    if normalize:
        shutil.copy(str(normalizer_path(out / "final_model.zip")), str(out / "vecnormalize.pkl"))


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


class ReachAgent:
    """A ``train-reach`` model with the observation normalizer it was trained with:
    :meth:`predict` takes the env's raw observations (single or batched, flat or Dict).

    Attributes:
        model: The SB3 model.
        normalizer: The saved ``VecNormalize`` (None when trained without normalisation).
    """

    def __init__(self, model: Any, normalizer: Any | None) -> None:
        self.model = model
        self.normalizer = normalizer

    def predict(self, obs: Any, deterministic: bool = True) -> tuple[np.ndarray, Any]:
        """The model's action for the raw observation ``obs`` (SB3's ``predict``)."""
        if self.normalizer is not None:
            obs = self.normalizer.normalize_obs(obs)
        return self.model.predict(obs, deterministic=deterministic)


def load_reach_agent(path: str | Path) -> tuple[ReachAgent, dict[str, Any]]:
    """A ``train-reach`` agent (model and normalizer) and its ``config.json`` (next to it;
    needed: it holds the env), loaded by :func:`jacobian_ik.train.selector.load_model`."""
    import pickle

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
    env = None
    if uses_her(config):  # SB3 rebuilds HER's replay buffer from the env on load
        import gymnasium as gym

        env = gym.make(ENV_IDS[config["robot"]], **reach_env_kwargs(config))
    model, config = load_model(path, env)
    normalizer = None
    if config.get("normalize"):
        stats = normalizer_path(path)
        if not stats.is_file():
            raise InvalidInputError(
                f"--model {path}: trained with normalisation but {stats.name} is missing"
            )
        with stats.open("rb") as f:  # SB3's own format (VecNormalize.save pickles itself)
            normalizer = pickle.load(f)
    return ReachAgent(model, normalizer), config
