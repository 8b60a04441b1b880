"""The command-line contract: usage errors exit 2, runtime failures 1, Ctrl-C 130; one line each.

Most cases run ``python -m jacobian_ik.train.cli`` in a subprocess (what a user sees, stdout and
stderr exactly); the hypothesis properties call :func:`main` in-process and let a valid value
reach only the parser, so no case does the command's work.
"""

from __future__ import annotations

import contextlib
import io
import os
import shutil
import subprocess
import sys
import zipfile
from pathlib import Path

import pytest
from hypothesis import given
from hypothesis import strategies as st

from jacobian_ik.models import example_arms
from jacobian_ik.models.jit import NOTICE
from jacobian_ik.train.arguments import (
    MAX_EVAL_EPISODES,
    MAX_N_ENVS,
    MAX_SEED,
    writable_dir,
    writable_file,
)
from jacobian_ik.train.cli import build_parser, main
from jacobian_ik.train.selector import shipped_model

#: Files every usage-error case finds in its working directory (and must leave alone).
#: (BADDATA lies in a run directory with a valid config.json, so its data entry is what is read.)
AFILE, NOTZIP, NODATA, BADDATA = "afile", "notzip.zip", "nodata.zip", "run/baddata.zip"
#: An arm of a file (``evaluate-selector --mjcf``), by its installed path.
UR5E = str(example_arms()["ur5e"])

#: (command line, a word the message must contain): every one is refused before any work.
USAGE_ERRORS: list[tuple[list[str], str]] = [
    (["models", "--bogus"], "--bogus"),
    (["fk", "puma", "1", "2", "3", "nan", "5"], "finite"),
    (["fk", "puma", "1", "2", "3", "4", "inf"], "finite"),
    (["fk", "puma", "1", "2", "x", "4", "5"], "'x'"),
    (["fk", "puma", "1", "2"], "5 joints"),
    (["fk", "pumma", "1", "2"], "pumma"),
    (["fk", "puma", "1", "2", "3", "4", "5", "--backend", "foo"], "foo"),
    (["fk", "scara", "1", "2", "0.1", "3", "--task", "xyz"], "xyz"),
    (["jacobian", "planar3", "-inf", "0", "0"], "finite"),
    (["reproduce", "--json", "nodir/r.json"], "nodir"),
    (["reproduce", "--json", f"{AFILE}/r.json"], AFILE),
    (["reproduce", "--json", "."], "directory"),
    (["reproduce", "--json", ""], "--json"),
    (["reproduce", "--out", f"{AFILE}/figs"], AFILE),
    (["reproduce", "--seed", "-1"], "--seed"),
    (["reproduce", "--table", "7"], "--table"),
    (["evaluate", "--episodes", "0"], "--episodes"),
    (["evaluate", "--seed", "-1"], "--seed"),
    (["evaluate", "--seed", str(MAX_SEED + 1)], "--seed"),
    (["evaluate", "--robot", "foo"], "foo"),
    (["evaluate", "--backend", "foo"], "foo"),
    (["evaluate", "--json", "nodir/e.json"], "nodir"),
    (["evaluate", "--plot", "e.txt"], "txt"),
    (["evaluate", "--video", f"{AFILE}/videos"], AFILE),
    (["train", "--eval-freq", "0"], "--eval-freq"),
    (["train", "--eval-episodes", "0"], "--eval-episodes"),
    (["train", "--timesteps", "0"], "--timesteps"),
    (["train", "--n-envs", "-2"], "--n-envs"),
    (["train", "--learning-rate", "0"], "--learning-rate"),
    (["train", "--learning-rate", "nan"], "--learning-rate"),
    (["sweep", "--learning-rate", "-1e-4"], "--learning-rate"),
    (["train", "--seed", "-1"], "--seed"),
    (["train", "--step", "nan"], "--step"),
    (["train", "--out", AFILE], AFILE),
    (["train", "--methods", "mlm,foo", "--out", "run"], "foo"),
    (["evaluate-selector", "--model", "missing.zip"], "missing.zip"),
    (["evaluate-selector", "--model", NOTZIP], "zip"),
    (["evaluate-selector", "--model", NODATA], "data"),
    (["evaluate-selector", "--model", BADDATA], "SB3"),
    (["evaluate-selector", "--robot", "scara", "--model", str(shipped_model("puma"))], "puma"),
    (["evaluate-selector", "--episodes", "0"], "--episodes"),
    (["evaluate-selector", "--seed", "-5"], "--seed"),
    (["evaluate-selector", "--json", "nodir/s.json"], "nodir"),
    (["evaluate-selector", "--plot", f"{AFILE}/s.png"], AFILE),
    (["evaluate-selector", "--model", "."], "model.zip"),
    (["evaluate-selector", "--beam", "-1"], "--beam"),
    (["evaluate-selector", "--mjcf", UR5E, "--robot", "puma"], "--mjcf"),
    (["evaluate-selector", "--robot", "puma", "--mjcf", UR5E], "--mjcf"),
    (["evaluate-selector", "--mjcf", "missing.xml"], "--mjcf"),
    (["evaluate-selector", "--mjcf", AFILE], "--mjcf"),
    (["evaluate-selector", "--mjcf", UR5E, "--site", "nope"], "--site"),
    (["evaluate-selector", "--mjcf", UR5E, "--task", "xyz"], "--task"),
    (["evaluate-selector", "--mjcf", UR5E, "--backend", "analytic"], "--backend"),
    (["evaluate-selector", "--site", "tool"], "--site"),
    (["evaluate-selector", "--robot", "puma", "--task", "pose"], "--task"),
    (["evaluate-selector", "--mjcf", UR5E, "--model", str(shipped_model("puma"))], "--model"),
    (["distill", "--tasks", "0"], "--tasks"),
    (["distill", "--rounds", "0"], "--rounds"),
    (["distill", "--validation-episodes", "-1"], "--validation-episodes"),
    (["distill", "--robot", "foo"], "foo"),
    (["distill", "--model", "missing.zip"], "missing.zip"),
    (["distill", "--robot", "scara", "--model", str(shipped_model("puma"))], "puma"),
    (["sweep", "--out", "s", "--seeds", "0"], "--seeds"),
    (["sweep", "--out", "s", "--robot", "nobot"], "nobot"),
    (["sweep", "--out", f"{AFILE}/s"], AFILE),
    (["sweep", "--out", "s", "--cpus-per-trial", "0"], "--cpus-per-trial"),
    (["sweep", "--out", "s", "--timesteps", "1.5"], "--timesteps"),
    (["sweep"], "--out"),
]


