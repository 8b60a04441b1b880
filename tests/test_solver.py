"""The settings objects and the Solver: validated when made, frozen, the same results as solve."""

from __future__ import annotations

import copy
import dataclasses
import pickle

import numpy as np
import pytest

from jacobian_ik.models import InvalidInputError, load
from jacobian_ik.solvers import (
    METHODS,
    FirstApprox,
    Levenberg,
    LevenbergMarquardt,
    Limits,
    ModifiedLM,
    Restarts,
    SecondApprox,
    Solver,
    Step,
    Tolerance,
    Transpose,
    kernel,
    solve,
)

#: (robot, solve's keywords, the same settings as a Solver)
CASES = [
    ("puma", {}, Solver()),
    ("puma", dict(restarts=5, seed=1), Solver(restarts=Restarts(5, seed=1))),
    ("planar4", dict(method="lm", damping=0.05), Solver(LevenbergMarquardt(damping=0.05))),
    (
        "scara",
        dict(method="approx1", alpha="a2", step=0.01, step_space="joint"),
        Solver(FirstApprox(alpha="a2"), step=Step(0.01, "joint")),
    ),
    ("planar3", dict(method="transpose", max_iter=50), Solver(Transpose(), max_iter=50)),
    (
        "puma",
        dict(method="mlm", fallback="transpose", engine="numpy"),
        Solver(ModifiedLM(), fallback="transpose", engine="numpy"),
    ),
    (
        "planar4",
        dict(method="approx2", alpha=0.2, tol_pos=1e-5, tol_rot=1e-4, joint_limits=False),
        Solver(
            SecondApprox(alpha=0.2),
            tolerance=Tolerance(tol_pos=1e-5, tol_rot=1e-4),
            limits=Limits(False),
        ),
    ),
    ("puma", dict(record=True, max_iter=20), Solver(record=True, max_iter=20)),
]


@pytest.mark.parametrize(("name", "kwargs", "solver"), CASES)
def test_solver_solve_equals_solve_bit_for_bit(name, kwargs, solver) -> None:
    """Solver(...).solve gives what solve(**kw) gives with the same settings, bit for bit."""
    robot = load(name)
    rng = np.random.default_rng(3)
    q0 = robot.random_q(rng, 80)
    goal = robot.fk(robot.random_q(rng, 80))
    ours, theirs = solver.solve(robot, q0, goal), solve(robot, q0, goal, **kwargs)
    for field in ("q", "iterations", "status", "error", "fallbacks", "trajectory"):
        np.testing.assert_array_equal(getattr(ours, field), getattr(theirs, field), err_msg=field)
    assert ours.test == theirs.test


@pytest.mark.parametrize(
    "settings", [Levenberg(), FirstApprox(), Step(0.1), Tolerance(), Restarts(2), Limits()]
)
def test_settings_are_frozen_and_hashable(settings) -> None:
    """Every settings object is frozen (no attribute can be set) and hashable by value."""
    name = dataclasses.fields(settings)[0].name
    with pytest.raises(dataclasses.FrozenInstanceError):
        setattr(settings, name, None)
    again = dataclasses.replace(settings)
    assert again == settings and hash(again) == hash(settings)


def test_a_solver_takes_the_plain_values_solve_takes() -> None:
    """``Solver(step=0.05, tolerance=1e-5, restarts=5, limits=False)`` is the solver of the
    settings objects those values make; other values are refused naming the parameter."""
    plain = Solver(step=0.05, tolerance=1e-5, restarts=5, limits=False)
    assert plain == Solver(
        step=Step(0.05), tolerance=Tolerance(1e-5), restarts=Restarts(5), limits=Limits(False)
    )
    for name, bad in (("step", "0.05"), ("restarts", True), ("limits", 1), ("tolerance", [1])):
        with pytest.raises(InvalidInputError, match=f"`{name}` must be a"):
            Solver(**{name: bad})


