"""``jacobian-ik evaluate-selector``: a trained selector vs every baseline on held-out tasks."""

from __future__ import annotations

import argparse
from dataclasses import asdict
from pathlib import Path
from typing import Any

from ...envs import SELECT_DEFAULTS
from ...models import InvalidInputError, JacobianIKError
from ...models.atomic import atomic_write_json
from ..arguments import before_work
from ..rollout import load_model
from ..selector import COMPARED, SelectorRow, evaluate_selector, shipped_model
from ..tables import format_table, save_figure

__all__ = ["distilled_gates", "model_paths", "run", "selected_models", "selector_table"]


def _ci(value: tuple[float, float] | None, scale: float, digits: int) -> str:
    return "" if value is None else f"{scale * value[0]:.{digits}f}-{scale * value[1]:.{digits}f}"


def selector_table(rows: list[SelectorRow]) -> str:
    """The rows as the fixed-width table ``evaluate-selector`` prints."""
    intervals = any(r.success_ci is not None for r in rows)
    header = [
        "policy",
        "success %",
        *(["95 % CI"] if intervals else []),
        "mean it",
        *(["95 % CI", "IQM it"] if intervals else []),
        "median it",
        "mean it (solved)",
        "ops/task",
        "ascending %",
        "mLM %",
        "decision ops",
    ]
    cells = [
        [
            r.policy + (f" ({r.seeds} seeds)" if r.seeds > 1 else ""),
            f"{100 * r.success:.1f}",
            *([_ci(r.success_ci, 100, 1)] if intervals else []),
            f"{r.mean_iterations:.1f}",
            *(
                [
                    _ci(r.mean_iterations_ci, 1, 1),
                    "" if r.iqm_iterations is None else f"{r.iqm_iterations:.1f}",
                ]
                if intervals
                else []
            ),
            f"{r.median_iterations:.0f}",
            f"{r.mean_iterations_solved:.1f}",
            f"{r.flops:.0f}",
            f"{100 * r.ascending:.2f}",
            f"{100 * r.mlm_share:.1f}",
            str(r.network_flops_per_step) if r.network_flops_per_step else "",
        ]
        for r in rows
    ]
    return format_table(header, cells)


def _summary(rows: list[SelectorRow]) -> str:
    """The agent (first row) against the best of :data:`COMPARED`."""
    best = [r for r in rows if r.policy in COMPARED]
    agent = rows[0]
    best_it = min(r.mean_iterations for r in best)
    best_ok = max(r.success for r in best)
    line = (
        f"agent vs best of {'/'.join(COMPARED)}: success "
        f"{100 * agent.success:.1f} % vs {100 * best_ok:.1f} %, mean iterations "
        f"{agent.mean_iterations:.1f} vs {best_it:.1f} "
        f"({100 * (agent.mean_iterations / best_it - 1):+.1f} %)"
    )
    if agent.compared_with is not None:
        line += (
            f"\npaired with {agent.compared_with} (seed x task pairs): only the agent solves "
            f"{agent.agent_only}, only {agent.compared_with} solves {agent.other_only}"
        )
    if agent.success_diff is not None and agent.success_diff_ci is not None:
        low, high = agent.success_diff_ci
        verdict = "better" if low > 0 else ("worse" if high < 0 else "no difference")
        line += (
            f"\nsuccess, agent minus {agent.compared_with} task by task: "
            f"{100 * agent.success_diff:+.1f} points [95 % CI {100 * low:+.1f}, "
            f"{100 * high:+.1f}]: {verdict}"
        )
    return line


def _plot(rows: list[SelectorRow], path: str, title: str) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    labels = [r.policy for r in rows]
    colors = ["tab:red" if r.policy == "agent" else "tab:blue" for r in rows]
    fig, axes = plt.subplots(1, 3, figsize=(13, 3.8))
    axes[0].bar(labels, [100 * r.success for r in rows], color=colors)
    axes[0].set_ylabel("success [%]")
    axes[1].bar(labels, [r.mean_iterations for r in rows], color=colors)
    axes[1].set_ylabel("mean iterations (failures = budget)")
    axes[2].bar(labels, [r.flops for r in rows], color=colors)
    axes[2].set_ylabel("operations per task")
    save_figure(fig, axes, title, path, dpi=110)


def model_paths(given: list[str] | None, robot: str) -> list[Path]:
    """The model files of ``--model``: files as given, a directory as its ``*/model.zip``
    (sorted), none given as the shipped model."""
    if not given:
        return [shipped_model(robot)]
    paths: list[Path] = []
    for item in given:
        path = Path(item)
        paths += sorted(path.glob("*/model.zip")) if path.is_dir() else [path]
    return list(dict.fromkeys(paths))


def _load(path: Path, robot: str) -> tuple[Any, dict[str, Any]]:
    try:
        model, config = load_model(path)
    except JacobianIKError:
        raise
    except Exception as exc:
        raise InvalidInputError(f"--model {path} cannot be loaded as an SB3 model: {exc}") from exc
    if config.get("robot", robot) != robot:
        raise InvalidInputError(
            f"the model at {path} was trained for {config['robot']!r}, not {robot!r}"
        )
    return model, config


def distilled_gates(paths: list[Path]) -> list[Any] | None:
    """The distilled gates beside the models (``distilled.json``), or None unless every model
    has one."""
    from ..distill import FILE_NAME, load_distilled

    files = [path.with_name(FILE_NAME) for path in paths]
    if not all(f.is_file() for f in files):
        return None
    return [load_distilled(f) for f in files]


def selected_models(args: argparse.Namespace) -> tuple[list[Any], dict[str, Any], list[Path]]:
    """The models of ``--model`` (default: the shipped one), the first one's config, paths."""
    if args.robot not in SELECT_DEFAULTS:
        raise InvalidInputError(
            f"unknown robot {args.robot!r}; known: {', '.join(SELECT_DEFAULTS)}"
        )
    paths = model_paths(args.model, args.robot)
    loaded = [_load(path, args.robot) for path in paths]
    kwargs = [config.get("env_kwargs", {}) for _, config in loaded]
    if any(k != kwargs[0] for k in kwargs):
        raise InvalidInputError("--model: the models were trained on different env options")
    return [model for model, _ in loaded], loaded[0][1], paths


def run(args: argparse.Namespace) -> int:
    """The ``evaluate-selector`` subcommand. Returns 0."""
    with before_work():
        models, config, paths = selected_models(args)
    env_kwargs = config.get("env_kwargs", {})
    rows = evaluate_selector(
        args.robot,
        models,
        int(args.episodes),
        int(args.seed),
        env_kwargs,
        beam=int(args.beam),
        distilled=distilled_gates(paths),
        progress=True,
    )
    path = paths[0] if len(paths) == 1 else f"{len(paths)} models ({paths[0].parent.parent})"
    d = SELECT_DEFAULTS[args.robot]
    title = (
        f"{args.robot}: {args.episodes} held-out tasks from seed {args.seed}, step h = "
        f"{env_kwargs.get('step', d.step)} (task space), tolerance {d.tolerance}, budget "
        f"{d.max_episode_steps}; model {path}"
    )
    print(title)
    print(selector_table(rows))
    print(f"\n{_summary(rows)}")
    if args.json_path:
        payload = {
            "robot": args.robot,
            "episodes": int(args.episodes),
            "seed": int(args.seed),
            "model": str(path),
            "models": [str(p) for p in paths],
            "config": config,
            "rows": [asdict(r) for r in rows],
        }
        atomic_write_json(args.json_path, payload)
    if args.plot:
        _plot(rows, args.plot, title)
    return 0