def _cli(argv: list[str], cwd: Path, env: dict[str, str] | None = None, code: str = ""):
    """Run the CLI (after ``code``, e.g. a monkeypatch) in a fresh interpreter; ``env`` is its
    whole environment (default: this one, with ``MUJOCO_GL=egl`` from conftest)."""
    script = (
        f"import sys\n{code}\nfrom jacobian_ik.train.cli import main\nsys.exit(main(sys.argv[1:]))"
    )
    return subprocess.run(
        [sys.executable, "-c", script, *argv],
        cwd=cwd,
        env=env,
        capture_output=True,
        text=True,
        timeout=600,  # a hang guard (a cold numba cache compiles first), not a timing
    )


def _workdir(tmp_path: Path) -> Path:
    """A working directory with a plain file and three zips that are not SB3 models (one in a
    run directory beside a valid config.json)."""
    (tmp_path / AFILE).write_text("not a directory")
    (tmp_path / NOTZIP).write_text("not a zip")
    with zipfile.ZipFile(tmp_path / NODATA, "w") as z:
        z.writestr("other", "1")
    (tmp_path / BADDATA).parent.mkdir()
    shutil.copyfile(
        shipped_model("puma").parent / "config.json", (tmp_path / BADDATA).parent / "config.json"
    )
    with zipfile.ZipFile(tmp_path / BADDATA, "w") as z:
        z.writestr("data", "{not json")
    return tmp_path


