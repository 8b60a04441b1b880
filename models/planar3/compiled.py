"""Compiled kinematics of the planar3 arm, task (x, y) of eq 18 (see :mod:`..compiled`)."""

from __future__ import annotations

from typing import Any

import numpy as np

from ..planar_chain_compiled import planar_fkj
from ..robot import Robot

__all__ = ["kernel"]


def kernel(robot: Robot) -> tuple[Any, np.ndarray]:
    """``(fkj, link lengths l_1..l_n [m])`` from the robot's spec."""
    return planar_fkj, np.array([robot.spec.params[f"l{i + 1}"] for i in range(robot.n)])
