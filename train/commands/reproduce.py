"""``jacobian-ik reproduce``: the paper's Tables 1-6 and Figures 1-4, next to its numbers.

The numbers come from :mod:`jacobian_ik.solvers.paper.reproduce`; this module prints them beside
the paper's (:mod:`jacobian_ik.solvers.paper.paper_data`), writes the JSON record and hands the
computed angles and trajectories to :func:`jacobian_ik.solvers.paper.figures.write_figures`.
"""

from __future__ import annotations

import argparse
import io
import time
from concurrent.futures import Future, ThreadPoolExecutor, as_completed
from contextlib import redirect_stdout
from pathlib import Path
from typing import Any

from ...models.atomic import atomic_write_json
from ...solvers.paper import reproduce as paper
from ...solvers.paper.paper_data import TABLE1, TABLE6, TABLES_234
from ..arguments import prepare_dir, require
from ..cli import REPRODUCE_OUT
from ..progress import progress_bar
from ..tables import format_table

__all__ = ["run"]

#: Tables 2-4: record key -> column title (the paper's value; "ours" and "delta" follow).
STATS_COLUMNS = {"e_max": "e_max", "e_mean": "e_mean", "sigma": "sigma", "pct_over_90": "% >90"}


# ---------------------------------------------------------------- Table 1
def _table1_cells(t1: dict, kind: str, idx: int, ms: list[int]) -> list[list[str]]:
    """Per method: ``formula 17|paper|counted`` at each m; then the counted Cholesky pinv."""
    rows = []
    for method in TABLE1:
        cells = [
            f"{t1[kind][method][m]}|{TABLE1[method][m][idx]}|{t1['counted'][method][m][idx]}"
            for m in ms
        ]
        rows.append([method, *cells])
    rows.append(["pinv (chol)", *(str(t1["counted"]["pinv_cholesky"][m][idx]) for m in ms)])
    return rows


def _print_table1(t1: dict) -> None:
    print("\nTable 1: operations to compute B (each cell: formula 17|paper|counted in our code)")
    ms = sorted(next(iter(t1["additions"].values())))
    header = ["method", *(f"m={m}" for m in ms)]
    for idx, kind in enumerate(("additions", "multiplications")):
        print(f"\n{kind}:")
        print(format_table(header, _table1_cells(t1, kind, idx, ms), "<" + ">" * len(ms)))
    print("pinv (chol): counted only; an O(m^3) Cholesky inverse")


def _table1_record(t1: dict) -> dict[str, Any]:
    """Table 1 as the JSON record keeps it: ``table1`` (formula 17) and ``table1_counted``."""
    return {
        "table1": {k: t1[k] for k in ("additions", "multiplications")},
        "table1_counted": {
            meth: {m: {"additions": v[0], "multiplications": v[1]} for m, v in d.items()}
            for meth, d in t1["counted"].items()
        },
    }


# ---------------------------------------------------------------- Tables 2-4
def _print_stats(table: int, rows: list[dict]) -> float:
    """Each statistic as paper, ours, delta; returns max |delta| over e_mean and sigma [deg]."""
    robot = paper.TABLE_ROBOT[table]
    print(f"\nTable {table}: eq 15 statistics, {robot}: each paper's value [deg, %], ours, delta")
    header = ["method"] + [c for title in STATS_COLUMNS.values() for c in (title, "ours", "delta")]
    cells, worst = [], 0.0
    for row in rows:
        ref = TABLES_234[table][row["method"]]
        line = [row["method"]]
        for k in STATS_COLUMNS:
            line += [f"{ref[k]:.1f}", f"{row[k]:.1f}", f"{row[k] - ref[k]:+.1f}"]
        cells.append(line)
        worst = max(worst, abs(row["e_mean"] - ref["e_mean"]), abs(row["sigma"] - ref["sigma"]))
    print(format_table(header, cells))
    print(f"max |delta| over means and sigmas: {worst:.2f} deg")
    return worst


def _print_descent(table: int, rows: list[dict]) -> None:
    robot = paper.TABLE_ROBOT[table]
    print(f"\nDescent check, {robot}: % of pairs (actual tiny step; prediction)")
    header = ["method", "ascends", "eq15>90", "task>90", "eq15 wrong", "task wrong"]
    keys = (
        "pct_ascending",
        "pct_eq15_over_90",
        "pct_task_angle_over_90",
        "pct_eq15_wrong",
        "pct_task_angle_wrong",
    )
    print(format_table(header, [[r["method"], *(f"{r[k]:.2f}" for k in keys)] for r in rows]))


# ---------------------------------------------------------------- Tables 5 and 6
def _print_table5(rows: list[dict]) -> None:
    print("\nTable 5: seconds for 10 000 B, one at a time and batched; ratio to pinv")
    header = ["m", "method", "seconds", "ratio", "paper ratio", "batched ms", "batched ratio"]
    cells = [
        [
            str(r["m"]),
            r["method"],
            f"{r['seconds']:.3f}",
            f"{r['ratio_to_pinv']:.2f}",
            f"{r['paper_ratio_to_pinv']:.2f}",
            f"{r['batched_seconds'] * 1e3:.2f}",
            f"{r['batched_ratio_to_pinv']:.2f}",
        ]
        for r in rows
    ]
    print(format_table(header, cells))


