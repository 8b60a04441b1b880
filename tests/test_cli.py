"""The jacobian-ik command line: version, help, models, fk, jacobian."""

from __future__ import annotations

import argparse
import importlib.metadata

import mujoco
import numpy as np
import pytest

from jacobian_ik.models import ROBOTS, load
from jacobian_ik.train.cli import build_parser, main


def _subcommands() -> list[str]:
    parser = build_parser()
    sub = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    return list(sub.choices)


def _numbers(line: str) -> list[float]:
    """The numeric cells of one table row (the first cell is a label)."""
    return [float(c) for c in line.split()[1:]]


def _cli_q(robot_name: str, rng: np.random.Generator) -> tuple[list[str], np.ndarray]:
    """A random q within the limits: as command-line values (deg / m) and in SI units."""
    robot = load(robot_name)
    q = np.round(rng.uniform(robot.lower, robot.upper), 3)
    shown = np.where(robot.revolute, np.round(np.rad2deg(q), 1), q)
    return [f"{v:g}" for v in shown], np.where(robot.revolute, np.deg2rad(shown), shown)


def test_version_is_the_installed_distributions(capsys) -> None:
    """`jacobian-ik --version` prints importlib.metadata's version of jacobian-ik."""
    assert main(["--version"]) == 0
    assert capsys.readouterr().out.split() == [
        "jacobian-ik",
        importlib.metadata.version("jacobian-ik"),
    ]


@pytest.mark.parametrize("command", [None, *_subcommands()])
def test_every_help_exits_zero(capsys, command: str | None) -> None:
    """`jacobian-ik [COMMAND] --help` exits 0 and prints a usage line naming the command."""
    assert main([*([command] if command else []), "--help"]) == 0
    assert capsys.readouterr().out.startswith(f"usage: jacobian-ik {command or ''}".rstrip())


@pytest.mark.parametrize("command", _subcommands())
def test_every_help_shows_every_default(capsys, command: str) -> None:
    """Every option with a default other than None (flags aside) shows it in ``--help``: its
    value (argparse's ``(default: X)``) or the help's own words about it."""
    sub = next(a for a in build_parser()._actions if isinstance(a, argparse._SubParsersAction))
    assert main([command, "--help"]) == 0
    text = " ".join(capsys.readouterr().out.split())
    for action in sub.choices[command]._actions:
        if action.nargs == 0 or action.default in (None, argparse.SUPPRESS):
            continue
        shown = f"(default: {action.default})"
        assert shown in text or "default" in (action.help or ""), (command, action.dest)


def test_methods_lists_every_method_with_formula_17(capsys) -> None:
    """``jacobian-ik methods --m 4`` has one row per solver method; pinv's cost is formula 17
    (eq 17, Table 1) evaluated here by hand at m = 4."""
    from math import factorial

    from jacobian_ik.solvers import METHODS

    assert main(["methods", "--m", "4"]) == 0
    rows = {line.split()[0]: line.split() for line in capsys.readouterr().out.splitlines()[3:]}
    assert list(rows) == list(METHODS)
    m = 4
    adds = factorial(m + 1) // 2 - m * (m + 1) // 2 + factorial(m) - 1
    muls = factorial(m + 1) * (m - 2) // 2 + m * (m + 1) // 2 + factorial(m) * (m - 1)
    assert rows["pinv"][-4:-1] == [str(adds), str(muls), "eq"]
    assert rows["mlm"][-4:-2] == ["0", "4"]  # diag(M)^-1 e: m divisions counted as products
    # (alpha, damping) columns, counted from the end: "... alpha damping adds muls <source>"
    assert rows["levenberg"][-5:-3] == ["no", "yes"]  # source "counted": one word
    assert rows["approx1"][-6:-4] == ["yes", "no"]  # source "eq 17": two words


def test_robot_choices_are_the_registry() -> None:
    """Every robot argument of every subcommand accepts exactly the registered robots."""
    parser = build_parser()
    sub = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    seen = 0
    for p in sub.choices.values():
        for action in p._actions:
            if action.dest == "robot":
                assert list(action.choices) == list(ROBOTS)
                seen += 1
    # fk, jacobian, evaluate, train, train-reach, evaluate-selector, distill, sweep
    assert seen == 8