def _tree(root: Path) -> dict[str, float]:
    return {str(p.relative_to(root)): p.stat().st_mtime for p in root.rglob("*")}


def _usage(command: str) -> str:
    """The start of a usage error's line."""
    return f"jacobian-ik {command}: error: "


#: The start of a runtime failure's line.
FAILURE = "jacobian-ik: error: "


def _assert_one_line_error(result, prefix: str, code: int) -> str:
    """Exit ``code``, exactly one line on stderr, starting with ``prefix``, no traceback (besides
    the compile notice a run on a cold numba cache prints first)."""
    lines = [line for line in result.stderr.splitlines() if line != NOTICE]
    assert result.returncode == code, result.stderr
    assert len(lines) == 1, result.stderr
    assert lines[0].startswith(prefix) and "Traceback" not in result.stderr
    return lines[0]


@pytest.mark.parametrize("argv, word", USAGE_ERRORS, ids=[" ".join(a) for a, _ in USAGE_ERRORS])
def test_usage_error_exits_2_with_one_line_and_writes_nothing(tmp_path, argv, word) -> None:
    """A bad argument value: exit 2, one `jacobian-ik CMD: error:` line naming it, no
    traceback, nothing on stdout (no work done), no file or directory created or changed."""
    cwd = _workdir(tmp_path)
    before = _tree(cwd)
    result = _cli(argv, cwd)
    line = _assert_one_line_error(result, _usage(argv[0]), 2)
    assert word in line
    assert result.stdout == ""
    assert _tree(cwd) == before


def test_reproduce_bad_json_fails_before_the_tables(tmp_path) -> None:
    """`reproduce --json nodir/x.json` is refused before Table 1 is printed or figures made."""
    result = _cli(["reproduce", "--json", "nodir/x.json", "--out", "figs"], tmp_path)
    _assert_one_line_error(result, _usage("reproduce"), 2)
    assert "Table" not in result.stdout and list(tmp_path.iterdir()) == []


def test_unused_default_output_is_not_checked(tmp_path) -> None:
    """`--no-figures` ignores the default `--out reproduce_out` (here a file); figures need it."""
    (tmp_path / "reproduce_out").write_text("a file")
    assert _cli(["reproduce", "--table", "1", "--no-figures"], tmp_path).returncode == 0
    line = _assert_one_line_error(
        _cli(["reproduce", "--table", "1"], tmp_path), _usage("reproduce"), 2
    )
    assert "--out" in line and "reproduce_out" in line


def test_video_without_gl_backend_names_the_fix(tmp_path) -> None:
    """`MUJOCO_GL` and `DISPLAY` unset: `evaluate --video DIR` exits 2 naming MUJOCO_GL=egl."""
    env = {k: v for k, v in os.environ.items() if k not in ("MUJOCO_GL", "DISPLAY")}
    env.pop("WAYLAND_DISPLAY", None)
    result = _cli(["evaluate", "--episodes", "1", "--video", "videos"], tmp_path, env=env)
    assert "MUJOCO_GL=egl" in _assert_one_line_error(result, _usage("evaluate"), 2)
    assert result.stdout == "" and list(tmp_path.iterdir()) == []


def test_video_with_invalid_gl_backend_names_the_fix(tmp_path) -> None:
    """A `MUJOCO_GL` that MuJoCo rejects or that cannot render: exit 2 naming MUJOCO_GL=egl."""
    for value in ("foo", "off"):
        env = {**os.environ, "MUJOCO_GL": value}
        result = _cli(["evaluate", "--episodes", "1", "--video", "videos"], tmp_path, env=env)
        assert "MUJOCO_GL=egl" in _assert_one_line_error(result, _usage("evaluate"), 2)
        assert list(tmp_path.iterdir()) == []


