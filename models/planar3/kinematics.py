"""3-link planar arm ("3D planar pendulum" of the paper), task (x, y), eq 18."""

from __future__ import annotations

import numpy as np

from ..goal_grids import circle
from ..planar_chain import COMPILED, PlanarChain
from ..robot_spec import ReachDefaults, RobotSpec, SelectDefaults, TaskRow

__all__ = ["SPEC"]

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
    compiled=COMPILED,
    params={"l1": 1.0, "l2": 2.0, "l3": 3.0},
    analytic=PlanarChain,
    # goals 0.5-4 m away (reach 6 m); measured with `jacobian-ik evaluate`: pinv reaches >= 99 %
    # task_step: 0.25 m per action (a joint step of 0.05 rad moves the 6 m arm's tip <= 0.3 m)
    reach=ReachDefaults(0.05, 1e-2, (0.5, 4.0), np.pi, 200, 6.5, (0.25, 0.25), 0.25, 100),
    select=SelectDefaults(0.2, 1e-2, 200),
    goal_grid=circle,
)
