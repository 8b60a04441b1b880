"""4-link planar arm ("4D planar pendulum" of the paper), task (x, y, Theta), eq 18."""

from __future__ import annotations

import numpy as np

from ..goal_grids import circle_and_angle
from ..planar_chain import COMPILED, PlanarChain
from ..robot_spec import ReachDefaults, RobotSpec, SelectDefaults, TaskRow

__all__ = ["SPEC"]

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
    compiled=COMPILED,
    params={"l1": 1.0, "l2": 2.0, "l3": 3.0, "l4": 3.0},
    analytic=PlanarChain,
    reach=ReachDefaults(0.05, 1e-2, (0.5, 4.0), np.pi, 200, 9.5, (0.25, 0.25, 0.1), 0.25, 150),
    select=SelectDefaults(0.2, 1e-2, 200),
    # not in the paper's tables: treated like the SCARA (a position circle, a full-circle angle)
    goal_grid=circle_and_angle,
)
