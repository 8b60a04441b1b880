"""Throughput of the method-selector env and of PPO on it, side by side in one run.

Not a test. Run: ``python benchmarks/bench_selector.py [--repeats 5] [--seconds 1.0]
[--ppo-steps 16384] [--load 0|1] [--json FILE]``.

Measured in the same process, in rounds (every configuration once per round, ``--repeats``
rounds), so that a noisy machine affects all of them alike; reported as the median and the
minimum over the rounds of each rate's ratio to the reference measured in the same round:

* env steps/s, all unwrapped (``env.unwrapped``), actions drawn beforehand: Gymnasium's
  Reacher-v5 (the reference), the selector single env on the numpy core (what ``train`` stepped
  before the compiled engine), the single env on the kernel, the native vector env (64 envs,
  aggregate sub-env steps/s);
* PPO throughput (``timesteps / learn() seconds``, SB3's ``time/fps``) with the shipped models'
  config (8 envs, ``n_steps`` 256, batch 256, 10 epochs, 64x64 MLP): SB3's DummyVecEnv of
  numpy-core single envs (the reference: the previous default) against ``train``'s default, the
  native vector env through :class:`jacobian_ik.train.vec_env.SB3VecEnv`.

``--load 1`` runs one competing CPU-bound process (a busy loop) during the measurements.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np

import jacobian_ik.envs
from jacobian_ik.envs import SELECT_IDS
from jacobian_ik.models.atomic import atomic_write_json

sys.path.insert(0, str(Path(__file__).parent))
from load import competing

gym.register_envs(jacobian_ik.envs)


def single_rate(env: gym.Env, actions: list, seconds: float) -> float:
    """Steps per second of an unwrapped single env with pre-drawn actions."""
    env.reset(seed=0)
    steps, start = 0, time.perf_counter()
    while time.perf_counter() - start < seconds:
        for a in actions:
            _, _, term, trunc, _ = env.step(a)
            if term or trunc:
                env.reset()
        steps += len(actions)
    return steps / (time.perf_counter() - start)


def vector_rate(env: Any, actions: np.ndarray, seconds: float) -> float:
    """Aggregate sub-env steps per second of a native vector env."""
    env.reset(seed=0)
    steps, start = 0, time.perf_counter()
    while time.perf_counter() - start < seconds:
        for a in actions:
            env.step(a)
        steps += actions.size
    return steps / (time.perf_counter() - start)


def env_round(robot: str, seconds: float) -> dict[str, float]:
    """One round of env rates (steps/s)."""
    rng = np.random.default_rng(0)
    reacher = gym.make("Reacher-v5").unwrapped
    reacher.action_space.seed(0)
    out = {
        "reacher": single_rate(
            reacher, [reacher.action_space.sample() for _ in range(500)], seconds
        )
    }
    single = [int(a) for a in rng.integers(0, 2, 500)]
    for engine in ("numpy", "numba"):
        env = gym.make(SELECT_IDS[robot], engine=engine).unwrapped
        out[f"single_{engine}"] = single_rate(env, single, seconds)
    vec = gym.make_vec(SELECT_IDS[robot], 64, vectorization_mode="vector_entry_point").unwrapped
    out["vector64"] = vector_rate(vec, rng.integers(0, 2, (50, 64)), seconds)
    return out


def ppo_rate(robot: str, steps: int, native: bool) -> float:
    """PPO timesteps per second of ``learn()`` with the shipped config."""
    import torch
    from stable_baselines3 import PPO
    from stable_baselines3.common.env_util import make_vec_env

    from jacobian_ik.train.algos import PPO_KWARGS
    from jacobian_ik.train.vec_env import make_vec

    torch.set_num_threads(1)
    if native:
        env = make_vec(SELECT_IDS[robot], 8, seed=0, env_kwargs={})
    else:
        env = make_vec_env(SELECT_IDS[robot], n_envs=8, seed=0, env_kwargs={"engine": "numpy"})
    model = PPO("MlpPolicy", env, seed=0, device="cpu", verbose=0, **PPO_KWARGS)
    start = time.perf_counter()
    model.learn(steps)
    return steps / (time.perf_counter() - start)


def _summary(rounds: list[dict[str, float]], ref: str) -> dict[str, dict[str, float]]:
    out = {}
    for key in rounds[0]:
        ratios = [r[key] / r[ref] for r in rounds]
        rates = [r[key] for r in rounds]
        out[key] = {
            "median_rate": float(np.median(rates)),
            "median_ratio": float(np.median(ratios)),
            "min_ratio": float(np.min(ratios)),
        }
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--robot", default="puma", choices=list(SELECT_IDS))
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--seconds", type=float, default=1.0)
    parser.add_argument("--ppo-steps", type=int, default=16_384)
    parser.add_argument("--ppo-repeats", type=int, default=3)
    parser.add_argument("--load", type=int, default=0, choices=(0, 1))
    parser.add_argument("--json", default=None)
    args = parser.parse_args()
    with competing(args.load):
        ppo_rate(args.robot, 2048, True)  # warm-up: caches, imports
        envs = [env_round(args.robot, args.seconds) for _ in range(args.repeats)]
        ppo = [
            {"dummy_numpy": ppo_rate(args.robot, args.ppo_steps, False),
             "native": ppo_rate(args.robot, args.ppo_steps, True)}
            for _ in range(args.ppo_repeats)
        ]  # fmt: skip
    result = {
        "robot": args.robot,
        "load": args.load,
        "env_steps_per_s": _summary(envs, "reacher"),
        "ppo_steps_per_s": _summary(ppo, "dummy_numpy"),
    }
    for section in ("env_steps_per_s", "ppo_steps_per_s"):
        print(section, f"(load {args.load}; ratios to the first row, median / min of rounds)")
        for key, row in result[section].items():
            print(
                f"  {key:<14}{row['median_rate']:>12,.0f}/s  x{row['median_ratio']:.2f}"
                f" (min x{row['min_ratio']:.2f})"
            )
    if args.json:
        atomic_write_json(args.json, result)


if __name__ == "__main__":
    main()
