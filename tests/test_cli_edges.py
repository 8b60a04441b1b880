"""The edges of the command line: atomic outputs, outputs that cannot be written, bounds checked
at parse time, a Ray address that does not answer, and what the commands print.

Most cases call :func:`main` in-process with the work monkeypatched away or refused before it
starts; one case runs a subprocess under a file-size limit (``ulimit -f``).
"""

from __future__ import annotations

import ast
import contextlib
import io
import json
import resource
import socket
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from jacobian_ik.models import ROBOTS, load
from jacobian_ik.models.atomic import atomic_path, atomic_write_json, atomic_write_text
from jacobian_ik.train.arguments import MAX_N_ENVS, MAX_TASK_DIM, writable_dir, writable_file
from jacobian_ik.train.cli import main

ROOT = Path(__file__).resolve().parents[1]


def _main(argv: list[str]) -> tuple[int, str, str]:
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        code = main(argv)
    return code, out.getvalue(), err.getvalue()


def _usage(argv: list[str], word: str) -> None:
    """``argv`` exits 2 with one line naming ``word`` and prints nothing on stdout."""
    code, out, err = _main(argv)
    assert (code, out, len(err.splitlines())) == (2, "", 1), err
    assert err.startswith(f"jacobian-ik {argv[0]}: error: ") and word in err, err


# ---------------------------------------------------------------- F5: atomic outputs
def _limited(limit: int):
    """A ``preexec_fn`` that caps the size of any file the child writes (``ulimit -f``)."""
    return lambda: resource.setrlimit(resource.RLIMIT_FSIZE, (limit, limit))


def test_a_write_that_fails_midway_keeps_the_previous_file(tmp_path) -> None:
    """`ulimit -f 2; reproduce --table 1 --no-figures --json t1.json` over a complete t1.json:
    exit 1, and t1.json is the previous file byte for byte, with no temporary file left."""
    argv = [sys.executable, "-m", "jacobian_ik.train.cli", "reproduce", "--table", "1"]
    argv += ["--no-figures", "--json", "t1.json"]
    first = subprocess.run(argv, cwd=tmp_path, capture_output=True, text=True, timeout=300)
    assert first.returncode == 0, first.stderr
    before = (tmp_path / "t1.json").read_bytes()
    assert len(before) > 2048  # larger than the limit below
    second = subprocess.run(
        argv, cwd=tmp_path, capture_output=True, text=True, timeout=300, preexec_fn=_limited(2048)
    )
    assert second.returncode == 1 and "File too large" in second.stderr
    assert (tmp_path / "t1.json").read_bytes() == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["t1.json"]


def test_atomic_path_failure_leaves_target_and_no_temporary(tmp_path) -> None:
    """A writer that raises halfway inside atomic_path: the old file is unchanged, no temporary
    remains; a writer that finishes replaces it, keeping its permission bits."""
    target = tmp_path / "out.json"
    target.write_text("old")
    target.chmod(0o640)
    with pytest.raises(RuntimeError), atomic_path(target) as tmp:
        tmp.write_text("half")
        raise RuntimeError("disk full")
    assert target.read_text() == "old" and list(tmp_path.iterdir()) == [target]
    atomic_write_text(target, "new")
    assert target.read_text() == "new" and list(tmp_path.iterdir()) == [target]
    assert target.stat().st_mode & 0o777 == 0o640


def test_atomic_path_keeps_the_suffix_and_writes_through_a_symlink(tmp_path) -> None:
    """The temporary file has the target's suffix (np.savez would append ``.npz`` otherwise)
    and a symlinked target is replaced where the link points, the link kept."""
    real = tmp_path / "real.npz"
    link = tmp_path / "link.npz"
    link.symlink_to(real)
    with atomic_path(link) as tmp:
        assert tmp.suffix == ".npz" and tmp.parent == tmp_path
        np.savez(tmp, a=np.arange(3))
    assert link.is_symlink() and np.load(real)["a"].tolist() == [0, 1, 2]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["link.npz", "real.npz"]


def test_json_is_standard_nan_as_null(tmp_path) -> None:
    """atomic_write_json writes NaN and inf as null and NumPy values as plain JSON."""
    path = tmp_path / "x.json"
    atomic_write_json(path, {"a": float("nan"), "b": np.float64(np.inf), "c": np.arange(2)})

    def refuse(name: str) -> None:
        raise AssertionError(f"non-standard JSON constant {name}")

    assert json.loads(path.read_text(), parse_constant=refuse) == {"a": None, "b": None,
                                                                    "c": [0, 1]}  # fmt: skip