def _print_table6(rows: list[dict]) -> float:
    """Iterations as paper, ours, delta %; returns max |delta| [%]."""
    print("\nTable 6: iterations (paper, ours, delta %) and our seconds")
    header = ["task", "method", "paper", "ours", "delta %", "seconds", "status"]
    cells, worst = [], 0.0
    for r in rows:
        ref = TABLE6[r["task"]][r["method"]][0]
        delta = 100.0 * (r["iterations"] - ref) / ref
        worst = max(worst, abs(delta))
        cells.append(
            [
                str(r["task"]),
                r["method"],
                str(ref),
                str(r["iterations"]),
                f"{delta:+.2f}",
                f"{r['seconds']:.3f}",
                r["status"],
            ]
        )
    print(format_table(header, cells))
    return worst


# ---------------------------------------------------------------- the command
def _stats_job(table: int, seed: int) -> tuple[list[dict], list[dict], dict]:
    """Table 2, 3 or 4: its rows, its descent check and its eq 15 angles."""
    angles = paper.eq15_angles(table, paper.STATS_READINGS[table], seed)
    rows = paper.stats_table(table, seed=seed, angles=angles)
    return rows, paper.descent_study(table, seed=seed), angles


def _computed(tables: set[int], seed: int, bar: Any, result: dict[str, Any]) -> dict[int, Any]:
    """Tables 2-4 (with their descent checks) and Table 6, computed on two threads (numpy's
    array loops release the GIL: 1.7x on this 2-core machine) and each printed as soon as it
    is done. Table 5 is not among them: it times calls and runs alone; nor are the figures
    (matplotlib holds the GIL: on a third thread they only slowed the tables)."""
    jobs: dict[Future, int] = {}
    with ThreadPoolExecutor(max_workers=2) as pool:
        for t in (3, 4, 2):  # the two large tables first
            if t in tables:
                jobs[pool.submit(_stats_job, t, seed)] = t
        if 6 in tables:
            jobs[pool.submit(paper.table6)] = 6
        done: dict[int, Any] = {}
        for job in as_completed(jobs):
            t = jobs[job]
            done[t] = job.result()
            _emit(bar, _print_done, t, done[t], result)
            bar.update()
        return done


def _print_done(table: int, done: Any, result: dict[str, Any]) -> None:
    """Print Table ``table`` (2-4 with its descent check, or 6) and record it in ``result``."""
    if table == 6:
        result["table6"] = done[0]
        _print_table6(result["table6"])
    else:
        _print_stats_tables({table: done}, result)


def _emit(bar: Any, fn: Any, *args: Any) -> None:
    """Run the printer ``fn(*args)`` and show its output above the progress bar at once
    (``tqdm.write``: stdout and stderr share a terminal)."""
    buffer = io.StringIO()
    with redirect_stdout(buffer):
        fn(*args)
    text = buffer.getvalue().rstrip("\n")
    if text:
        bar.write(text)


def _print_stats_tables(done: dict, result: dict[str, Any]) -> None:
    """Tables 2-4 and their descent checks, printed and recorded in ``result``."""
    for t in (2, 3, 4):
        if t in done:
            rows, descent, _ = done[t]
            _print_stats(t, rows)
            result[f"table{t}"] = rows
            _print_descent(t, descent)
            result.setdefault("descent", {})[paper.TABLE_ROBOT[t]] = descent


def _figures(out: Path, seed: int, done: dict[int, Any]) -> list[Path]:
    """Figs 1-4 from Table 3's angles and Table 6's trajectories (computed here if those
    tables were not asked for); returns the files written."""
    from ...solvers.paper.figures import write_figures

    if 3 in done:
        angles = done[3][2]
    else:
        angles = paper.eq15_angles(3, paper.STATS_READINGS[3], seed)
    paths = done[6][1] if 6 in done else paper.table6()[1]
    return write_figures(out, angles=angles, paths=paths)


def _figures_dir(args: argparse.Namespace) -> Path | None:
    """Where the figures go (None with ``--no-figures``), checked before any work."""
    if args.no_figures:
        return None
    require("matplotlib", "the figures (use --no-figures to skip them)", "plot")
    return prepare_dir("--out", args.out or REPRODUCE_OUT)


def run(args: argparse.Namespace) -> int:
    """The ``reproduce`` subcommand: print each table as it is done, write the figures and the
    JSON. Returns 0."""
    out = _figures_dir(args)
    t_start = time.perf_counter()
    tables = set(args.table or range(1, 7))
    result: dict[str, Any] = {}
    with progress_bar(len(tables) + (out is not None), "reproduce", unit="part") as bar:
        if 1 in tables:
            t1 = paper.table1()
            _emit(bar, _print_table1, t1)
            result.update(_table1_record(t1))
            bar.update()
        if 5 in tables:  # timed alone, before the threads start
            result["table5"] = paper.table5(seed=args.seed)
            _emit(bar, _print_table5, result["table5"])
            bar.update()
        done = _computed(tables, args.seed, bar, result)
        if out is not None:
            written = _figures(out, args.seed, done)
            bar.update()
            bar.write(f"\nfigures: {', '.join(str(p) for p in written)}")
    result = {key: result[key] for key in sorted(result, key=_RECORD_ORDER.index)}
    if "descent" in result:  # (its robots in table order, whichever table finished first)
        order = [paper.TABLE_ROBOT[t] for t in (2, 3, 4)]
        result["descent"] = {r: result["descent"][r] for r in order if r in result["descent"]}
    result["seconds"] = time.perf_counter() - t_start
    result["readings"] = paper.default_readings()
    if args.json_path:
        atomic_write_json(args.json_path, result, default=float)
        print(f"wrote {args.json_path}")
    print(f"\nreproduce took {result['seconds']:.1f} s")
    return 0


#: The JSON record's keys in the order they were written before tables printed as they came.
_RECORD_ORDER = ("table1", "table1_counted", "table2", "descent", "table3", "table4", "table5",
                 "table6")  # fmt: skip
