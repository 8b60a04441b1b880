"""The universal gate beside each robot's own, and on arms it never saw (the README's table).

Not a test. Run (after ``jacobian-ik sweep --pool universal --seeds 5 --out DIR``, ``distill`` and
``ship``)::

    python benchmarks/universal_gate.py --sweep DIR/universal --out docs/universal_gate.json

One fresh run on test tasks used for nothing else (task ``i`` = ``reset(seed=4_500_000 + i)``, in
:data:`jacobian_ik.train.splits.REPORT_TEST` and above every range an earlier report used), on
every arm of :data:`jacobian_ik.train.pools.UNIVERSAL_POOL`: the paper's four robots, the example
arms the gate was trained on, and the held-out arms. Every arm gets the rows of
``evaluate-selector`` (:func:`jacobian_ik.train.selector.evaluate_selector`, the same tasks for
every policy):

* ``agent`` / ``distilled``: the robot's own shipped agent and its tree (the paper's robots);
* ``universal`` / ``universal_distilled``: the shipped universal gate and its tree;
* ``universal_seeds`` / ``universal_seeds_distilled``: the five training seeds of the sweep and
  their trees, pooled, with 95 % intervals over seeds and tasks;
* the oracle, the search and the baselines.

Each agent row's ``paired`` holds its task-by-task difference with the transpose and with the
oracle (success and iterations, 95 % bootstrap intervals). The JSON is written atomically.
"""

from __future__ import annotations

import argparse
import json
import time
from dataclasses import asdict
from pathlib import Path
from typing import Any

from jacobian_ik.models.atomic import atomic_write_json
from jacobian_ik.train.loading import arm_models, distilled_gates
from jacobian_ik.train.pools import UNIVERSAL_POOL, Arm
from jacobian_ik.train.rollout import load_model
from jacobian_ik.train.runs import package_version, single_threaded
from jacobian_ik.train.selector import (
    AgentRows,
    evaluate_selector,
    shipped_model,
    universal_model,
)
from jacobian_ik.train.splits import REPORT_TEST

#: First test seed of this report (inside REPORT_TEST, above the per-robot report's 4 000 000 on).
FIRST_SEED = 4_500_000


def _arm_rows(arm: Arm, seeds: list[Path], episodes: int, beam: int) -> list[dict[str, Any]]:
    """Every row on one arm."""
    source = arm.source
    where = {"site": arm.site, "task": arm.task, "backend": None}
    universal = universal_model()
    if universal is None:
        raise SystemExit("no universal gate shipped (train/agents/universal/)")
    u_models, u_config, _ = arm_models([universal], source, where, "the universal gate")
    s_models, _, _ = arm_models(seeds, source, where, "a seed")
    kwargs = u_config.get("env_kwargs", {})
    beside = [
        AgentRows("universal", u_models, kwargs, distilled_gates([universal])),
        AgentRows("universal_seeds", s_models, kwargs, distilled_gates(seeds)),
    ]
    own, own_tree = None, None
    if not arm.is_file:  # a paper robot: its own shipped agent and tree
        path = shipped_model(arm.robot)
        own, _ = load_model(path)
        own_tree = distilled_gates([path])
    rows = evaluate_selector(
        source,
        own,
        episodes,
        FIRST_SEED,
        {},
        beam=beam,
        distilled=own_tree,
        site=arm.site,
        task=arm.task,
        beside=beside,
    )
    return [asdict(row) for row in rows]


def _cell(row: dict[str, Any]) -> str:
    text = f"{100 * row['success']:.1f}, {row['mean_iterations']:.1f}"
    if row.get("success_ci"):
        low, high = row["success_ci"]
        text = f"{100 * row['success']:.1f} [{100 * low:.1f}–{100 * high:.1f}], "
        text += f"{row['mean_iterations']:.1f}"
    return text