def test_a_solver_is_frozen_and_replace_resolves_the_defaults_again() -> None:
    """A Solver is frozen and hashable by value; ``replace`` resolves the step- and
    restart-dependent defaults again (a copy with a bounded step is the solver made with it),
    keeps what was given explicitly, and pickles; ``dataclasses.replace``, which would carry
    the old resolved defaults over, is refused."""
    solver = Solver()
    with pytest.raises(dataclasses.FrozenInstanceError):
        solver.max_iter = 3  # type: ignore[misc]
    assert solver.replace() == solver and hash(solver.replace()) == hash(Solver())
    bounded = solver.replace(step=Step(0.05))
    assert bounded == Solver(step=Step(0.05)) and bounded.max_iter == 200_000
    assert (bounded.patience, bounded.backtrack) == (20_000, False)
    assert solver.replace(restarts=Restarts(5)).patience == Solver(restarts=Restarts(5)).patience
    kept = Solver(max_iter=50).replace(step=Step(0.05))
    assert kept.max_iter == 50 and kept.patience == 20_000
    assert pickle.loads(pickle.dumps(kept)) == kept and copy.deepcopy(kept) == kept
    with pytest.raises(TypeError):
        dataclasses.replace(solver)
    with pytest.raises(InvalidInputError, match="unknown Solver setting"):
        solver.replace(steps=Step(0.05))


@pytest.mark.parametrize(
    ("make", "name"),
    [
        (lambda: Levenberg(damping=0.0), "damping"),
        (lambda: LevenbergMarquardt(damping="big"), "damping"),
        (lambda: FirstApprox(alpha="a7"), "alpha"),
        (lambda: SecondApprox(alpha=-1.0), "alpha"),
        (lambda: Step(-0.1), "step"),
        (lambda: Step(0.1, "cartesian"), "step_space"),
        (lambda: Tolerance(1e-6, tol_pos=1e-3), "tol"),
        (lambda: Tolerance(tol_rot=float("inf")), "tol_rot"),
        (lambda: Restarts(-1), "restarts"),
        (lambda: Restarts(2, seed=1.5), "seed"),
        (lambda: Limits(1), "joint_limits"),
        (lambda: Solver("newton"), "method"),
        (lambda: Solver(step="0.1"), "step"),
        (lambda: Solver(restarts=True), "restarts"),
        (lambda: Solver(max_iter=-1), "max_iter"),
        (lambda: Solver(record=True, restarts=Restarts(2)), "record"),
        (lambda: Solver(engine="gpu"), "engine"),
    ],
)
def test_settings_refuse_bad_values_naming_the_parameter(make, name) -> None:
    """A bad value is refused when the object is made, with an error naming the parameter."""
    with pytest.raises(InvalidInputError, match=name):
        make()


def test_the_registry_holds_the_default_instances_and_methods_carry_parameters() -> None:
    """METHODS maps each name to its default instance; a method's parameters are its own."""
    assert METHODS["levenberg"] == Levenberg() and Levenberg().damping == "adaptive"
    assert METHODS["approx1"] == FirstApprox() and FirstApprox().alpha == "a1"
    assert Levenberg(damping=0.01).damping == 0.01 and not Levenberg(damping=0.01).adaptive
    assert Solver("lm").method == LevenbergMarquardt()
    assert Solver(fallback="transpose").fallback == Transpose()


@pytest.mark.skipif(not kernel.AVAILABLE, reason="numba is a dependency; not importable")
def test_kernel_options_round_trip_into_the_kernel_type() -> None:
    """The named options numba sees are the compiled signature's type (no conversion), and
    each settings object's fields arrive under their names."""
    import numba

    solver = Solver(SecondApprox(alpha=0.25), step=Step(0.02), tolerance=Tolerance(tol_pos=1e-4))
    opts = solver.kernel_options(7, True, 3, rot_rows=1)
    assert numba.typeof(opts) == kernel.OPTIONS
    fields = {
        **solver.method.kernel_fields(3),
        **solver.step.kernel_fields(),
        **solver.tolerance.kernel_fields(),
    }
    assert {name: getattr(opts, name) for name in fields} == fields
    assert (opts.patience, opts.rot_rows, opts.max_iter) == (7, 1, solver.max_iter)
    assert (
        opts._replace(patience=7) == opts and solver.kernel_options(7, True, 3, rot_rows=1) is opts
    )


def test_choose_engine_says_which_engine_and_why_not_the_kernel() -> None:
    """choose_engine: the kernel where nothing blocks it, numpy otherwise with the reasons, and
    engine='numba' refuses naming what blocks it."""
    robot = load("puma")
    assert kernel.choose_engine(Solver(), robot, 10) == kernel.Engine("numba", ())
    assert kernel.choose_engine(Solver(engine="numpy"), robot, 10).name == "numpy"
    adj = kernel.choose_engine(Solver("adjoint"), robot, 10)
    assert adj.name == "numpy" and adj.blockers == ("method='adjoint'",)
    blocked = Solver(FirstApprox(alpha="a5"), fallback="transpose", engine="numba")
    with pytest.raises(InvalidInputError, match="alpha='a5'; fallback='transpose'"):
        kernel.choose_engine(blocked, robot, 10)