def test_evaluate_json_writes_null_when_nothing_is_solved(tmp_path, monkeypatch) -> None:
    """`evaluate --json` when a policy solves nothing (mean steps NaN): standard JSON, null."""
    import jacobian_ik.train.commands.evaluate as command
    from jacobian_ik.envs.reach.evaluate import EvalRow

    def nothing_solved(robot, method, alpha, episodes, seed, backend, **kw) -> EvalRow:
        nan = float("nan")
        return EvalRow(method, 0.0, nan, nan, 1.0, 1.0)

    monkeypatch.setattr(command, "evaluate", nothing_solved)
    path = tmp_path / "e.json"
    code, _, err = _main(["evaluate", "--episodes", "1", "--json", str(path)])
    assert code == 0, err

    def refuse(name: str) -> None:
        raise AssertionError(f"non-standard JSON constant {name}")

    rows = json.loads(path.read_text(), parse_constant=refuse)["rows"]
    assert rows and all(r["mean_steps"] is None for r in rows)


def test_figures_are_written_atomically_in_the_named_format(tmp_path) -> None:
    """save_figure writes a PNG for a .png or suffix-less name and a PDF for .pdf (the format
    of the name as given, not of the temporary file's), leaving no temporary file."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from jacobian_ik.train.tables import save_figure

    for name, magic in (("a.png", b"\x89PNG"), ("b", b"\x89PNG"), ("c.pdf", b"%PDF")):
        fig, axes = plt.subplots(1, 2)
        save_figure(fig, axes, "title", str(tmp_path / name), dpi=20)
        assert (tmp_path / name).read_bytes().startswith(magic)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a.png", "b", "c.pdf"]


#: Methods that write a file (``shutil``'s copies are matched apart: ``dict.copy`` is no write).
_WRITER_ATTRS = {"write_text", "write_bytes", "savefig", "save", "savez", "savez_compressed",
                 "dump", "to_csv"}  # fmt: skip
_COPIES = {"copy", "copy2", "copyfile"}
_FOLDERS = ("models", "solvers", "envs", "train", "benchmarks")


def _name(func: ast.expr) -> str:
    return getattr(func, "id", getattr(func, "attr", ""))


def _writes(node: ast.Call) -> bool:
    """Whether a call writes a file: a writer method, shutil's copies, open/ZipFile to write."""
    func = node.func
    if isinstance(func, ast.Attribute) and func.attr in _COPIES:
        return _name(func.value) == "shutil"
    if isinstance(func, ast.Attribute) and func.attr in _WRITER_ATTRS:
        return True
    modes = list(node.args[1:2]) + [k.value for k in node.keywords if k.arg == "mode"]
    texts = [str(m.value) for m in modes if isinstance(m, ast.Constant)]
    return _name(func) in ("open", "ZipFile") and any(set(t) & set("wax+") for t in texts)


def _atomic_with(node: ast.AST) -> bool:
    return isinstance(node, ast.With) and any(
        isinstance(item.context_expr, ast.Call)
        and _name(item.context_expr.func).startswith("atomic")
        for item in node.items
    )


def _raw_writes(tree: ast.AST, inside: bool = False) -> list[int]:
    """Lines of writer calls that are not inside a ``with atomic_...(...)`` block."""
    found = []
    for child in ast.iter_child_nodes(tree):
        deeper = inside or _atomic_with(child)
        if isinstance(child, ast.Call) and not deeper and _writes(child):
            found.append(child.lineno)
        found += _raw_writes(child, deeper)
    return found


def test_every_writer_goes_through_the_atomic_helper() -> None:
    """No source file of the package or its benchmarks writes a file in place: every
    write_text, savefig, save, savez, json.dump, shutil.copy, open(..., "w") and
    ZipFile(..., "w") is inside a ``with atomic_...`` block of jacobian_ik.models.atomic."""
    raw = []
    for folder in _FOLDERS:
        for path in sorted((ROOT / folder).rglob("*.py")):
            if path == ROOT / "models" / "atomic.py":
                continue
            for line in _raw_writes(ast.parse(path.read_text(), str(path))):
                raw.append(f"{path.relative_to(ROOT)}:{line}")
    assert raw == []


def test_the_writer_scan_finds_raw_writes() -> None:
    """The scan above flags each kind of in-place write and accepts the atomic block."""
    source = (
        "p.write_text('x')\nfig.savefig(p)\nmodel.save(p)\nnp.savez(p)\njson.dump(v, f)\n"
        "shutil.copy(a, b)\nopen(p, 'w')\nzipfile.ZipFile(p, 'w')\nopen(p)\nd.copy()\n"
        "with atomic_path(p) as t:\n    fig.savefig(t)\n"
    )
    assert _raw_writes(ast.parse(source)) == [1, 2, 3, 4, 5, 6, 7, 8]


