"""Throughput of the reach envs next to Gymnasium's Reacher-v5, measured in the same run.

Not a test. Run: ``python benchmarks/bench_envs.py [--seconds 1.0]``. Random actions; single env
through ``gym.make`` (TimeLimit and checker wrappers included, as users see it), the native vector
env through ``gym.make_vec(..., vectorization_mode="vector_entry_point")``.
"""

from __future__ import annotations

import argparse
import time

import gymnasium as gym
import numpy as np

import jacobian_ik.envs
from jacobian_ik.envs import ENV_IDS

gym.register_envs(jacobian_ik.envs)


def single_rate(env_id: str, seconds: float, **kwargs: object) -> float:
    """Env steps per second of one env with pre-drawn random actions."""
    env = gym.make(env_id, **kwargs)
    env.reset(seed=0)
    env.action_space.seed(0)
    actions = [env.action_space.sample() for _ in range(1000)]
    steps, start = 0, time.perf_counter()
    while time.perf_counter() - start < seconds:
        for a in actions:
            _, _, term, trunc, _ = env.step(a)
            if term or trunc:
                env.reset()
        steps += len(actions)
    return steps / (time.perf_counter() - start)


def vector_rate(env_id: str, num_envs: int, seconds: float, **kwargs: object) -> float:
    """Env steps per second (sub-env steps) of the native vector env."""
    env = gym.make_vec(env_id, num_envs, vectorization_mode="vector_entry_point", **kwargs)
    env.reset(seed=0)
    rng = np.random.default_rng(0)
    actions = rng.uniform(-1, 1, (20, *env.action_space.shape)).astype(np.float32)
    steps, start = 0, time.perf_counter()
    while time.perf_counter() - start < seconds:
        for a in actions:
            env.step(a)
        steps += len(actions) * num_envs
    return steps / (time.perf_counter() - start)


def main() -> None:
    """Print steps/s per robot and backend and the ratios to Reacher-v5."""
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--seconds", type=float, default=1.0, help="time per measurement")
    args = parser.parse_args()
    reacher = single_rate("Reacher-v5", args.seconds)
    print(f"Reacher-v5 single env: {reacher:,.0f} steps/s\n")
    header = f"{'env':<30}{'backend':<10}{'single':>10}{'vec 1':>10}{'vec 64':>12}{'vec 1024':>12}"
    print(header + "   ratios to Reacher-v5 (single, vec 1024)")
    for env_id in ENV_IDS.values():
        for backend in ("analytic", "mujoco"):
            single = single_rate(env_id, args.seconds, backend=backend)
            vec = [vector_rate(env_id, k, args.seconds, backend=backend) for k in (1, 64, 1024)]
            print(
                f"{env_id:<30}{backend:<10}{single:>10,.0f}{vec[0]:>10,.0f}{vec[1]:>12,.0f}"
                f"{vec[2]:>12,.0f}   {single / reacher:5.2f}x  {vec[2] / reacher:7.1f}x"
            )


if __name__ == "__main__":
    main()
