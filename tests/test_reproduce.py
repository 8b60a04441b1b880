"""`jacobian-ik reproduce`: every table and figure, compared with the paper within tolerances."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from jacobian_ik.solvers.paper.paper_data import STATS_ROWS, TABLE1, TABLE6, TABLES_234
from jacobian_ik.train.cli import main

#: The whole module is slow (a full reproduction / three trainings); `-m "not slow"` skips it.
pytestmark = pytest.mark.slow

#: Tolerances as tight as achieved (seed 0; every computation is deterministic). Means and sigmas
#: [deg]: worst 0.97. e_max [deg] is the extreme of a sample, per table: worst 7.02 (Table 2,
#: modified L-M), 0.40, 1.06. % > 90 [points]: worst 1.81 outside the two misprinted cells.
STATS_TOL = 1.0
EMAX_TOL = {2: 7.5, 3: 0.5, 4: 1.1}
PCT_TOL = 2.0
#: The paper's misprinted % > 90 cells (README, "Typos"): a misplaced decimal point, so ours is
#: checked against ten times the printed value.
MISPRINTED = {(2, "2nd approx. a2"), (4, "1st approx. a2")}
#: Iterations [%] of Table 6: Tasks 1-2 exactly, Task 3 within 0.5 % (worst -0.45 %).
ITER_TOL = {1: 0.0, 2: 0.0, 3: 0.5}


@pytest.fixture(scope="module")
def reproduced(tmp_path_factory):
    out = tmp_path_factory.mktemp("reproduce")
    path = out / "out.json"
    assert main(["reproduce", "--json", str(path), "--out", str(out / "figs")]) == 0
    return json.loads(path.read_text()), out / "figs"


def test_table1_equals_the_paper(reproduced) -> None:
    """Table 1 (formula 17) equals the paper's Table 1 in every cell."""
    data, _ = reproduced
    for method, cells in TABLE1.items():
        for m, (adds, muls) in cells.items():
            assert data["table1"]["additions"][method][str(m)] == adds
            assert data["table1"]["multiplications"][method][str(m)] == muls


@pytest.mark.parametrize("table", [2, 3, 4])
def test_tables_2_to_4_match_the_paper(reproduced, table: int) -> None:
    """Every row's mean and sigma is within 1 deg of the paper, e_max and % > 90 within their
    tolerances (the two misprinted cells at ten times the printed value); labels are the paper's."""
    data, _ = reproduced
    rows = {r["method"]: r for r in data[f"table{table}"]}
    assert list(rows) == [label for label, _, _ in STATS_ROWS]
    for label, paper in TABLES_234[table].items():
        ours = rows[label]
        for key in ("e_mean", "sigma"):
            assert abs(ours[key] - paper[key]) <= STATS_TOL, (label, key)
        assert abs(ours["e_max"] - paper["e_max"]) <= EMAX_TOL[table], (label, "e_max")
        printed = paper["pct_over_90"] * (10 if (table, label) in MISPRINTED else 1)
        assert abs(ours["pct_over_90"] - printed) <= PCT_TOL, (label, "pct_over_90")


def test_table5_reports_ratios(reproduced) -> None:
    """Table 5 has positive seconds for every method and m = 3..6, and each ratio to pinv is the
    quotient of the reported seconds."""
    data, _ = reproduced
    rows = data["table5"]
    assert {(r["method"], r["m"]) for r in rows} == {
        (meth, m)
        for meth in ("pinv", "transpose", "mlm", "approx1", "approx2")
        for m in (3, 4, 5, 6)
    }
    pinv = {r["m"]: r for r in rows if r["method"] == "pinv"}
    for r in rows:
        assert r["seconds"] > 0 and r["batched_seconds"] > 0
        assert r["ratio_to_pinv"] == pytest.approx(r["seconds"] / pinv[r["m"]]["seconds"])
        assert r["batched_ratio_to_pinv"] == pytest.approx(
            r["batched_seconds"] / pinv[r["m"]]["batched_seconds"]
        )


def test_table6_iterations_match_the_paper(reproduced) -> None:
    """Table 6 iterations equal the paper's on Tasks 1-2 and are within 0.5 % on Task 3, all
    converged."""
    data, _ = reproduced
    assert len(data["table6"]) == 15
    for row in data["table6"]:
        paper = TABLE6[row["task"]][row["method"]][0]
        assert row["status"] == "converged"
        assert abs(row["iterations"] - paper) / paper * 100 <= ITER_TOL[row["task"]], row


def test_table6_on_the_kernel_counts_as_the_numpy_loop(reproduced) -> None:
    """The compiled kernel (the default engine) counts Tasks 2 and 3 exactly as the numpy
    reference loop does, every method (Task 1 is Task 2's arm, 2.5x longer)."""
    from jacobian_ik.solvers.paper.reproduce import TASK_READINGS, table6

    data, _ = reproduced
    ref, _ = table6({t: TASK_READINGS[t] for t in (2, 3)}, engine="numpy")
    ours = {(r["task"], r["method"]): r for r in data["table6"]}
    assert len(ref) == 10
    for row in ref:
        assert ours[row["task"], row["method"]]["iterations"] == row["iterations"], row


def test_figures_are_written(reproduced) -> None:
    """Figs 1-4 exist as non-trivial PNG files."""
    _, figs = reproduced
    for k in range(1, 5):
        png = figs / f"fig{k}.png"
        assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and png.stat().st_size > 10_000


def test_solvers_neither_print_nor_parse_arguments() -> None:
    """No module of jacobian_ik.solvers imports argparse or calls print (the CLI does both)."""
    import ast
    from importlib import resources

    root = Path(str(resources.files("jacobian_ik.solvers")))
    offenders = []
    for path in root.rglob("*.py"):
        for node in ast.walk(ast.parse(path.read_text())):
            names = [a.name for a in node.names] if isinstance(node, ast.Import) else []
            if isinstance(node, ast.ImportFrom) and node.module:
                names = [node.module]
            calls_print = (
                isinstance(node, ast.Call)
                and isinstance(node.func, ast.Name)
                and node.func.id == "print"
            )
            if calls_print or "argparse" in names:
                offenders.append(f"{path.relative_to(root)}:{node.lineno}")
    assert offenders == []
