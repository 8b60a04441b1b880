"""Markdown tables of a ``benchmarks/real_arms.py --json FILE`` run (for the README and
docs/real-arms.md): ``python benchmarks/real_arms_report.py FILE``.

Prints (or with ``--fill`` writes into the README's and docs/real-arms.md's generated blocks)
one summary table (per arm and task: solved % with ``restarts=20`` and rtb's, the
alternating rounds' ratios to rtb as median (minimum), our time per solve on one thread), the
full table of every solver, and each target's verdict, all read from the file (nothing is
measured here).
"""

from __future__ import annotations

import argparse
import json
import re
from pathlib import Path
from typing import Any

#: The generated blocks (``<!-- TAG -->`` ... ``<!-- /TAG -->``) of each page, and their part.
PAGES = {
    "README.md": {"REAL-ARMS-TABLE": "summary"},
    "docs/real-arms.md": {
        "REAL-ARMS-TABLE": "summary",
        "REAL-ARMS-FULL": "full",
        "REAL-ARMS-VERDICTS": "verdicts",
    },
}


def _row(arm: dict[str, Any], kind: str, solver: str) -> dict[str, Any] | None:
    for row in arm["rows"]:
        if row["kind"] == kind and row["solver"] == solver and row["status"] == "ok":
            return row
    return None


def _ratio(summary: dict[str, Any], key: str) -> str:
    part = summary.get(key)
    return "–" if part is None else f"{part['median']:.1f}× ({part['min']:.1f}×)"


def _head(*cells: str) -> list[str]:
    """A markdown table's header and separator lines."""
    return ["| " + " | ".join(cells) + " |", "|" + "---|" * len(cells)]


def summary(data: dict[str, Any]) -> list[str]:
    """The summary table: one row per arm and task."""
    lines = _head(
        "arm (joints)", "task", "ours, restarts=20: solved %", "rtb ik_LM: solved %",
        "two threads / rtb", "one thread / rtb", "ours, one thread, per solve",
    )  # fmt: skip
    for arm in data["results"]:
        for kind in ("pose", "position"):
            ours = _row(arm, kind, "ours, restarts=20")
            rtb = _row(arm, kind, "rtb ik_LM")
            rounds = (arm.get("rounds") or {}).get(kind) or {}
            s = rounds.get("summary", {})
            us = s.get("ours1_us_per_solve")
            lines.append(
                f"| {arm['arm']} ({arm['joints']}) | {kind} "
                f"| {ours['solved_pct']:.2f} | {rtb['solved_pct']:.2f} "
                f"| {_ratio(s, 'two_threads_vs_rtb')} | {_ratio(s, 'one_thread_vs_rtb')} "
                f"| {'–' if us is None else f'{us:.1f} µs'} |"
                if ours and rtb
                else f"| {arm['arm']} | {kind} | – | – | – | – | – |"
            )
    return lines


def full(data: dict[str, Any]) -> list[str]:
    """Every solver's row (the script's own table)."""
    lines = _head(
        "arm", "task", "solver", "tasks", "solved %", "mean µs", "p99 µs", "solves/s", "× rtb",
        "false", "outside", "mean it",
    )  # fmt: skip
    for arm in data["results"]:
        for row in arm["rows"]:
            if row["status"] != "ok":
                continue
            p99 = "–" if row["p99_us"] is None else f"{row['p99_us']:,.0f}"
            lines.append(
                f"| {row['arm']} | {row['kind']} | {row['solver']} | {row['tasks']:,} "
                f"| {row['solved_pct']:.2f} | {row['mean_us']:,.1f} | {p99} "
                f"| {row['solves_per_s']:,.0f} | {row['ratio_rtb']:.2f} | {row['false_success']} "
                f"| {row['outside_limits']} | {row['mean_iter']:.1f} |"
            )
    return lines


def verdicts(data: dict[str, Any]) -> list[str]:
    """Each target's verdict per arm."""
    lines = _head("arm", "target", "verdict")
    for arm in data["results"]:
        for v in arm.get("verdicts", []):
            verdict = "met" if v["met"] else "**not met**"
            lines.append(f"| {arm['arm']} | {v['target']} | {verdict} |")
    return lines


def fill(data: dict[str, Any], root: Path) -> list[Path]:
    """Replace the generated blocks of :data:`PAGES` under ``root`` with this run's tables
    (each page written atomically); returns the pages written."""
    from jacobian_ik.models.atomic import atomic_write_text

    parts = {"summary": summary, "full": full, "verdicts": verdicts}
    written = []
    for name, blocks in PAGES.items():
        path = root / name
        text = path.read_text()
        for tag, part in blocks.items():
            body = f"<!-- {tag} -->\n" + "\n".join(parts[part](data)) + f"\n<!-- /{tag} -->"
            pattern = re.compile(rf"<!-- {tag} -->.*?<!-- /{tag} -->", re.S)
            text = pattern.sub(lambda _m, body=body: body, text, count=1)
        atomic_write_text(path, text)
        written.append(path)
    return written


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("json_path", type=Path, help="the JSON of a real_arms.py run")
    p.add_argument("--part", choices=("summary", "full", "verdicts", "all"), default="all")
    p.add_argument(
        "--fill", action="store_true", help="write the tables into README.md and docs/real-arms.md"
    )
    args = p.parse_args(argv)
    data = json.loads(args.json_path.read_text())
    if args.fill:
        for path in fill(data, Path(__file__).resolve().parents[1]):
            print(f"wrote {path}")
        return 0
    parts = {"summary": summary, "full": full, "verdicts": verdicts}
    chosen = parts if args.part == "all" else {args.part: parts[args.part]}
    for k, fn in enumerate(chosen.values()):
        if k:
            print()
        print("\n".join(fn(data)))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