# ---------------------------------------------------------------- F14: unwritable outputs
@pytest.mark.parametrize(
    "argv, option",
    [
        (["train", "--out", "/proc/nonexistent/run"], "--out"),
        (["train-reach", "--out", "/proc/nonexistent/run"], "--out"),
        (["sweep", "--out", "/proc/nonexistent/sweep"], "--out"),
        (["reproduce", "--table", "1", "--out", "/proc/nonexistent"], "--out"),
        (["evaluate", "--video", "/proc/nonexistent/videos"], "--video"),
        (["evaluate", "--json", "/dev/full"], "--json"),
        (["evaluate", "--json", "/proc/e.json"], "--json"),
        (["evaluate-selector", "--json", "/sys/s.json"], "--json"),
        (["reproduce", "--json", "/proc/r.json"], "--json"),
    ],
)
def test_unwritable_output_is_refused_before_any_work(argv, option) -> None:
    """An output under /proc or /sys, or /dev/full (writable by os.access as root, failing at
    the write): exit 2 naming the option, before any work (nothing on stdout)."""
    _usage(argv, option)


def test_writability_probe_leaves_nothing(tmp_path) -> None:
    """Checking an output file or directory creates and removes its probe: nothing is left."""
    assert writable_file(str(tmp_path / "x.json")) and writable_dir(str(tmp_path / "a" / "b"))
    assert list(tmp_path.iterdir()) == []


# ---------------------------------------------------------------- F15: bounds at parse time
@pytest.mark.parametrize("value", ["99999999999999999999999", "1000000", "7", "0", "-1"])
def test_methods_m_is_bounded_by_the_task_dimensions(value) -> None:
    """`methods --m` outside 1 .. MAX_TASK_DIM: exit 2 at once, naming --m and the bound."""
    _usage(["methods", "--m", value], f"1 .. {MAX_TASK_DIM}")


def test_max_task_dim_is_the_largest_task_dimension() -> None:
    """MAX_TASK_DIM is the largest m of the registered robots and the MJCF pose task, and
    `methods --m MAX_TASK_DIM` runs."""
    ms = [load(name).m for name in ROBOTS]
    ms.append(load(ROOT / "models" / "examples" / "arm7.xml", task="pose").m)
    assert max(ms) == MAX_TASK_DIM
    code, out, _ = _main(["methods", "--m", str(MAX_TASK_DIM)])
    assert code == 0 and f"m = {MAX_TASK_DIM}" in out


@pytest.mark.parametrize("command", ["train", "sweep"])
def test_n_envs_is_named_with_its_bound(command) -> None:
    """`--n-envs 100000000000`: exit 2 naming --n-envs and its bound (not the seed)."""
    _usage([command, "--n-envs", "100000000000"], f"--n-envs: must be in 1 .. {MAX_N_ENVS}")


def test_a_value_error_of_a_check_before_the_work_exits_2(monkeypatch) -> None:
    """A ValueError raised by a library check of the arguments, before the work: exit 2."""
    import jacobian_ik.train.commands.train as command

    def refuse(config) -> None:
        raise ValueError("`step` is too large for this robot")

    monkeypatch.setattr(command, "_check_env", refuse)
    _usage(["train", "--out", "/nonexistent-never-created"], "`step`")
    assert not Path("/nonexistent-never-created").exists()


# ---------------------------------------------------------------- F17
@pytest.mark.parametrize("methods", ["", ",", "mlm,", "mlm,mlm", "mlm,foo"])
def test_train_refuses_empty_or_unknown_methods(methods) -> None:
    """`train --methods ''` (and an empty, repeated or unknown name): exit 2 naming --methods."""
    _usage(["train", "--methods", methods], "--methods")


def test_sweep_refuses_an_address_where_no_cluster_answers(tmp_path) -> None:
    """`sweep --address 127.0.0.1:PORT` with nothing listening there, or a malformed address:
    exit 2 naming --address, before Ray starts; --out is not created."""
    with socket.socket() as s:  # a port that was free a moment ago
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    for address in (f"127.0.0.1:{port}", "localhost", "host:port"):
        _usage(["sweep", "--out", str(tmp_path / "s"), "--address", address], "--address")
    assert list(tmp_path.iterdir()) == []


