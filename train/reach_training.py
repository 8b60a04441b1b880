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
as SB3's ``EvalCallback`` keeps it) and ``vecnormalize.json`` (the normalisation statistics of
that moment, JSON: :func:`save_normalizer`; no pickle), ``final_model.zip`` and
``final_vecnormalize.json``, ``config.json`` (the env
settings and everything needed to repeat the run; ``jacobian-ik evaluate --model`` reads it),
``evaluations.npz`` (SB3's validation record: steps, returns, successes) and ``tb/``.
:func:`load_reach_agent` returns a :class:`ReachAgent` that takes raw observations.
"""

from __future__ import annotations

import copy
import json
from pathlib import Path
from typing import Any

import numpy as np

from ..envs import ENV_IDS
from ..models import InvalidInputError
from ..models.atomic import atomic_copy, atomic_write_text
from ..models.checks import check_int
from .algos import algo_class
from .configs import REACH_ALGOS, ReachTrainConfig, episode_steps, reach_env_kwargs, uses_her
from .runs import AGENTS_DIR, RunDir, learn, single_threaded, tensorboard_dir, versions
from .splits import OWN_VALIDATION, check_run_seeds

__all__ = [
    "JOINT_OFF_POLICY_KWARGS",
    "NORMALIZER_FILE",
    "N_ENVS",
    "ReachAgent",
    "convert_normalizer",
    "load_normalizer",
    "load_pickled_normalizer",
    "load_reach_agent",
    "normalizer_from_json",
    "normalizer_json",
    "normalizer_path",
    "reach_env",
    "read_reach_config",
    "resolved_kwargs",
    "save_normalizer",
    "shipped_reach_agent",
    "train_reach",
]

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
    check_int("seed", config.seed, 0)
    if config.n_envs is not None:
        check_int("n_envs", config.n_envs, 1, 64)
    # one validation env, seeded once at seed + OWN_VALIDATION.start
    check_run_seeds(config.seed, config.n_envs or max(N_ENVS.values()), 1)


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
    """The training envs (:data:`N_ENVS`) and the validation env (seeded ``seed + 10_000``,
    :data:`~jacobian_ik.train.splits.OWN_VALIDATION`),
    both behind ``VecNormalize`` when ``config.normalize`` (validation: frozen statistics,
    synchronised from training by ``EvalCallback``, raw rewards)."""
    from stable_baselines3.common.env_util import make_vec_env
    from stable_baselines3.common.vec_env import VecNormalize

    env_id, kwargs = ENV_IDS[config.robot], reach_env_kwargs(config)
    n_envs = config.n_envs or N_ENVS[config.algo]
    env = make_vec_env(env_id, n_envs=n_envs, seed=config.seed, env_kwargs=kwargs)
    eval_env = make_vec_env(
        env_id, n_envs=1, seed=OWN_VALIDATION.first(config.seed), env_kwargs=kwargs
    )
    if config.normalize:  # HER's rewards stay as they are (relabelled rewards are raw)
        env = VecNormalize(env, norm_reward=not uses_her(config), gamma=gamma)
        eval_env = VecNormalize(eval_env, training=False, norm_reward=False)
    return env, eval_env


#: File name of the normaliser statistics beside ``model.zip`` (JSON, no pickle).
NORMALIZER_FILE = "vecnormalize.json"

#: The ``format`` field of a normaliser file (:func:`save_normalizer`).
NORMALIZER_FORMAT = "jacobian-ik VecNormalize statistics v1"

#: Largest normaliser file read (the shipped ones are about 2 kB).
MAX_NORMALIZER_BYTES = 1 << 20


def normalizer_path(model_path: str | Path, pickle: bool = False) -> Path:
    """Where the ``VecNormalize`` statistics of a saved model are: ``model.zip`` ->
    ``vecnormalize.json``, ``final_model.zip`` -> ``final_vecnormalize.json``, beside it
    (``pickle=True``: the ``.pkl`` of SB3's own ``VecNormalize.save``, the old format)."""
    path = Path(model_path)
    return path.with_name(
        path.stem.replace("model", "vecnormalize") + (".pkl" if pickle else ".json")
    )


def _rms_json(rms: Any) -> dict[str, Any]:
    return {
        "mean": np.asarray(rms.mean, dtype=np.float64).tolist(),
        "var": np.asarray(rms.var, dtype=np.float64).tolist(),
        "count": float(rms.count),
    }


def normalizer_json(vec: Any) -> dict[str, Any]:
    """What :func:`save_normalizer` writes: the statistics and settings of a ``VecNormalize``
    that acting on observations needs (floats as JSON's shortest round-trip decimals)."""
    obs_rms = vec.obs_rms
    keys = getattr(vec, "norm_obs_keys", None)
    return {
        "format": NORMALIZER_FORMAT,
        "norm_obs": bool(vec.norm_obs),
        "norm_reward": bool(vec.norm_reward),
        "norm_obs_keys": None if keys is None else [str(k) for k in keys],
        "clip_obs": float(vec.clip_obs),
        "clip_reward": float(vec.clip_reward),
        "gamma": float(vec.gamma),
        "epsilon": float(vec.epsilon),
        "obs_rms": (
            {str(k): _rms_json(v) for k, v in obs_rms.items()}
            if isinstance(obs_rms, dict)
            else _rms_json(obs_rms)
        ),
        "ret_rms": _rms_json(vec.ret_rms),
    }


def save_normalizer(vec: Any, path: str | Path) -> Path:
    """Write a ``VecNormalize``'s statistics as JSON (:func:`normalizer_json`), atomically."""
    path = Path(path)
    atomic_write_text(path, json.dumps(normalizer_json(vec), indent=2) + "\n")
    return path


def _rms(value: Any, shape: tuple[int, ...], where: str) -> Any:
    """A ``RunningMeanStd`` from its JSON, checked: shapes, finite, ``var >= 0``, ``count > 0``."""
    from stable_baselines3.common.running_mean_std import RunningMeanStd

    if not isinstance(value, dict) or set(value) != {"mean", "var", "count"}:
        raise InvalidInputError(f"{where} must be an object with mean, var and count")
    rms = RunningMeanStd(shape=shape)
    for name in ("mean", "var"):
        try:
            array = np.asarray(value[name], dtype=np.float64)
        except (TypeError, ValueError, OverflowError):
            raise InvalidInputError(f"{where}.{name} must be an array of numbers") from None
        if array.shape != shape or not np.all(np.isfinite(array)):
            raise InvalidInputError(f"{where}.{name} must be {shape} finite numbers")
        setattr(rms, name, array)
    count = value["count"]
    if isinstance(count, bool) or not isinstance(count, int | float) or not 0 < count < np.inf:
        raise InvalidInputError(f"{where}.count must be a positive finite number, got {count!r}")
    if np.any(rms.var < 0):
        raise InvalidInputError(f"{where}.var must be >= 0")
    rms.count = float(count)
    return rms


def _setting(data: dict[str, Any], name: str, kind: type, where: str) -> Any:
    """``data[name]``: a bool (``kind`` bool) or a finite number >= 0 (``kind`` float)."""
    value: Any = data.get(name)
    if kind is bool:
        ok = isinstance(value, bool)
    else:
        number = isinstance(value, int | float) and not isinstance(value, bool)
        ok = number and bool(np.isfinite(value)) and value >= 0
    if not ok:
        raise InvalidInputError(f"{where}: `{name}` must be a {kind.__name__}, got {value!r}")
    return float(value) if kind is float else value


def _obs_rms(data: dict[str, Any], space: Any, where: str) -> tuple[Any, list[str] | None]:
    """The observation statistics (one per key of a Dict space) and the normalised keys."""
    from gymnasium import spaces

    if not isinstance(space, spaces.Dict):
        return _rms(data.get("obs_rms"), tuple(space.shape or ()), f"{where}: `obs_rms`"), None
    keys = data.get("norm_obs_keys")
    if not isinstance(keys, list) or not set(keys) <= set(space.spaces):
        raise InvalidInputError(f"{where}: `norm_obs_keys` must list keys of {list(space.spaces)}")
    stats = data.get("obs_rms")
    if not isinstance(stats, dict) or set(stats) != set(keys):
        raise InvalidInputError(f"{where}: `obs_rms` must hold the statistics of {keys}")
    shapes = {k: tuple(space.spaces[k].shape or ()) for k in keys}
    return {k: _rms(stats[k], shapes[k], f"{where}: `obs_rms.{k}`") for k in keys}, keys


def normalizer_from_json(data: Any, env: Any, where: str = "normalizer") -> Any:
    """A ``VecNormalize`` (frozen: ``training`` off, no wrapped env) from
    :func:`normalizer_json`'s output, for ``env``'s spaces; InvalidInputError naming the field
    that is missing, of the wrong type or shape, or not finite."""
    import inspect

    from stable_baselines3.common.vec_env import VecNormalize

    if not isinstance(data, dict) or data.get("format") != NORMALIZER_FORMAT:
        raise InvalidInputError(f"{where}: not a normaliser file (`format` {NORMALIZER_FORMAT!r})")
    settings = {name: _setting(data, name, bool, where) for name in ("norm_obs", "norm_reward")}
    for name in ("clip_obs", "clip_reward", "gamma", "epsilon"):
        settings[name] = _setting(data, name, float, where)
    obs_rms, keys = _obs_rms(data, env.observation_space, where)
    state = {
        **settings,
        "norm_obs_keys": keys,
        "obs_rms": obs_rms,
        "ret_rms": _rms(data.get("ret_rms"), (), f"{where}: `ret_rms`"),
        "training": False,
        "num_envs": 1,
        "observation_space": env.observation_space,
        "action_space": env.action_space,
        "returns": np.zeros(1),
        "render_mode": None,
    }
    vec = VecNormalize.__new__(VecNormalize)
    vec.__setstate__(state)
    vec.class_attributes = dict(inspect.getmembers(VecNormalize))  # as VecEnvWrapper sets it
    return vec


def load_normalizer(path: str | Path, env: Any) -> Any:
    """The ``VecNormalize`` saved by :func:`save_normalizer` at ``path`` (for ``env``'s
    spaces); a missing, oversized, malformed or inconsistent file is an InvalidInputError."""
    path = Path(path)
    if not path.is_file():
        raise InvalidInputError(f"no normaliser file at {path}")
    try:
        with path.open("rb") as f:
            raw = f.read(MAX_NORMALIZER_BYTES + 1)
        if len(raw) > MAX_NORMALIZER_BYTES:
            raise InvalidInputError(f"{path}: larger than {MAX_NORMALIZER_BYTES} bytes")
        data = json.loads(raw.decode())
    except (ValueError, RecursionError, OSError) as exc:  # JSONDecodeError, UnicodeDecodeError
        raise InvalidInputError(f"{path}: not a JSON normaliser file ({exc})") from None
    return normalizer_from_json(data, env, str(path))


def load_pickled_normalizer(path: str | Path, env: Any) -> Any:
    """The ``VecNormalize`` of SB3's own ``VecNormalize.save`` (a pickle: it runs code when
    loaded, so only for a file from a trusted source), checked against ``env``'s spaces by
    passing its statistics through :func:`normalizer_from_json`."""
    import pickle

    path = Path(path)
    try:
        with path.open("rb") as f:
            vec = pickle.load(f)
        data = normalizer_json(vec)
    except Exception as exc:  # a corrupted pickle raises anything
        raise InvalidInputError(f"{path}: not a pickled VecNormalize ({exc})") from None
    return normalizer_from_json(data, env, str(path))


def convert_normalizer(model_path: str | Path) -> Path:
    """Write ``vecnormalize.json`` beside a model from its old ``vecnormalize.pkl`` (which is
    unpickled: only for a file from a trusted source); returns the new file's path. The
    normalised observations are the same bit for bit (tested)."""
    import gymnasium as gym

    config = read_reach_config(Path(model_path))
    env = gym.make(ENV_IDS[config["robot"]], **reach_env_kwargs(config))
    vec = load_pickled_normalizer(normalizer_path(model_path, pickle=True), env)
    return save_normalizer(vec, normalizer_path(model_path))


def _save_normalizer_callback(path: Path) -> Any:
    """A callback saving the training envs' ``VecNormalize`` (for ``callback_on_new_best``)."""
    from stable_baselines3.common.callbacks import BaseCallback

    class SaveNormalizer(BaseCallback):
        def _on_step(self) -> bool:
            vec = self.model.get_vec_normalize_env()
            if vec is not None:
                save_normalizer(vec, path)
            return True

    return SaveNormalizer()


def train_reach(config: ReachTrainConfig, out: str | Path, progress_bar: bool = True) -> Path:
    """Train an agent on a reach env; returns the path of ``model.zip`` in ``out`` (a
    :class:`jacobian_ik.train.runs.RunDir`).

    Validation goals come from seeds ``seed + 10_000`` on
    (:data:`~jacobian_ik.train.splits.OWN_VALIDATION`); ``jacobian-ik evaluate`` draws its
    held-out goals from its own ``--seed`` (default 0 there, so pass a seed you did not train or
    validate on).
    """
    from stable_baselines3.common.callbacks import EvalCallback

    _check(config)
    config.max_episode_steps = episode_steps(config.robot, config.max_episode_steps)
    config.her = uses_her(config)  # recorded as trained, as the reward below
    # recorded as trained (config.json then names the reward even if the defaults change)
    config.reward_type = reach_env_kwargs(config)["reward_type"]
    single_threaded()
    run = RunDir(out).prepare()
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
        tensorboard_log=tensorboard_dir(run.path),
        **algo_kwargs,
    )
    on_best = _save_normalizer_callback(run.path / NORMALIZER_FILE) if config.normalize else None
    callback = EvalCallback(
        eval_env,
        n_eval_episodes=config.eval_episodes,
        eval_freq=max(config.eval_freq // env.num_envs, 1),
        best_model_save_path=str(run.path),
        log_path=str(run.path),
        deterministic=True,
        verbose=0,
        callback_on_new_best=on_best,
    )
    config.seconds = learn(model, config.timesteps, callback, progress_bar)
    config.versions = versions()
    _save(model, run, config.normalize)
    run.write_config(config)
    env.close()
    eval_env.close()
    return run.model_path


def _save(model: Any, run: RunDir, normalize: bool) -> None:
    """``final_model.zip`` (and its normalizer); the best model becomes ``model.zip`` (the final
    one, with its normalizer, when no validation ran)."""
    final_stats = normalizer_path(run.final_path)
    if normalize:
        save_normalizer(model.get_vec_normalize_env(), final_stats)

    def normalizer_beside(final: Path, kept: Path) -> None:
        atomic_copy(final_stats, normalizer_path(kept))

    run.save_models(model, normalizer_beside if normalize else None)


def shipped_reach_agent(robot: str) -> Path:
    """Path of the reach agent shipped for ``robot`` (``train/agents/reach-<robot>/model.zip``)."""
    from importlib import resources

    root = resources.files("jacobian_ik.train")
    path = Path(str(root.joinpath(AGENTS_DIR).joinpath(f"reach-{robot}").joinpath("model.zip")))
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


#: The control modes and option types a ``train-reach`` config.json may name.
_CONFIG_FIELDS: dict[str, tuple[type, ...]] = {
    "control": (str,),
    "controller": (str,),
    "tolerance": (str, int, float),
    "max_episode_steps": (int, type(None)),
    "reward_type": (str, type(None)),
    "her": (bool, type(None)),
    "normalize": (bool,),
}


def read_reach_config(path: Path) -> dict[str, Any]:
    """The ``train-reach`` config.json beside ``path``, checked: robot, algo and the env
    options' types (InvalidInputError naming the field)."""
    from .rollout import is_reach_config, read_config

    config = read_config(path)
    where = path.with_name("config.json")
    if config.get("algo") not in REACH_ALGOS or not is_reach_config(config):
        raise InvalidInputError(f"--model {path}: config.json is not a train-reach config")
    if config.get("robot") not in ENV_IDS:
        known = ", ".join(ENV_IDS)
        raise InvalidInputError(
            f"{where}: `robot` must be one of {known}, got {config.get('robot')!r}"
        )
    for name, types in _CONFIG_FIELDS.items():
        value = config.get(name)
        wrong = isinstance(value, bool) and bool not in types
        if (name in config or name in ("control", "controller")) and (
            wrong or not isinstance(value, types)
        ):
            raise InvalidInputError(f"{where}: `{name}` has the wrong type: {value!r}")
    steps = config.get("max_episode_steps")
    if steps is not None:
        check_int(f"{where}: max_episode_steps", steps, 1, 10**6)
    if not isinstance(config.get("algo_kwargs", {}), dict):
        raise InvalidInputError(f"{where}: `algo_kwargs` must be an object")
    return config


def reach_env(config: dict[str, Any], where: str | Path) -> Any:
    """``gym.make`` of a checked reach config's env; a bad option is an InvalidInputError
    naming ``where`` (the config file)."""
    import gymnasium as gym

    try:
        return gym.make(ENV_IDS[config["robot"]], **reach_env_kwargs(config))
    except (TypeError, ValueError, OverflowError, KeyError) as exc:
        raise InvalidInputError(f"{where}: its env options are refused: {exc}") from None


def load_reach_agent(
    path: str | Path, allow_pickle: bool = False
) -> tuple[ReachAgent, dict[str, Any]]:
    """A ``train-reach`` agent (model and normalizer) and its ``config.json`` (next to it;
    needed: it holds the env), checked before the model is loaded.

    The model is loaded by :func:`jacobian_ik.train.rollout.load_model` (no pickled entry of
    the zip unpickled); the normaliser from ``vecnormalize.json`` (:func:`load_normalizer`).

    Args:
        path: The agent's ``model.zip``.
        allow_pickle: Where only the old ``vecnormalize.pkl`` is beside the model: unpickle it
            (it can run code: only for a file from a trusted source). Off (default): such a
            model is refused, naming :func:`convert_normalizer`.

    Raises:
        InvalidInputError: a missing or malformed config.json or normaliser, a model that is
            not a reach agent or does not match its config's env.
    """
    from .rollout import load_model

    path = Path(path)
    config = read_reach_config(path)
    where = path.with_name("config.json")
    env = reach_env(config, where)
    model, config = load_model(path, env if uses_her(config) else None, "reach", env)
    normalizer = None
    if config.get("normalize"):
        stats, old = normalizer_path(path), normalizer_path(path, pickle=True)
        if stats.is_file():
            normalizer = load_normalizer(stats, env)
        elif old.is_file() and allow_pickle:
            normalizer = load_pickled_normalizer(old, env)
        elif old.is_file():
            raise InvalidInputError(
                f"--model {path}: its normaliser is the pickle {old.name}, which can run code "
                f"when loaded, and is not read; if it comes from a trusted source, convert it "
                f'once with `python -c "from jacobian_ik.train.reach_training import '
                f"convert_normalizer; convert_normalizer('{path}')\"` (writes {stats.name}), "
                "or pass allow_pickle=True to load_reach_agent"
            )
        else:
            raise InvalidInputError(
                f"--model {path}: trained with normalisation but {stats.name} is missing"
            )
    return ReachAgent(model, normalizer), config
