"""SCARA (R, R, P, R), task (x, z, phi) of eq 19 or (x, y, phi) of eq 23."""

from __future__ import annotations

import dataclasses

import numpy as np

from ..errors import InvalidInputError
from ..robot import Robot, RobotSpec, TaskRow

__all__ = ["SPEC", "TASKS", "Scara"]

D1, A1, A2 = 0.8, 0.445, 0.355  # [m]

TASKS: dict[str, tuple[TaskRow, ...]] = {
    # eq 19 as printed: (x, z, phi)
    "xzphi": (TaskRow("x", "pos", 0), TaskRow("z", "pos", 2), TaskRow("phi", "rot", 2)),
    # eq 23's goal grid is written in (x, y, phi); with it q3 does not enter the task
    "xyphi": (TaskRow("x", "pos", 0), TaskRow("y", "pos", 1), TaskRow("phi", "rot", 2)),
}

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
    compiled=f"{__name__.rpartition('.')[0]}.compiled",
    params={"d1": D1, "a1": A1, "a2": A2},
)


def scara_spec(task: str = "xzphi") -> RobotSpec:
    """The SCARA spec with task coordinates ``task`` (``"xzphi"``: eq 19; ``"xyphi"``: eq 23)."""
    if task not in TASKS:
        raise InvalidInputError(f"unknown SCARA task {task!r}; known: {', '.join(TASKS)}")
    return dataclasses.replace(SPEC, task=TASKS[task])


class Scara(Robot):
    """Analytic kinematics of the SCARA, d1 = 0.8, a1 = 0.445, a2 = 0.355 [m] (eq 19).

    Args:
        task: ``"xzphi"`` (default, eq 19: ``x = a1 c1 + a2 c12``, ``z = d1 + q3``,
            ``phi = q1 + q2 + q4``) or ``"xyphi"`` (the coordinates eq 23's goal grid names:
            ``y = a1 s1 + a2 s12`` instead of z).
    """

    backend = "analytic"

    def __init__(self, task: str = "xzphi") -> None:
        super().__init__(scara_spec(task))
        self.task = task

    def _fk_jacobian(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        q1, q2, q3, q4 = np.moveaxis(q, -1, 0)
        s1, c1 = np.sin(q1), np.cos(q1)
        s12, c12 = np.sin(q1 + q2), np.cos(q1 + q2)
        zero, one = np.zeros_like(q1), np.ones_like(q1)
        x = A1 * c1 + A2 * c12
        phi = q1 + q2 + q4
        jx = [-A1 * s1 - A2 * s12, -A2 * s12, zero, zero]
        jphi = [one, one, zero, one]
        if self.task == "xzphi":
            second, j2 = D1 + q3, [zero, zero, one, zero]
        else:
            second, j2 = A1 * s1 + A2 * s12, [A1 * c1 + A2 * c12, A2 * c12, zero, zero]
        xs = np.stack([x, second, phi], axis=-1)
        jac = np.stack([np.stack(jx, -1), np.stack(j2, -1), np.stack(jphi, -1)], axis=-2)
        return xs, jac
