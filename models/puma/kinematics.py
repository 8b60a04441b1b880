"""PUMA 560, first five joints, positional task (x, y, z) of eq 20."""

from __future__ import annotations

import numpy as np

from ..goal_grids import sphere
from ..robot import Robot
from ..robot_spec import ReachDefaults, RobotSpec, SelectDefaults, TaskRow

__all__ = ["PARAMS", "SPEC", "Puma"]

#: DH lengths of eq 20 [m]: a2, d2 (shoulder offset), d4 (forearm), d6 (tool along the last z).
PARAMS = {"a2": 0.432, "d2": 0.0745, "d4": 0.432, "d6": 0.056}


class Puma(Robot):
    """Analytic positional kinematics of the PUMA (eq 20).

    ``x = c1 A - s1 (d2 + d6 s4 s5)``, ``y = s1 A + c1 (d2 + d6 s4 s5)``,
    ``z = -a2 s2 + d4 c23 + d6 (c5 c23 - c4 s5 s23)``,
    ``A = a2 c2 + d4 s23 + d6 (c4 s5 c23 + c5 s23)``, with a2 = 0.432, d2 = 0.0745,
    d4 = 0.432, d6 = 0.056 [m].
    """

    backend = "analytic"

    def __init__(self, spec: RobotSpec) -> None:
        super().__init__(spec)
        self._a2, self._d2, self._d4, self._d6 = (float(spec.params[k]) for k in PARAMS)

    def _fk_jacobian(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        A2, D2, D4, D6 = self._a2, self._d2, self._d4, self._d6
        q1, q2, q3, q4, q5 = np.moveaxis(q, -1, 0)
        s1, c1 = np.sin(q1), np.cos(q1)
        s2, c2 = np.sin(q2), np.cos(q2)
        s23, c23 = np.sin(q2 + q3), np.cos(q2 + q3)
        s4, c4 = np.sin(q4), np.cos(q4)
        s5, c5 = np.sin(q5), np.cos(q5)
        a = A2 * c2 + D4 * s23 + D6 * (c4 * s5 * c23 + c5 * s23)
        p = D2 + D6 * s4 * s5
        x = c1 * a - s1 * p
        y = s1 * a + c1 * p
        z = -A2 * s2 + D4 * c23 + D6 * (c5 * c23 - c4 * s5 * s23)
        zero = np.zeros_like(q1)
        # partial derivatives of A and P; note dA/dq2 = z and dz/dq2 = -A
        da = [zero, z, z + A2 * s2, -D6 * s4 * s5 * c23, D6 * (c4 * c5 * c23 - s5 * s23)]
        dp = [zero, zero, zero, D6 * c4 * s5, D6 * s4 * c5]
        jx = [-y] + [c1 * da[j] - s1 * dp[j] for j in range(1, 5)]
        jy = [x] + [s1 * da[j] + c1 * dp[j] for j in range(1, 5)]
        jz = [zero, -a, -(a - A2 * c2), D6 * s4 * s5 * s23, -D6 * (s5 * c23 + c4 * c5 * s23)]
        xs = np.stack([x, y, z], axis=-1)
        jac = np.stack([np.stack(jx, -1), np.stack(jy, -1), np.stack(jz, -1)], axis=-2)
        return xs, jac


SPEC = RobotSpec(
    name="puma",
    title="PUMA 560, positional (5 joints)",
    equation="20",
    joint_types=("revolute",) * 5,
    lower=tuple(float(v) for v in np.deg2rad([-160.0, -225.0, -45.0, -100.0, -266.0])),
    upper=tuple(float(v) for v in np.deg2rad([160.0, 45.0, 225.0, 100.0, 266.0])),
    limited=(True,) * 5,
    task=(TaskRow("x", "pos", 0), TaskRow("y", "pos", 1), TaskRow("z", "pos", 2)),
    # Task 3 of section 3.2: (-45, -15, 25, 50, -10) deg
    home=tuple(float(v) for v in np.deg2rad([-45.0, -15.0, 25.0, 50.0, -10.0])),
    package=__name__.rpartition(".")[0],
    xml="puma.xml",
    params=PARAMS,
    compiled=f"{__name__.rpartition('.')[0]}.compiled",
    analytic=Puma,
    # uniform PUMA goals often need another arm branch than the start's: with the joint limits
    # a local method then ends at a limit (pinv 88 %); goals within 0.5 rad per joint: 99.5 %
    reach=ReachDefaults(0.05, 2e-3, (0.05, 0.5), 0.5, 200, 1.2, (0.03, 0.03, 0.03), 0.03, 50),
    # PPO at SB3's 3e-4: its median validation seed solved 98.4 % against 98.2 % at 1e-4, the
    # default (docs/selector.md)
    select=SelectDefaults(0.05, 2e-3, 300, learning_rate=3e-4),
    goal_grid=sphere,
)
