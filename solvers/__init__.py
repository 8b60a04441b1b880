"""The paper's Jacobian IK methods, their evaluation, and an iterative solver.

>>> import numpy as np
>>> from jacobian_ik.models import load
>>> from jacobian_ik.solvers import method_matrix, solve
>>> robot = load("puma")
>>> J = robot.jacobian(robot.home)
>>> method_matrix("mlm", J @ J.T).shape
(3, 3)
>>> result = solve(robot, robot.home, [0.5, 0.2, 0.1], tol=1e-6)
>>> str(result.status)
'converged'
"""

from .direction import limited_direction, method_direction
from .methods import (
    ALPHAS,
    METHODS,
    Method,
    SingularMatrixError,
    adaptive_damping,
    alpha_value,
    get_method,
    method_matrix,
)
from .solve import DEFAULT_METHOD, STATUSES, SolveOptions, SolveResult, solve
from .step import STEP_SPACES, step_coefficient

__all__ = [
    "ALPHAS",
    "DEFAULT_METHOD",
    "METHODS",
    "STATUSES",
    "STEP_SPACES",
    "Method",
    "SingularMatrixError",
    "SolveOptions",
    "SolveResult",
    "adaptive_damping",
    "alpha_value",
    "get_method",
    "limited_direction",
    "method_direction",
    "method_matrix",
    "solve",
    "step_coefficient",
]