#: Monkeypatches that make a command fail at run time, the exit code and a word of the line.
_TABLE1 = (
    "import jacobian_ik.solvers.paper.reproduce as p\ndef f(*a, **k):\n    raise {}\np.table1 = f"
)
RUNTIME = [
    (_TABLE1.format("RuntimeError('boom')"), 1, FAILURE, "RuntimeError: boom"),
    (_TABLE1.format("KeyboardInterrupt"), 130, "jacobian-ik: ", "interrupted"),
    (_TABLE1.format("ModuleNotFoundError('gone', name='torch')"), 1, FAILURE, "jacobian-ik[train]"),
    (
        _TABLE1.format("__import__('jacobian_ik').models.InvalidInputError('bad')"),
        2,
        _usage("reproduce"),
        "bad",
    ),
]


@pytest.mark.parametrize(
    "patch, code, prefix, word", RUNTIME, ids=["error", "ctrl-c", "extra", "pkg"]
)
def test_failure_during_the_work_is_one_line(tmp_path, patch, code, prefix, word) -> None:
    """A failure during the work: exit 1 (130 on Ctrl-C; 2 for a package error), one line."""
    result = _cli(["reproduce", "--table", "1", "--no-figures"], tmp_path, code=patch)
    assert word in _assert_one_line_error(result, prefix, code)


def test_debug_shows_the_traceback(tmp_path) -> None:
    """`--debug`, before or after the command: the traceback instead of the line; same exit."""
    patch = _TABLE1.format("RuntimeError('boom')")
    for argv in (["--debug", "reproduce"], ["reproduce", "--debug"]):
        result = _cli([*argv, "--table", "1", "--no-figures"], tmp_path, code=patch)
        assert result.returncode == 1
        assert result.stderr.startswith("Traceback") and "RuntimeError: boom" in result.stderr


#: Writing is denied under ``ro/`` (root may write anywhere, so the permission is faked).
_READ_ONLY = (
    "import os\n_access = os.access\n"
    "os.access = lambda p, mode, **k: 'ro' not in str(p).split(os.sep) and _access(p, mode, **k)"
)


def test_unwritable_directory_is_a_usage_error(tmp_path) -> None:
    """An output in a directory that may not be written: exit 2 before any work."""
    (tmp_path / "ro").mkdir()
    for argv in (["evaluate", "--json", "ro/e.json"], ["train", "--out", "ro/run"]):
        result = _cli(argv, tmp_path, code=_READ_ONLY)
        assert "not writable" in _assert_one_line_error(result, _usage(argv[0]), 2)
        assert not any((tmp_path / "ro").iterdir())


def test_permission_is_checked(tmp_path, monkeypatch) -> None:
    """Where os.access denies writing, a file or directory output is refused (root included)."""
    import argparse

    monkeypatch.setattr(os, "access", lambda *args: False)
    for check in (writable_file, writable_dir):
        with pytest.raises(argparse.ArgumentTypeError, match="not writable"):
            check(str(tmp_path / "x"))


def test_output_path_rules(tmp_path) -> None:
    """A missing output directory is accepted (created later, not now); a file's missing
    directory is refused."""
    import argparse

    assert writable_dir(str(tmp_path / "a" / "b" / "c")) == str(tmp_path / "a" / "b" / "c")
    assert not (tmp_path / "a").exists()
    with pytest.raises(argparse.ArgumentTypeError, match="does not exist"):
        writable_file(str(tmp_path / "a" / "x.json"))
    assert writable_file(str(tmp_path / "x.json")) == str(tmp_path / "x.json")


def test_negative_exponent_values_are_values(capsys) -> None:
    """`fk planar3 -1e-05 -2E+1 0`: values in exponent notation are joint values, not options
    (Python 3.11's argparse alone takes them for unknown options)."""
    assert main(["fk", "planar3", "-1e-05", "-2E+1", "0"]) == 0
    assert "-1e-05 deg, -20 deg, 0 deg" in capsys.readouterr().out


# ---------------------------------------------------------------- properties, in-process
def _main(argv: list[str]) -> tuple[int, str, str]:
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        code = main(argv)
    return code, out.getvalue(), err.getvalue()


def _as_int(text: str) -> int | None:
    try:
        return int(text)
    except ValueError:
        return None


