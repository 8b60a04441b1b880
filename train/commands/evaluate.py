"""``jacobian-ik evaluate``: every scripted Jacobian policy on the same seeded reach tasks."""

from __future__ import annotations

import argparse
import os
import tempfile
import warnings
from dataclasses import asdict
from pathlib import Path
from typing import Any

from ...envs import ENV_IDS, JacobianPolicy
from ...envs.common.defaults import reach_defaults
from ...envs.reach.env import resolve_tolerance
from ...envs.reach.evaluate import POLICIES, EvalRow, evaluate
from ...models import InvalidInputError, RobotSpec, load
from ...models.atomic import atomic_write_json
from ..arguments import before_work, gl_problem, prepare_dir, require
from ..progress import progress_bar
from ..tables import format_table, save_figure

__all__ = ["evaluate_table", "run"]


def evaluate_table(rows: list[EvalRow]) -> str:
    """The rows as the fixed-width table ``evaluate`` prints (every cell right-aligned)."""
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
    return format_table(header, cells, align=">" * len(header))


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
    save_figure(fig, axes, title, path, dpi=120)


def _check_video(robot: str, backend: str) -> None:
    """Before any work: moviepy is installed and MuJoCo can create an offscreen renderer."""
    require("moviepy", "--video", "video")
    problem = gl_problem()
    if problem:
        raise InvalidInputError(f"--video: {problem}")
    import gymnasium as gym

    try:
        env = gym.make(ENV_IDS[robot], backend=backend, render_mode="rgb_array")
        try:
            env.reset(seed=0)
            env.render()
        finally:
            env.close()
    except Exception as exc:
        gl = os.environ.get("MUJOCO_GL", "unset")
        raise InvalidInputError(
            f"--video: MuJoCo cannot create a renderer (MUJOCO_GL={gl}): {exc}; "
            "set MUJOCO_GL=egl (or MUJOCO_GL=osmesa with libosmesa6)"
        ) from exc


def _videos(robot: str, backend: str, seed: int, directory: str) -> None:
    """One video per policy, each recorded into a temporary directory inside ``directory`` and
    then renamed into it (atomic, as every output: a failed recording leaves the old file)."""
    bar = progress_bar(len(POLICIES), "videos", unit="video")
    for method, alpha in POLICIES:
        with tempfile.TemporaryDirectory(dir=directory, prefix=".videos-") as tmp:
            _record(robot, backend, seed, method, alpha, tmp)
            for video in sorted(Path(tmp).iterdir()):
                os.replace(video, Path(directory) / video.name)
        bar.update()
    bar.close()
    print(f"videos written to {directory}")


def _record(
    robot: str, backend: str, seed: int, method: str, alpha: str | None, directory: str
) -> None:
    """One episode of a scripted policy, recorded by Gymnasium's RecordVideo into ``directory``."""
    import gymnasium as gym
    from gymnasium.wrappers import RecordVideo

    env = gym.make(ENV_IDS[robot], backend=backend, render_mode="rgb_array")
    label = method if alpha is None else f"{method}-{alpha}"
    with warnings.catch_warnings():  # the (new, empty) temporary directory exists already
        warnings.filterwarnings("ignore", message=".*Overwriting existing videos")
        env = RecordVideo(env, directory, name_prefix=f"{robot}-{label}", disable_logger=True)
    policy = JacobianPolicy(env, method, alpha=alpha)
    obs, _ = env.reset(seed=seed)
    done = False
    while not done:
        obs, _, term, trunc, _ = env.step(policy.predict(obs)[0])
        done = term or trunc
    env.close()


def _agent(args: argparse.Namespace) -> tuple[Any, dict[str, Any]] | None:
    """The agent of ``--model`` or ``--agent`` (model, config), checked before any work."""
    if args.model is None and not args.agent:
        return None
    require("stable_baselines3", "--model/--agent", "train")
    from ..reach_training import load_reach_agent, shipped_reach_agent

    path = args.model if args.model is not None else shipped_reach_agent(args.robot)
    model, config = load_reach_agent(path)
    if config["robot"] != args.robot:
        raise InvalidInputError(
            f"--model {path}: trained on {config['robot']!r}, not --robot {args.robot!r}"
        )
    return model, config


def _robot(args: argparse.Namespace) -> tuple[str | RobotSpec, str, str]:
    """The robot to evaluate (a registered name, or the spec of ``--mjcf``), its backend and
    its name; checked before any work."""
    if args.mjcf is None:
        if args.site is not None or args.task is not None:
            raise InvalidInputError("--site and --task go with --mjcf")
        if args.robot not in ENV_IDS:
            raise InvalidInputError(f"unknown robot {args.robot!r}; known: {', '.join(ENV_IDS)}")
        return args.robot, args.backend, args.robot
    if args.model is not None or args.agent or args.video:
        raise InvalidInputError("--mjcf: --model, --agent and --video take a registered --robot")
    spec = load(args.mjcf, site=args.site, task=args.task).spec
    backend = "mujoco" if args.backend == "mujoco" else "chain"  # (a file has no closed form)
    return spec, backend, f"{spec.name} ({args.mjcf}, site {spec.site})"


def run(args: argparse.Namespace) -> int:
    """The ``evaluate`` subcommand: table, optional JSON, plot and videos. Returns 0."""
    with before_work():
        robot, backend, name = _robot(args)
        if args.video:
            _check_video(args.robot, args.backend)
        agent = _agent(args)
        if args.video:
            prepare_dir("--video", args.video)
    d = reach_defaults(robot)
    settings: dict[str, Any] = {}
    if agent is not None:
        from ..reach_training import reach_env_kwargs

        kw = reach_env_kwargs(agent[1])
        settings = {"tolerance": kw["tolerance"], "max_episode_steps": kw["max_episode_steps"]}
    bar = progress_bar(len(POLICIES) + (agent is not None), "evaluate", unit="policy")
    rows = []
    for m, a in POLICIES:
        rows.append(evaluate(robot, m, a, int(args.episodes), int(args.seed), backend, **settings))
        bar.update()
    tolerance, limit = d.tolerance, d.max_episode_steps
    if agent is not None:
        from ...envs.reach.evaluate import agent_episodes

        model, config = agent
        label = f"agent ({config['algo']}, {config['control']})"
        row, _ = agent_episodes(
            args.robot, model, label, kw, int(args.episodes), int(args.seed), args.backend
        )
        rows.append(row)
        bar.update()
        tolerance, limit = resolve_tolerance(args.robot, kw["tolerance"]), kw["max_episode_steps"]
    bar.close()
    title = (
        f"{name} ({backend}): {args.episodes} episodes, seed {args.seed}, "
        f"step {d.step_size}, tolerance {tolerance}, limit {limit} steps"
    )
    if agent is not None:
        title += (
            " (every row at the agent's tolerance and episode length; the scripted policies in "
            f"joint control, the agent in {kw['control']} control)"
        )
    print(title)
    print(evaluate_table(rows))
    if args.json_path:
        payload = {
            "robot": name,
            "backend": backend,
            "episodes": args.episodes,
            "seed": args.seed,
            "defaults": asdict(d),
            "tolerance": tolerance,
            "max_episode_steps": limit,
            "agent": None if agent is None else agent[1],
            "rows": [asdict(r) for r in rows],
        }
        atomic_write_json(args.json_path, payload)  # NaN (nothing solved) as null
    if args.plot:
        _plot(rows, args.plot, title)
    if args.video:
        _videos(args.robot, args.backend, int(args.seed), args.video)
    return 0