def markdown(report: dict[str, Any]) -> str:
    """The table of the README: a column per arm, a row per policy."""
    arms = list(report["arms"])
    names: list[str] = []
    for data in report["arms"].values():
        names += [r["policy"] for r in data["rows"] if r["policy"] not in names]
    held = set(report["held_out"])
    header = [f"{a} (held out)" if a in held else a for a in arms]
    lines = ["| policy | " + " | ".join(header) + " |", "|---" * (len(arms) + 1) + "|"]
    for name in names:
        cells = []
        for arm in arms:
            row = {r["policy"]: r for r in report["arms"][arm]["rows"]}.get(name)
            cells.append("–" if row is None else _cell(row))
        lines.append(f"| `{name}` | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def targets(report: dict[str, Any]) -> list[dict[str, Any]]:
    """The issue's targets, arm by arm: on a held-out arm the universal gate and its tree against
    the transpose (the lower end of the paired difference's interval >= 0) and the oracle (as
    many solved, fewer mean iterations); on a paper robot the universal gate within 1 point of
    the robot's own agent's success and within 5 % of its iterations."""
    out = []
    for name, data in report["arms"].items():
        rows = {r["policy"]: r for r in data["rows"]}
        if name in report["held_out"]:
            oracle = rows["oracle"]
            for policy in ("universal", "universal_distilled", "universal_seeds"):
                row = rows[policy]
                low = row["paired"]["transpose"]["success_diff_ci"][0]
                out.append({
                    "arm": name, "policy": policy,
                    "vs_transpose_success_ci_low": low, "met_transpose": low >= 0,
                    "vs_oracle_success": row["success"] - oracle["success"],
                    "vs_oracle_iterations": row["mean_iterations"] - oracle["mean_iterations"],
                    "met_oracle": row["success"] >= oracle["success"]
                    and row["mean_iterations"] < oracle["mean_iterations"],
                })  # fmt: skip
        elif "agent" in rows:
            own = rows["agent"]
            for policy in ("universal", "universal_seeds"):
                row = rows[policy]
                points = round(100 * (row["success"] - own["success"]), 9)  # whole tasks
                ratio = row["mean_iterations"] / own["mean_iterations"] - 1
                out.append({
                    "arm": name, "policy": policy, "success_points_vs_own": points,
                    "iterations_vs_own": ratio, "met": points >= -1 and ratio <= 0.05,
                })  # fmt: skip
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sweep", type=Path, default=None, help="DIR/universal of the sweep")
    parser.add_argument("--episodes", type=int, default=1000)
    parser.add_argument("--beam", type=int, default=64)
    parser.add_argument("--arms", nargs="+", default=None, help="arm names (default: all)")
    parser.add_argument("--out", type=Path, default=None, help="the JSON record")
    parser.add_argument(
        "--report",
        type=Path,
        default=None,
        help="print (and with --out rewrite) a saved record's table and targets; no run",
    )
    args = parser.parse_args()
    if args.report is not None:
        saved = json.loads(args.report.read_text())
        saved["targets"] = targets(saved)
        _show(saved, args.out)
        return
    if args.sweep is None:
        parser.error("--sweep DIR is required (or --report JSON)")
    REPORT_TEST.seeds(FIRST_SEED - REPORT_TEST.start + args.episodes, name="--episodes")
    single_threaded()
    seeds = sorted(args.sweep.glob("seed*/model.zip"))
    if not seeds:
        raise SystemExit(f"no seed*/model.zip in {args.sweep}")
    arms = [UNIVERSAL_POOL.arm(a) for a in args.arms] if args.arms else UNIVERSAL_POOL.arms
    report: dict[str, Any] = {
        "about": __doc__.splitlines()[0],
        "first_seed": FIRST_SEED,
        "episodes": args.episodes,
        "beam": args.beam,
        "held_out": [a.name for a in UNIVERSAL_POOL.held_out],
        "trained_on": [a.name for a in UNIVERSAL_POOL.train],
        "seeds": [p.parent.name for p in seeds],
        "version": package_version(),
        "arms": {},
    }
    for arm in arms:
        start = time.perf_counter()
        rows = _arm_rows(arm, seeds, args.episodes, args.beam)
        report["arms"][arm.name] = {"cli": arm.cli(), "rows": rows}
        print(f"{arm.name}: {time.perf_counter() - start:.0f} s", flush=True)
    report["targets"] = targets(report)
    _show(report, args.out)


def _show(report: dict[str, Any], out: Path | None) -> None:
    print(markdown(report))
    for item in report["targets"]:
        print(item)
    if out is not None:
        atomic_write_json(out, report)


if __name__ == "__main__":
    main()
