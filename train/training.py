"""Training the selector (``jacobian-ik train``): when to use modified LM, when the transpose.

Stable-Baselines3 trains PPO (default) or DQN on ``jacobian_ik/MethodSelect-<Robot>-v2``
(:class:`jacobian_ik.envs.MethodSelectEnv`) with SB3's own pieces: the envs are the native vector
env behind SB3's ``VecEnv`` interface (:mod:`jacobian_ik.train.vec_env`, one compiled call per
step for all envs; ``vec_env="dummy"`` gives SB3's ``make_vec_env`` DummyVecEnv of single envs,
the same episodes), ``VecMonitor``, ``CheckpointCallback``, TensorBoard logging and the progress
bar. Validation is :class:`jacobian_ik.train.checkpoints.SelectionCallback` instead of SB3's
``EvalCallback``: every ``eval_freq`` steps the policy runs on ``eval_episodes`` separately seeded
tasks at once (the batched rollout of ``evaluate-selector``), and the snapshot that solves the most
(then with the fewest mean iterations) is kept.
A pool (``--pool``, :mod:`jacobian_ik.train.pools`) trains one agent across its training arms on
the robot-agnostic observation: ``n_envs`` envs of each arm side by side
(:class:`jacobian_ik.train.vec_env.PooledVecEnv`), validated on ``eval_episodes`` tasks of each.
``torch`` runs single-threaded (:func:`jacobian_ik.train.runs.single_threaded`).

The output directory is a :class:`jacobian_ik.train.runs.RunDir`: ``model.zip`` (the snapshot
with the best validation success, which ``evaluate-selector`` loads), ``final_model.zip``,
``config.json`` (everything needed to rebuild the env and repeat the run), plus
``evaluations.npz``, ``checkpoints/`` and ``tb/``.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from ..envs import SELECT_IDS
from ..models import InvalidInputError
from ..models.checks import check_int
from .algos import ALGOS, VEC_ENVS, algo_class, algo_kwargs
from .configs import TrainConfig
from .pools import pool_of
from .runs import RunDir, learn, single_threaded, tensorboard_dir, versions
from .splits import OWN_VALIDATION, check_run_seeds

__all__ = ["check_config", "pool_arms", "train"]


def check_config(config: TrainConfig) -> None:
    """Raise InvalidInputError for an unknown robot, pool or algo, a budget below one or a bad
    seed."""
    config.settle()
    if config.pool is None and config.robot not in SELECT_IDS:
        raise InvalidInputError(f"unknown robot {config.robot!r}; known: {', '.join(SELECT_IDS)}")
    if config.algo not in ALGOS:
        raise InvalidInputError(f"unknown algo {config.algo!r}; known: {', '.join(ALGOS)}")
    if config.vec_env not in VEC_ENVS:
        raise InvalidInputError(f"unknown vec_env {config.vec_env!r}; known: {', '.join(VEC_ENVS)}")
    for name in ("timesteps", "n_envs", "eval_freq", "eval_episodes"):
        check_int(name, getattr(config, name), 1)
    check_int("seed", config.seed, 0)
    arms = _arm_count(config)
    check_run_seeds(config.seed, config.n_envs * arms, config.eval_episodes, arms)


def _arm_count(config: TrainConfig) -> int:
    """How many arms a run trains on (a pool's training arms, else 1)."""
    return len(pool_of(config.pool).train) if config.pool else 1


def pool_arms(config: TrainConfig) -> list[tuple[dict[str, Any], int]]:
    """The env options and episode budget of each training arm of the config's pool."""
    return [arm.env_kwargs(config.env_kwargs) for arm in pool_of(str(config.pool)).train]


def _callbacks(config: TrainConfig, out: Path) -> list[Any]:
    """Validation every ``eval_freq`` steps (keeps the best snapshot) and checkpoints."""
    from stable_baselines3.common.callbacks import CheckpointCallback

    from .checkpoints import SelectionCallback

    freq = max(config.eval_freq // (config.n_envs * _arm_count(config)), 1)  # vector env calls
    first = OWN_VALIDATION.first(config.seed)
    arms = pool_arms(config) if config.pool else ()
    validation = SelectionCallback(
        config.robot if not config.pool else None,
        config.env_kwargs,
        config.eval_episodes,
        first,
        freq,
        out,
        arms=arms,
    )
    return [
        validation,
        CheckpointCallback(save_freq=max(5 * freq, 1), save_path=str(out / "checkpoints")),
    ]


def train(config: TrainConfig, out: str | Path, progress_bar: bool = True) -> Path:
    """Train a selector; returns the path of ``model.zip`` in ``out``.

    The validation tasks are ``reset(seed=seed + 10_000 + i)``
    (:data:`~jacobian_ik.train.splits.OWN_VALIDATION`); the held-out tasks of
    ``evaluate-selector`` (:data:`~jacobian_ik.train.splits.SELECTOR_TEST`) start far above them,
    so validation and test never share tasks. A ``distilled.json`` of an earlier run in ``out``
    is removed (it was distilled from the model this run replaces).
    """
    from stable_baselines3.common.env_util import make_vec_env

    from .distill import FILE_NAME
    from .vec_env import make_pool_vec, make_vec

    check_config(config)
    single_threaded()
    run = RunDir(out).prepare()
    if config.pool:
        native = config.vec_env == "native"
        env = make_pool_vec(pool_arms(config), config.n_envs, config.seed, native)
    else:
        env_id = SELECT_IDS[str(config.robot)]
        maker = make_vec if config.vec_env == "native" else make_vec_env
        env = maker(
            env_id, n_envs=config.n_envs, seed=config.seed, env_kwargs=dict(config.env_kwargs)
        )
    config.algo_kwargs = algo_kwargs(config)
    model = algo_class(config.algo)(
        "MlpPolicy",
        env,
        seed=config.seed,
        device="cpu",
        verbose=0,
        tensorboard_log=tensorboard_dir(run.path),
        **config.algo_kwargs,
    )
    callbacks = _callbacks(config, run.path)
    config.seconds = learn(model, config.timesteps, callbacks, progress_bar)
    config.validation = callbacks[0].kept()
    config.versions = versions()
    (run.path / FILE_NAME).unlink(missing_ok=True)
    run.save_models(model)
    run.write_config(config)
    env.close()
    return run.model_path
