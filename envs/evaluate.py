"""``jacobian-ik evaluate``: every scripted Jacobian policy on the same seeded reach tasks."""

from __future__ import annotations

import argparse
import json
import sys
import time
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np

from ..models import InvalidInputError
from . import ENV_IDS
from .defaults import DEFAULTS
from .policy import JacobianPolicy
from .vector import ReachVectorEnv

__all__ = ["POLICIES", "EvalRow", "evaluate", "run"]

#: The scripted policies compared: (method, alpha). The approximations use alpha_1 = 2 / tr M of
#: eq 21, the pessimistic value that keeps B positive semi-definite (a descent direction); with
#: a2, a3 and a5 the bounded-step policies stall on most PUMA and SCARA tasks.
POLICIES: tuple[tuple[str, str | None], ...] = (
    ("pinv", None),
    ("adjoint", None),
    ("levenberg", None),
    ("lm", None),
    ("transpose", None),
    ("mlm", None),
    ("approx1", "a1"),
    ("approx2", "a1"),
)


@dataclass(frozen=True)
class EvalRow:
    """Outcome of one scripted policy over the episodes.

    Attributes:
        policy: Method label, e.g. ``"approx1(a3)"``.
        success: Fraction of episodes that reached the goal within the episode limit.
        mean_steps: Mean steps of the successful episodes.
        median_steps: Median steps of the successful episodes.
        final_distance: Mean task distance at the end of the episodes [task units].
        us_per_step: Wall time per env step, policy + env, all episodes stepped as one batch
            (vector wall time / (vector steps * episodes)) [us].
    """

    policy: str
    success: float
    mean_steps: float
    median_steps: float
    final_distance: float
    us_per_step: float


def evaluate(
    robot: str,
    method: str,
    alpha: str | None = None,
    episodes: int = 200,
    seed: int = 0,
    backend: str = "analytic",
) -> EvalRow:
    """Run ``episodes`` episodes (task ``i`` from seed ``seed + i``) with one scripted policy."""
    limit = DEFAULTS[robot].max_episode_steps
    env = ReachVectorEnv(episodes, max_episode_steps=limit, robot=robot, backend=backend)
    policy = JacobianPolicy(env, method, alpha=alpha)
    obs, info = env.reset(seed=seed)
    steps = np.zeros(episodes, dtype=int)
    success = np.zeros(episodes, dtype=bool)
    final = np.array(info["distance"], dtype=float)
    ended = np.zeros(episodes, dtype=bool)
    vector_steps = 0
    start = time.perf_counter()
    for t in range(limit):
        obs, _, term, trunc, info = env.step(policy.predict(obs)[0])
        live = ~ended
        vector_steps += 1
        final[live] = info["distance"][live]
        steps[live & (term | trunc)] = t + 1
        success |= term & live
        ended |= term | trunc
        if ended.all():
            break
    seconds = time.perf_counter() - start
    ok = steps[success]
    return EvalRow(
        policy=policy.label,
        success=float(success.mean()),
        mean_steps=float(ok.mean()) if ok.size else float("nan"),
        median_steps=float(np.median(ok)) if ok.size else float("nan"),
        final_distance=float(final.mean()),
        us_per_step=1e6 * seconds / max(vector_steps * episodes, 1),
    )


def _table(rows: list[EvalRow]) -> str:
    header = ["policy", "success %", "mean steps", "median steps", "final dist", "us/step"]
    cells = [
        [
            r.policy,
            f"{100 * r.success:.1f}",
            f"{r.mean_steps:.1f}",
            f"{r.median_steps:.0f}",
            f"{r.final_distance:.2e}",
            f"{r.us_per_step:.2f}",
        ]
        for r in rows
    ]
    widths = [max(len(c) for c in col) for col in zip(header, *cells)]
    lines = ["  ".join(h.ljust(w) for h, w in zip(header, widths))]
    lines.append("  ".join("-" * w for w in widths))
    lines += ["  ".join(c.rjust(w) for c, w in zip(row, widths)) for row in cells]
    return "\n".join(lines)


def _plot(rows: list[EvalRow], path: str, title: str) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    labels = [r.policy for r in rows]
    fig, axes = plt.subplots(1, 2, figsize=(11, 4))
    axes[0].bar(labels, [100 * r.success for r in rows], color="tab:blue")
    axes[0].set_ylabel("success [%]")
    axes[1].bar(labels, [r.mean_steps for r in rows], color="tab:orange")
    axes[1].set_ylabel("mean steps (successful episodes)")
    for ax in axes:
        ax.tick_params(axis="x", rotation=45)
    fig.suptitle(title)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def _videos(robot: str, backend: str, seed: int, directory: str) -> None:
    try:
        import moviepy  # noqa: F401
    except ImportError:
        print(
            "videos skipped: gymnasium's RecordVideo needs moviepy "
            "(pip install moviepy), which is not installed",
            file=sys.stderr,
        )
        return
    import gymnasium as gym
    from gymnasium.wrappers import RecordVideo

    for method, alpha in POLICIES:
        env = gym.make(ENV_IDS[robot], backend=backend, render_mode="rgb_array")
        label = method if alpha is None else f"{method}-{alpha}"
        env = RecordVideo(env, directory, name_prefix=f"{robot}-{label}", disable_logger=True)
        policy = JacobianPolicy(env, method, alpha=alpha)
        obs, _ = env.reset(seed=seed)
        done = False
        while not done:
            obs, _, term, trunc, _ = env.step(policy.predict(obs)[0])
            done = term or trunc
        env.close()
    print(f"videos written to {directory}")


def run(args: argparse.Namespace) -> int:
    """The ``evaluate`` subcommand: table, optional JSON, plot and videos. Returns 0."""
    if args.robot not in ENV_IDS:
        raise InvalidInputError(f"unknown robot {args.robot!r}; known: {', '.join(ENV_IDS)}")
    if int(args.episodes) < 1:
        raise InvalidInputError(f"`--episodes` must be >= 1, got {args.episodes}")
    rows = [
        evaluate(args.robot, m, a, int(args.episodes), int(args.seed), args.backend)
        for m, a in POLICIES
    ]
    d = DEFAULTS[args.robot]
    title = (
        f"{args.robot} ({args.backend}): {args.episodes} episodes, seed {args.seed}, "
        f"step {d.step_size}, tolerance {d.tolerance}, limit {d.max_episode_steps} steps"
    )
    print(title)
    print(_table(rows))
    if args.json_path:
        payload = {
            "robot": args.robot,
            "backend": args.backend,
            "episodes": args.episodes,
            "seed": args.seed,
            "defaults": asdict(d),
            "rows": [asdict(r) for r in rows],
        }
        Path(args.json_path).write_text(json.dumps(payload, indent=2))
    if args.plot:
        _plot(rows, args.plot, title)
    if args.video:
        _videos(args.robot, args.backend, int(args.seed), args.video)
    return 0
