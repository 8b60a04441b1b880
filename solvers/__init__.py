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
>>> from jacobian_ik.solvers import Levenberg, Solver, Step
>>> solver = Solver(Levenberg(damping=0.01), step=Step(0.05))
>>> str(solver.solve(robot, robot.home, [0.5, 0.2, 0.1]).status)
'converged'
"""

from .direction import limited_direction, method_direction
from .kernel import Engine, KernelOptions, choose_engine, pin_driver
from .limits import Limits
from .methods import (
    ALPHAS,
    METHODS,
    Adjoint,
    FirstApprox,
    Levenberg,
    LevenbergMarquardt,
    Method,
    ModifiedLM,
    PseudoInverse,
    SecondApprox,
    SingularMatrixError,
    Transpose,
    adaptive_damping,
    alpha_value,
    get_method,
    method_matrix,
)
from .restarts import Restarts
from .solve import solve
from .solver import DEFAULT_METHOD, ENGINES, STATUSES, Solver, SolveResult
from .step import STEP_SPACES, Step, step_coefficient
from .tolerance import DEFAULT_TOL, Tolerance

__all__ = [
    "ALPHAS",
    "DEFAULT_METHOD",
    "DEFAULT_TOL",
    "ENGINES",
    "METHODS",
    "STATUSES",
    "STEP_SPACES",
    "Adjoint",
    "Engine",
    "FirstApprox",
    "KernelOptions",
    "Levenberg",
    "LevenbergMarquardt",
    "Limits",
    "Method",
    "ModifiedLM",
    "PseudoInverse",
    "Restarts",
    "SecondApprox",
    "SingularMatrixError",
    "SolveResult",
    "Solver",
    "Step",
    "Tolerance",
    "Transpose",
    "adaptive_damping",
    "alpha_value",
    "choose_engine",
    "get_method",
    "limited_direction",
    "method_direction",
    "method_matrix",
    "pin_driver",
    "solve",
    "step_coefficient",
]
