"""``jacobian-ik evaluate-selector``: a trained selector vs every baseline on held-out tasks."""

from __future__ import annotations

import argparse
import json
from dataclasses import asdict
from pathlib import Path
from typing import Any

from ...envs import SELECT_DEFAULTS
from ...models import InvalidInputError, JacobianIKError
from ..selector import SelectorRow, evaluate_selector, load_model, shipped_model
from ..tables import format_table, save_figure

__all__ = ["run", "selector_table"]

#: The single-rule policies the agent is compared with in the summary line.
COMPARED = ("transpose", "mlm", "paper_gate", "safeguard")


def selector_table(rows: list[SelectorRow]) -> str:
    """The rows as the fixed-width table ``evaluate-selector`` prints."""
    header = [
        "policy",
        "success %",
        "mean it",
        "median it",
        "mean it (solved)",
        "ops/task",
        "ascending %",
        "mLM %",
    ]
    cells = [
        [
            r.policy,
            f"{100 * r.success:.1f}",
            f"{r.mean_iterations:.1f}",
            f"{r.median_iterations:.0f}",
            f"{r.mean_iterations_solved:.1f}",
            f"{r.flops:.0f}",
            f"{100 * r.ascending:.2f}",
            f"{100 * r.mlm_share:.1f}",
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
    return (
        f"agent vs best of {'/'.join(COMPARED)}: success "
        f"{100 * agent.success:.1f} % vs {100 * best_ok:.1f} %, mean iterations "
        f"{agent.mean_iterations:.1f} vs {best_it:.1f} "
        f"({100 * (agent.mean_iterations / best_it - 1):+.1f} %)"
    )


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


def _model(args: argparse.Namespace) -> tuple[Any, dict[str, Any], Path]:
    """The model of ``--model`` (default: the shipped one), its config and path."""
    if args.robot not in SELECT_DEFAULTS:
        raise InvalidInputError(
            f"unknown robot {args.robot!r}; known: {', '.join(SELECT_DEFAULTS)}"
        )
    path = Path(args.model) if args.model else shipped_model(args.robot)
    try:
        model, config = load_model(path)
    except JacobianIKError:
        raise
    except Exception as exc:
        raise InvalidInputError(f"--model {path} cannot be loaded as an SB3 model: {exc}") from exc
    if config.get("robot", args.robot) != args.robot:
        raise InvalidInputError(
            f"the model at {path} was trained for {config['robot']!r}, not {args.robot!r}"
        )
    return model, config, path


def run(args: argparse.Namespace) -> int:
    """The ``evaluate-selector`` subcommand. Returns 0."""
    model, config, path = _model(args)
    env_kwargs = config.get("env_kwargs", {})
    rows = evaluate_selector(args.robot, model, int(args.episodes), int(args.seed), env_kwargs)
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
            "config": config,
            "rows": [asdict(r) for r in rows],
        }
        Path(args.json_path).write_text(json.dumps(payload, indent=2))
    if args.plot:
        _plot(rows, args.plot, title)
    return 0