#: Every integer option with a lower bound: (command, option, lowest accepted, highest).
INT_OPTIONS = [
    ("evaluate", "--episodes", 1, None),
    ("evaluate", "--seed", 0, MAX_SEED),
    ("reproduce", "--seed", 0, MAX_SEED),
    ("train", "--timesteps", 1, None),
    ("train", "--n-envs", 1, MAX_N_ENVS),
    ("train", "--eval-freq", 1, None),
    ("train", "--eval-episodes", 1, MAX_EVAL_EPISODES),
    ("train", "--seed", 0, MAX_SEED),
    ("evaluate-selector", "--episodes", 1, None),
    ("evaluate-selector", "--seed", 0, MAX_SEED),
]
_VALUES = st.one_of(
    st.integers(-(2**40), 2**40).map(str),
    st.text(max_size=8).filter(lambda s: not s.startswith("-")),
)


@given(option=st.sampled_from(INT_OPTIONS), text=_VALUES)
def test_integer_options_accept_exactly_their_range(option, text) -> None:
    """An integer option accepts exactly the integers in its range (the parser alone runs);
    anything else exits 2 with one line and no output."""
    command, name, low, high = option
    value = _as_int(text)
    if value is not None and value >= low and (high is None or value <= high):
        assert (
            getattr(build_parser().parse_args([command, name, text]), name[2:].replace("-", "_"))
            == value
        )
        return
    code, out, err = _main([command, name, text])
    assert (code, out, len(err.splitlines())) == (2, "", 1)
    assert err.startswith(f"jacobian-ik {command}: error: argument {name}")


@given(
    st.lists(
        st.one_of(
            st.floats(-1e6, 1e6), st.sampled_from([float("nan"), float("inf"), -float("inf")])
        ),
        min_size=3,
        max_size=3,
    )
)
def test_fk_runs_exactly_when_every_joint_value_is_finite(q) -> None:
    """`fk planar3 q1 q2 q3`: exit 0 when all are finite, else 2 with one line and no output."""
    code, out, err = _main(["fk", "planar3", *map(repr, q)])
    if all(abs(v) < float("inf") for v in q):
        assert (code, err) == (0, "") and out.startswith("planar3")
    else:
        assert (code, out, len(err.splitlines())) == (2, "", 1) and "finite" in err


def _stderr_on_a_terminal(argv: list[str], cwd: Path) -> tuple[int, str]:
    """Run the CLI with stderr on a pseudo-terminal (stdout a pipe); its exit code and what
    the terminal received."""
    import fcntl
    import pty
    import select
    import struct
    import termios

    master, slave = pty.openpty()  # 80 x 24, as a terminal window (a new pty is 0 x 0)
    fcntl.ioctl(slave, termios.TIOCSWINSZ, struct.pack("HHHH", 24, 80, 0, 0))
    script = "import sys\nfrom jacobian_ik.train.cli import main\nsys.exit(main(sys.argv[1:]))"
    proc = subprocess.Popen(
        [sys.executable, "-c", script, *argv], cwd=cwd, stdout=subprocess.PIPE, stderr=slave
    )
    os.close(slave)
    seen = b""
    while True:
        ready, _, _ = select.select([master], [], [], 0.2)
        if ready:
            try:
                chunk = os.read(master, 4096)
            except OSError:  # the child closed the terminal
                break
            if not chunk:
                break
            seen += chunk
        elif proc.poll() is not None:
            break
    proc.stdout.read()
    code = proc.wait(timeout=600)
    os.close(master)
    return code, seen.decode(errors="replace")


def test_progress_bars_show_on_a_terminal_and_stay_silent_in_a_pipe(tmp_path) -> None:
    """``reproduce`` draws its progress bar (tqdm) when stderr is a terminal, and writes
    nothing to stderr when it is a pipe (logs and CI stay clean)."""
    argv = ["reproduce", "--table", "1", "--table", "2", "--no-figures"]
    code, terminal = _stderr_on_a_terminal(argv, tmp_path)
    assert code == 0 and "reproduce" in terminal and "part" in terminal
    piped = _cli(argv, tmp_path)
    assert piped.returncode == 0 and piped.stderr == ""
    assert "Table 2" in piped.stdout
