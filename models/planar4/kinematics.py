"""4-link planar arm ("4D planar pendulum" of the paper), task (x, y, Theta), eq 18."""

from __future__ import annotations

import numpy as np

from ..planar_chain import planar_fk_jacobian
from ..robot import Robot, RobotSpec, TaskRow

__all__ = ["SPEC", "Planar4"]

LENGTHS = (1.0, 2.0, 3.0, 3.0)

SPEC = RobotSpec(
    name="planar4",
    title="4-link planar arm (4D planar pendulum)",
    equation="18",
    joint_types=("revolute",) * 4,
    lower=(-np.pi,) * 4,
    upper=(np.pi,) * 4,
    limited=(False,) * 4,
    task=(TaskRow("x", "pos", 0), TaskRow("y", "pos", 1), TaskRow("theta", "rot", 2)),
    # Task 1 of section 3.2: (15, -30, 45, 10) deg
    home=tuple(float(v) for v in np.deg2rad([15.0, -30.0, 45.0, 10.0])),
    package=__name__.rpartition(".")[0],
    xml="planar4.xml",
    compiled=f"{__name__.rpartition('.')[0]}.compiled",
    params={"l1": 1.0, "l2": 2.0, "l3": 3.0, "l4": 3.0},
)


class Planar4(Robot):
    """Analytic kinematics of the 4-link planar arm, l = (1, 2, 3, 3) [m]."""

    backend = "analytic"

    def __init__(self) -> None:
        super().__init__(SPEC)

    def _fk_jacobian(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        return planar_fk_jacobian(q, LENGTHS, with_angle=True)
