"""SCARA (R, R, P, R), task (x, z, phi) of eq 19 or (x, y, phi) of eq 23."""

from __future__ import annotations

import numpy as np

from ..goal_grids import circle_and_angle
from ..robot import Robot
from ..robot_spec import ReachDefaults, RobotSpec, SelectDefaults, TaskRow

__all__ = ["PARAMS", "SPEC", "TASKS", "Scara"]

#: Column height d1, link lengths a1, a2 [m] (eq 19).
PARAMS = {"d1": 0.8, "a1": 0.445, "a2": 0.355}

TASKS: dict[str, tuple[TaskRow, ...]] = {
    # eq 19 as printed: (x, z, phi)
    "xzphi": (TaskRow("x", "pos", 0), TaskRow("z", "pos", 2), TaskRow("phi", "rot", 2)),
    # eq 23's goal grid is written in (x, y, phi); with it q3 does not enter the task
    "xyphi": (TaskRow("x", "pos", 0), TaskRow("y", "pos", 1), TaskRow("phi", "rot", 2)),
}


class Scara(Robot):
    """Analytic kinematics of the SCARA, d1 = 0.8, a1 = 0.445, a2 = 0.355 [m] (eq 19).

    The spec's task variant picks the coordinates: ``"xzphi"`` (default, eq 19:
    ``x = a1 c1 + a2 c12``, ``z = d1 + q3``, ``phi = q1 + q2 + q4``) or ``"xyphi"`` (the
    coordinates eq 23's goal grid names: ``y = a1 s1 + a2 s12`` instead of z).
    """

    backend = "analytic"

    def __init__(self, spec: RobotSpec) -> None:
        super().__init__(spec)
        self.task = spec.task_name
        self._d1, self._a1, self._a2 = (float(spec.params[k]) for k in ("d1", "a1", "a2"))

    def _fk_jacobian(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        d1, a1, a2 = self._d1, self._a1, self._a2
        q1, q2, q3, q4 = np.moveaxis(q, -1, 0)
        s1, c1 = np.sin(q1), np.cos(q1)
        s12, c12 = np.sin(q1 + q2), np.cos(q1 + q2)
        zero, one = np.zeros_like(q1), np.ones_like(q1)
        x = a1 * c1 + a2 * c12
        phi = q1 + q2 + q4
        jx = [-a1 * s1 - a2 * s12, -a2 * s12, zero, zero]
        jphi = [one, one, zero, one]
        if self.task == "xzphi":
            second, j2 = d1 + q3, [zero, zero, one, zero]
        else:
            second, j2 = a1 * s1 + a2 * s12, [a1 * c1 + a2 * c12, a2 * c12, zero, zero]
        xs = np.stack([x, second, phi], axis=-1)
        jac = np.stack([np.stack(jx, -1), np.stack(j2, -1), np.stack(jphi, -1)], axis=-2)
        return xs, jac


SPEC = RobotSpec(
    name="scara",
    title="SCARA (R, R, P, R)",
    equation="19",
    joint_types=("revolute", "revolute", "prismatic", "revolute"),
    lower=(-np.pi, -np.pi, 0.0, -np.pi),
    upper=(np.pi, np.pi, 0.8, np.pi),
    limited=(False, False, True, False),
    task=TASKS["xzphi"],
    home=(0.3, 0.9, 0.4, 0.0),
    package=__name__.rpartition(".")[0],
    xml="scara.xml",
    params=PARAMS,
    compiled=f"{__name__.rpartition('.')[0]}.compiled",
    analytic=Scara,
    tasks=TASKS,
    task_name="xzphi",
    reach=ReachDefaults(0.05, 2e-3, (0.1, 1.0), np.pi, 200, 2.0, (0.05, 0.05, 0.1), 0.05, 100),
    select=SelectDefaults(0.05, 2e-3, 200),
    goal_grid=circle_and_angle,
)