def test_check_address_accepts_a_listening_port() -> None:
    """check_address passes where a server listens (and for auto / no address)."""
    from jacobian_ik.train.grid import check_address

    with socket.socket() as server:
        server.bind(("127.0.0.1", 0))
        server.listen()
        check_address(f"127.0.0.1:{server.getsockname()[1]}", timeout=5.0)
        check_address(f"ray://127.0.0.1:{server.getsockname()[1]}", timeout=5.0)
    check_address(None)
    check_address("auto")


# ---------------------------------------------------------------- N8, N4: what is printed
def test_fk_refuses_a_joint_past_its_limit() -> None:
    """`fk puma 0 0 0 0 900`: exit 2 naming joint 5 and its limits; --no-limits evaluates it."""
    _usage(["fk", "puma", "0", "0", "0", "0", "900"], "joint 5")
    _usage(["jacobian", "puma", "0", "0", "0", "0", "900"], "[-266, 266] deg")
    code, out, _ = _main(["fk", "puma", "0", "0", "0", "0", "900", "--no-limits"])
    assert code == 0 and "900 deg" in out
    assert _main(["fk", "puma", "0", "0", "0", "0", "266"])[0] == 0  # at the limit


def test_distill_rules_name_the_methods() -> None:
    """A distilled rule's action index is printed as the method it chooses."""
    from jacobian_ik.train.commands.distill import named_rule

    methods = ("transpose", "mlm")
    assert named_rule("log_err <= -3.2 and cos > 0.5 -> 1", methods).endswith("-> mlm")
    assert named_rule("always -> 0", methods) == "always -> transpose"


def test_distill_candidates_are_sorted_kept_first() -> None:
    """The candidates table is ordered as the kept tree is chosen (fewest mean iterations,
    then most solved, then fewest ops) and marks the first row kept."""
    from jacobian_ik.train.commands.distill import candidates_table

    base = {"feature_cost": 0, "depth": 1, "balanced": False, "refined": False}
    records = [
        {**base, "ops": 9, "success": 0.9, "mean_iterations": 30.0},
        {**base, "ops": 5, "success": 0.9, "mean_iterations": 20.0},
        {**base, "ops": 3, "success": 0.95, "mean_iterations": 20.0},
    ]
    rows = candidates_table(records).splitlines()[2:]
    assert [row.split()[4] for row in rows] == ["3", "5", "9"]
    assert rows[0].rstrip().endswith("kept") and "kept" not in rows[1] + rows[2]


def test_train_prints_the_kept_snapshots_validation() -> None:
    """`train` ends with the kept snapshot's step and validation success."""
    from jacobian_ik.train.commands.train import kept_line

    line = kept_line({"kept_timesteps": 5000, "success": 0.875, "mean_iterations": 41.25,
                      "episodes": 1000, "first_seed": 10_000})  # fmt: skip
    assert "5000" in line and "87.5 %" in line and "41.2" in line


def test_train_reach_prints_the_kept_snapshots_validation(tmp_path) -> None:
    """`train-reach` ends with the validation success of the snapshot EvalCallback kept (the
    best mean return, not the best success)."""
    from jacobian_ik.train.commands.train_reach import kept_line

    np.savez(
        tmp_path / "evaluations.npz",
        timesteps=np.array([100, 200]),
        results=np.array([[-5.0, -5.0], [-1.0, -1.0]]),
        successes=np.array([[1.0, 1.0], [0.0, 1.0]]),
    )
    assert "50.0 %" in kept_line(tmp_path)


def test_train_reach_help_states_the_registry_episode_lengths(capsys) -> None:
    """`train-reach --help` gives every robot's RL episode length as the registry has it."""
    from jacobian_ik.train.configs import episode_steps

    assert main(["train-reach", "--help"]) == 0
    text = " ".join(capsys.readouterr().out.split())
    for name in ROBOTS:
        assert f"{name} {episode_steps(name, None)}" in text


def test_gitignore_lists_the_main_jobs_outputs() -> None:
    """`.gitignore` ignores the README main job's outputs (run at the top of the checkout):
    figures/ and reproduce.json."""
    lines = (ROOT / ".gitignore").read_text().splitlines()
    assert "/figures/" in lines and "/reproduce.json" in lines


def test_a_closed_pipe_ends_the_command_quietly():
    """``jacobian-ik models | head``: the reader closing the pipe ends the command with 141
    (128 + SIGPIPE, as a shell reports a killed process) and nothing on stderr (a
    BrokenPipeError traceback before)."""
    import subprocess
    import sys

    proc = subprocess.Popen(
        [sys.executable, "-m", "jacobian_ik", "methods"],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
    )
    proc.stdout.close()
    err = proc.stderr.read().decode()
    proc.stderr.close()
    assert proc.wait(timeout=600) == 141 and err == ""