def test_models_lists_every_robot_with_the_mjcf_limits(capsys) -> None:
    """`jacobian-ik models`: a row per registered robot with n and the joint limits of its MJCF."""
    assert main(["models"]) == 0
    lines = capsys.readouterr().out.splitlines()
    for name, spec in ROBOTS.items():
        row = next(line for line in lines if line.split()[:1] == [name])
        model = mujoco.MjModel.from_xml_path(str(spec.xml_path()))
        assert row.split()[1] == str(model.nq)
        assert row.count("free") == model.njnt - int(model.jnt_limited.sum())
        for j in range(model.njnt):
            lo, hi = model.jnt_range[j]
            if not model.jnt_limited[j]:
                continue
            if model.jnt_type[j] == mujoco.mjtJoint.mjJNT_HINGE:
                lo, hi = np.rad2deg([lo, hi])
                assert f"[{lo:g}, {hi:g}] deg" in row
            else:
                assert f"[{lo:g}, {hi:g}] m" in row


@pytest.mark.parametrize("name", list(ROBOTS))
def test_jacobian_prints_mujocos_jacobian(capsys, name: str, rng) -> None:
    """`jacobian-ik jacobian ROBOT q...` prints MuJoCo's J(q) (mj_jacSite) and det(J J^T)."""
    args, q = _cli_q(name, rng)
    assert main(["jacobian", name, *args]) == 0
    lines = capsys.readouterr().out.splitlines()
    jac = load(name, backend="mujoco").jacobian(q)
    rows = [_numbers(line) for line in lines[3 : 3 + jac.shape[0]]]
    np.testing.assert_allclose(rows, jac, atol=1.5e-6)
    det = float(lines[-1].split("det = ")[1].split(",")[0])
    assert det == pytest.approx(np.linalg.det(jac @ jac.T), rel=1e-4, abs=1e-9)


@pytest.mark.parametrize("backend", ["analytic", "mujoco"])
def test_fk_prints_task_values(capsys, backend: str) -> None:
    """`jacobian-ik fk planar4 15 -30 45 10`: theta = 15 - 30 + 45 + 10 = 40 deg; MuJoCo's x, y."""
    assert main(["fk", "planar4", "15", "-30", "45", "10", "--backend", backend]) == 0
    out = capsys.readouterr().out
    x = load("planar4", backend="mujoco").fk(np.deg2rad([15, -30, 45, 10]))
    assert "40.000 deg" in out
    assert f"{x[0]:.6f}" in out and f"{x[1]:.6f}" in out


def test_fk_task_option_reaches_the_model(capsys) -> None:
    """`--task xyphi` gives the SCARA's (x, y, phi) coordinates; the default its (x, z, phi)."""
    assert main(["fk", "scara", "10", "20", "0.3", "40", "--task", "xyphi"]) == 0
    xy = capsys.readouterr().out
    assert main(["fk", "scara", "10", "20", "0.3", "40"]) == 0
    xz = capsys.readouterr().out
    q = np.array([np.deg2rad(10), np.deg2rad(20), 0.3, np.deg2rad(40)])
    y = load("scara", backend="mujoco", task="xyphi").fk(q)[1]
    z = load("scara", backend="mujoco").fk(q)[1]
    assert f"{y:.6f}" in xy and f"{z:.6f}" in xz and f"{z:.6f}" not in xy


def test_fk_bad_input_is_a_clear_error(capsys) -> None:
    """Unknown robot: exit 2 with the known names; a wrong count: exit 2 naming n; a bad task:
    exit 2."""
    assert main(["fk", "pumma", "1", "2"]) == 2
    err = capsys.readouterr().err
    assert all(name in err for name in ROBOTS)
    assert main(["fk", "puma", "1", "2"]) == 2
    assert "5 joints" in capsys.readouterr().err
    assert main(["fk", "scara", "1", "2", "0.1", "3", "--task", "xyz"]) == 2
    assert "xyz" in capsys.readouterr().err
