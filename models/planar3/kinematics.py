"""3-link planar arm ("3D planar pendulum" of the paper), task (x, y), eq 18."""

from __future__ import annotations

import numpy as np

from ..planar_chain import planar_fk_jacobian
from ..robot import Robot, RobotSpec, TaskRow

__all__ = ["SPEC", "Planar3"]

LENGTHS = (1.0, 2.0, 3.0)

SPEC = RobotSpec(
    name="planar3",
    title="3-link planar arm (3D planar pendulum)",
    equation="18",
    joint_types=("revolute",) * 3,
    lower=(-np.pi,) * 3,
    upper=(np.pi,) * 3,
    limited=(False,) * 3,
    task=(TaskRow("x", "pos", 0), TaskRow("y", "pos", 1)),
    home=(0.3, 0.6, 0.9),
    package=__name__.rpartition(".")[0],
    xml="planar3.xml",
    compiled=f"{__name__.rpartition('.')[0]}.compiled",
    params={"l1": 1.0, "l2": 2.0, "l3": 3.0},
)


class Planar3(Robot):
    """Analytic kinematics of the 3-link planar arm, l = (1, 2, 3) [m]."""

    backend = "analytic"

    def __init__(self) -> None:
        super().__init__(SPEC)

    def _fk_jacobian(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        return planar_fk_jacobian(q, LENGTHS, with_angle=False)
