"""Throughput of the reach envs next to Gymnasium's Reacher-v5, measured in the same run, and of
``Reach-v1`` / ``MethodSelect-v2`` on the example arms (``robot=path``) beside the PUMA's envs.

Not a test. Run: ``python benchmarks/bench_envs.py [--seconds 1.0] [--part all|builtin|arms]``.
Random actions; single env through ``gym.make`` (TimeLimit and checker wrappers included, as
users see it), the native vector env through ``gym.make_vec(...,
vectorization_mode="vector_entry_point")``.
The ``arms`` part reports each example arm's single-env steps/s, position and
full-pose tasks, as a ratio to the built-in PUMA's env of the same family (target: >= 0.5).
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import gymnasium as gym
import numpy as np

import jacobian_ik.envs
from jacobian_ik.envs import ENV_IDS, SELECT_IDS

gym.register_envs(jacobian_ik.envs)

EXAMPLES = Path(__file__).resolve().parents[1] / "models" / "examples"
#: The any-robot ids and the PUMA id each is compared with.
FAMILIES = {
    "jacobian_ik/Reach-v1": ENV_IDS["puma"],
    "jacobian_ik/MethodSelect-v2": SELECT_IDS["puma"],
}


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


def builtin(seconds: float) -> None:
    """Print steps/s per robot and backend and the ratios to Reacher-v5."""
    reacher = single_rate("Reacher-v5", seconds)
    print(f"Reacher-v5 single env: {reacher:,.0f} steps/s\n")
    header = f"{'env':<30}{'backend':<10}{'single':>10}{'vec 1':>10}{'vec 64':>12}{'vec 1024':>12}"
    print(header + "   ratios to Reacher-v5 (single, vec 1024)")
    for env_id in ENV_IDS.values():
        for backend in ("analytic", "mujoco"):
            single = single_rate(env_id, seconds, backend=backend)
            vec = [vector_rate(env_id, k, seconds, backend=backend) for k in (1, 64, 1024)]
            print(
                f"{env_id:<30}{backend:<10}{single:>10,.0f}{vec[0]:>10,.0f}{vec[1]:>12,.0f}"
                f"{vec[2]:>12,.0f}   {single / reacher:5.2f}x  {vec[2] / reacher:7.1f}x"
            )


def arms(seconds: float, names: list[str] | None) -> None:
    """Print single-env steps/s of Reach-v1 and MethodSelect-v2 on each example arm (compiled
    chain; position and pose) and the ratio to the PUMA env of the same family."""
    paths = sorted(EXAMPLES.glob("*.xml"))
    paths = [p for p in paths if names is None or p.stem in names]
    for env_id, puma_id in FAMILIES.items():
        puma = single_rate(puma_id, seconds)
        print(f"\n{env_id}: PUMA ({puma_id}) {puma:,.0f} steps/s single env")
        print(f"{'arm':<10}{'n':>3}{'task':>10}{'kernel':>8}{'steps/s':>10}{'/ PUMA':>8}  target")
        for path in paths:
            site = None if path.stem == "arm7" else "tool"  # arm7's only site is 'flange'
            for task in ("position", "pose"):
                kwargs = {"robot": str(path), "site": site, "task": task}
                env = gym.make(env_id, **kwargs).unwrapped
                kernel = getattr(env, "kernel", None) or getattr(
                    getattr(env, "core", None), "kernel", None
                )
                rate = single_rate(env_id, seconds, **kwargs)
                verdict = "ok" if rate >= 0.5 * puma else "MISSED (< 0.5x)"
                print(
                    f"{path.stem:<10}{env.robot.n:>3}{task:>10}{'yes' if kernel else 'no':>8}"
                    f"{rate:>10,.0f}{rate / puma:>7.2f}x  {verdict}"
                )


def main() -> None:
    """Run the parts asked for."""
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--seconds", type=float, default=1.0, help="time per measurement")
    parser.add_argument("--part", choices=("all", "builtin", "arms"), default="all")
    parser.add_argument("--arms", nargs="+", default=None, help="example arms (default: all)")
    args = parser.parse_args()
    if args.part in ("all", "builtin"):
        builtin(args.seconds)
    if args.part in ("all", "arms"):
        arms(args.seconds, args.arms)


if __name__ == "__main__":
    main()
