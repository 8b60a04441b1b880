"""The reach baselines: the grid of ``train-reach`` runs on Ray Tune, its curves and its table.

    python benchmarks/reach_report.py --out runs/reach-grid            # train what is missing
    python benchmarks/reach_report.py --out runs/reach-grid --report   # figure, table, JSON only
    jacobian-ik ship runs/reach-grid --out train/agents                # ship the chosen agents

The grid is :data:`jacobian_ik.train.reach_grid.GRID` per robot (see that module). The report
writes ``docs/reach_curves.png`` (validation success vs environment steps, per robot; task-rl's
three seeds as their median with a min-max band) and ``docs/reach_grid.json``, and prints the
README's tables: the held-out success of every run (200 goals from
:data:`jacobian_ik.train.splits.REACH_TEST`, never used for a choice), task-rl as the median seed
with a 95 % bootstrap interval over seeds and goals. ``jacobian-ik ship`` copies, per robot, the
task-rl seed with the best *validation* success (``--out train/agents`` updates the shipped
ones).
"""

from __future__ import annotations

import argparse
import json
from dataclasses import asdict
from pathlib import Path

import numpy as np

from jacobian_ik.models.atomic import atomic_path, atomic_write_text
from jacobian_ik.train.reach_grid import GRID, GridRecord, run_reach_grid
from jacobian_ik.train.rollout import bootstrap_interval

ROBOTS = ["planar3", "planar4", "scara", "puma"]
ROOT = Path(__file__).resolve().parents[1]


def _load(out: Path) -> list[GridRecord]:
    return [GridRecord(**r) for r in json.loads((out / "grid.json").read_text())]


def _per_goal(record: GridRecord) -> np.ndarray | None:
    path = Path(record.path) / "test_goals.npy"
    return np.load(path) if path.is_file() else None


def table(records: list[GridRecord]) -> str:
    """Markdown tables: task-rl over seeds, and one row per other run."""
    lines = [
        "| robot | task-rl: median seed (seeds) [95 % CI] | joint-rl | task-ik | pinv | "
        "levenberg | transpose | mlm |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for robot in ROBOTS:
        runs = {r.run: r for r in records if r.robot == robot}
        if not runs:
            continue
        seeds = [runs[k] for k in ("task-rl-s0", "task-rl-s1", "task-rl-s2") if k in runs]
        success = [r.test_success or 0.0 for r in seeds]
        goals = [g for g in (_per_goal(r) for r in seeds) if g is not None]
        ci = ""
        if len(goals) == len(seeds) and seeds:
            # the selector's 95 % bootstrap: seeds and goals resampled independently
            low, high = bootstrap_interval(np.array(goals, dtype=float))
            ci = f" [{100 * low:.1f}, {100 * high:.1f}]"
        each = ", ".join(f"{100 * s:.1f}" for s in success)
        cells = [f"**{100 * float(np.median(success)):.1f} %** ({each}){ci}"]
        for key in ("joint-rl", "task-ik", "ctrl-pinv", "task-rl-s0", "ctrl-transpose", "ctrl-mlm"):
            r = runs.get(key)
            if r is None or r.test_success is None:
                cells.append("–")
                continue
            mean = r.test_mean_steps
            steps = "" if mean is None or not np.isfinite(mean) else f", {mean:.1f} steps"
            cells.append(f"{100 * r.test_success:.1f} %{steps}")
        lines.append(f"| {robot} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def figure(records: list[GridRecord], path: Path) -> None:
    """Validation success vs environment steps per robot."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, len(ROBOTS), figsize=(4 * len(ROBOTS), 3.4), sharey=True)
    for ax, robot in zip(axes, ROBOTS, strict=True):
        runs = {r.run: r for r in records if r.robot == robot and r.curve_steps}
        seeds = [runs[k] for k in ("task-rl-s0", "task-rl-s1", "task-rl-s2") if k in runs]
        if seeds:
            n = min(len(r.curve_steps or []) for r in seeds)
            steps = np.array((seeds[0].curve_steps or [])[:n])
            curves = np.array([(r.curve_success or [])[:n] for r in seeds])
            ax.plot(steps, np.median(curves, axis=0), label="task, rl tol. (median of 3)")
            ax.fill_between(steps, curves.min(axis=0), curves.max(axis=0), alpha=0.25)
        labels = (("joint-rl", "joint, rl tol. (200 goals)"), ("task-ik", "task, ik tol."))
        for key, label in labels:
            if key in runs:
                ax.plot(runs[key].curve_steps, runs[key].curve_success, label=label)
        ax.set_title(robot)
        ax.set_xlabel("environment steps")
        ax.set_ylim(-0.02, 1.02)
        ax.grid(alpha=0.3)
    axes[0].set_ylabel("validation success (50 goals unless noted)")
    axes[-1].legend(loc="lower right", fontsize=8)
    fig.tight_layout()
    with atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=110)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--out", type=Path, default=Path("runs/reach-grid"))
    parser.add_argument("--robots", nargs="+", default=ROBOTS, choices=ROBOTS)
    parser.add_argument("--timesteps", type=int, default=50_000)
    parser.add_argument("--report", action="store_true", help="report only, train nothing")
    args = parser.parse_args()
    if not args.report:
        run_reach_grid(args.robots, args.timesteps, args.out)
    records = _load(args.out)
    figure(records, ROOT / "docs" / "reach_curves.png")
    doc = {
        "grid": {k: [v[0], v[1], v[2]] for k, v in GRID.items()},
        "runs": [asdict(r) for r in records],
    }
    atomic_write_text(ROOT / "docs" / "reach_grid.json", json.dumps(doc, indent=2) + "\n")
    print(table(records))
    for r in records:
        print(
            f"{r.robot:8s} {r.run:15s} {r.status:6s} {r.seconds:6.0f} s  val {r.validation_success}"
            f"  test {r.test_success}"
        )


if __name__ == "__main__":
    main()
