"""The jacobian-ik command line: models, fk, jacobian."""

from __future__ import annotations

import numpy as np
import pytest

from jacobian_ik.models import load
from jacobian_ik.train.cli import main


def test_models_lists_every_robot(capsys) -> None:
    """`jacobian-ik models` prints one row per robot with n, task and the PUMA limits."""
    assert main(["models"]) == 0
    out = capsys.readouterr().out
    for name in ("planar3", "planar4", "scara", "puma"):
        assert name in out
    assert "(x, z, phi)" in out and "[-225, 45] deg" in out and "[0, 0.8] m" in out


def test_jacobian_puma_prints_the_matrix(capsys) -> None:
    """`jacobian-ik jacobian puma -45 -15 25 50 -10` prints J(q) with q given in degrees."""
    assert main(["jacobian", "puma", "-45", "-15", "25", "50", "-10"]) == 0
    out = capsys.readouterr().out
    jac = load("puma").jacobian(np.deg2rad([-45, -15, 25, 50, -10]))
    assert f"{jac[0, 0]:+.6f}" in out and f"{jac[2, 1]:+.6f}" in out
    assert "det" in out


@pytest.mark.parametrize("backend", ["analytic", "mujoco"])
def test_fk_prints_task_values(capsys, backend: str) -> None:
    """`jacobian-ik fk planar4 15 -30 45 10` prints x, y and theta = 40 deg."""
    assert main(["fk", "planar4", "15", "-30", "45", "10", "--backend", backend]) == 0
    out = capsys.readouterr().out
    assert "40.000 deg" in out and "7.793" in out


def test_fk_bad_input_is_a_clear_error(capsys) -> None:
    """An unknown robot exits non-zero with the known names; a wrong count names n."""
    assert main(["fk", "pumma", "1", "2"]) == 2
    assert "known: planar3" in capsys.readouterr().err
    with pytest.raises(SystemExit, match="5 joints"):
        main(["fk", "puma", "1", "2"])
