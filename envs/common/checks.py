"""The envs' one validation layer: every public entry point's arguments become checked values.

Each validator takes the values it checks (never an env) and returns them converted (floats,
ints, float64 arrays), or raises :class:`InvalidInputError` (a ``ValueError``) naming the
parameter in backticks, what was expected and what was given. The envs call them before they
change any state, so a raise leaves the env as it was.

Rules shared by every validator:

* numbers are real: complex values, bools, strings and ``None`` are rejected where a number is
  expected (``tolerance="1e-3"`` is an error, not ``1e-3``);
* arrays are finite and bounded by :data:`jacobian_ik.models.robot.MAX_ABS` (``1e9``) in
  absolute value, so no NaN or inf can come out of the kinematics for an accepted input;
* a discrete action is an integer (Python or numpy, not bool) of shape ``()`` in ``[0, k)``:
  floats are rejected, integral ones (``2.0``) included, as ``Discrete.contains`` does;
* option dicts may hold only their known keys (a typo such as ``"goals"`` is an error listing
  them).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from ...models import InvalidInputError, Robot, checks
from ...models.checks import MAX_ABS, check_bool, check_int, check_positive, check_real
from ...solvers import ALPHAS, METHODS
from .layout import error_bounds
from .sampling import wrap_task

__all__ = [
    "MAX_ABS",
    "MAX_PIXELS",
    "check_action",
    "check_alpha",
    "check_bool",
    "check_choice",
    "check_distance",
    "check_goal",
    "check_index",
    "check_indices",
    "check_int",
    "check_mask",
    "check_methods",
    "check_nonnegative",
    "check_options",
    "check_positive",
    "check_q0",
    "check_reachable",
    "check_real",
    "check_render",
    "check_seed",
    "check_seeds",
    "check_task_options",
    "finite_array",
    "real_copy",
]

#: Largest accepted frame width or height [px].
MAX_PIXELS = 8192


def real_copy(name: str, value: Any) -> np.ndarray:
    """``value`` as a C-contiguous float64 copy if it holds real numbers
    (:func:`jacobian_ik.models.checks.real_values`), finite or not: a compiled step finds a
    non-finite action itself (:func:`finite_array` checks finiteness and the bound, as
    :func:`jacobian_ik.models.checks.real_array` does)."""
    if isinstance(value, np.ndarray) and value.dtype.kind == "f":  # real already: one copy
        return np.array(value, dtype=np.float64, order="C")
    return np.array(checks.real_values(value, name), dtype=np.float64, order="C")


#: Bound on the entries of a start configuration (see :func:`check_q0`).
Q0_MAX_ABS = MAX_ABS / 2


def finite_array(name: str, value: Any, bound: float = MAX_ABS) -> np.ndarray:
    """A C-contiguous float64 copy of ``value``, real, finite and at most ``bound`` in magnitude
    (:func:`jacobian_ik.models.checks.real_array`)."""
    return np.array(checks.real_array(value, name, bound), dtype=np.float64, order="C")


def check_nonnegative(name: str, value: Any, high: float = MAX_ABS) -> float:
    """A finite number in ``[0, high]`` as a float, else InvalidInputError."""
    expected = f"a number in [0, {high:g}]"
    out = check_real(name, value, expected)
    if not (np.isfinite(out) and 0 <= out <= high):
        raise InvalidInputError(f"`{name}` must be {expected}, got {value!r}")
    return out


def check_choice(name: str, value: object, choices: tuple[str, ...]) -> str:
    """``value`` if it is one of ``choices``, else InvalidInputError listing them."""
    if not isinstance(value, str) or value not in choices:
        raise InvalidInputError(f"unknown {name} {value!r}; known: {', '.join(choices)}")
    return value


def check_alpha(alpha: Any) -> str | float:
    """An alpha of approx1/approx2: a name of :data:`jacobian_ik.solvers.ALPHAS` or a number > 0."""
    if isinstance(alpha, str):
        return check_choice("alpha", alpha, ALPHAS)
    return check_positive("alpha", alpha)


def check_methods(methods: Any) -> tuple[str, ...]:
    """An action set: distinct names of :data:`jacobian_ik.solvers.METHODS` (one name allowed)."""
    if not isinstance(methods, str | Sequence):
        raise InvalidInputError(f"`methods` must be a sequence of method names, got {methods!r}")
    out = tuple(methods) if not isinstance(methods, str) else (methods,)
    if not out or len(set(map(repr, out))) != len(out):
        raise InvalidInputError(f"`methods` must be distinct method names, got {out!r}")
    for name in out:
        check_choice("method", name, tuple(METHODS))
    return out


def check_action(action: Any, shape: tuple[int, ...]) -> np.ndarray:
    """A continuous ``action``: real, finite, exactly ``shape``; float64 clipped to [-1, 1]."""
    arr = real_copy("action", action)
    if arr.shape != shape:
        raise InvalidInputError(f"`action` must have shape {shape}, got {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise InvalidInputError(f"`action` must be finite, got {arr!r}")
    return np.clip(arr, -1.0, 1.0)


def check_index(action: Any, k: int) -> int:
    """A discrete ``action``: an integer of shape ``()`` in ``[0, k)`` (no float, no bool)."""
    return int(check_indices(action, k, ()))


def check_indices(action: Any, k: int, shape: tuple[int, ...]) -> np.ndarray:
    """Discrete actions: integers of ``shape`` in ``[0, k)`` (no float, no bool), as int64."""
    arr = np.asarray(action) if not isinstance(action, str) else None
    what = "an integer of shape ()" if shape == () else f"integers of shape {shape}"
    if arr is None or arr.dtype.kind not in "iu" or arr.shape != shape:
        raise InvalidInputError(
            f"`action` must be {what} in [0, {k}) (floats and bools are rejected), got {action!r}"
        )
    if not np.all((arr >= 0) & (arr < k)):
        raise InvalidInputError(f"`action` must be in [0, {k}), got {action!r}")
    return arr.astype(np.int64)


def check_distance(value: Any) -> tuple[float, float]:
    """A goal distance range ``(low, high)`` with ``0 <= low < high <= MAX_ABS``."""
    if isinstance(value, str) or not isinstance(value, Sequence | np.ndarray) or len(value) != 2:
        raise InvalidInputError(f"`goal_distance` must be (low, high), got {value!r}")
    low, high = (check_real("goal_distance", v, "(low, high) of real numbers") for v in value)
    if not (np.isfinite(low) and np.isfinite(high) and 0 <= low < high <= MAX_ABS):
        raise InvalidInputError(
            f"`goal_distance` must satisfy 0 <= low < high <= {MAX_ABS:g}, got {value!r}"
        )
    return low, high


def check_reachable(distance: tuple[float, float], robot: Robot, workspace: float) -> None:
    """Refuse a ``goal_distance`` whose low end no goal can reach: beyond the largest task
    distance of ``robot``, twice ``workspace`` on each position row and pi on each angular one
    (:func:`jacobian_ik.envs.common.layout.error_bounds`, the bounds of the observed error)."""
    largest = float(np.linalg.norm(error_bounds(robot, workspace)))
    if distance[0] > largest:
        raise InvalidInputError(
            f"`goal_distance` {distance} is unreachable for {robot.name!r}: no goal lies farther "
            f"than {largest:.4g} from the start (twice the workspace bound {workspace:g} on each "
            f"position row, pi on each angular row); pass a low end below {largest:.4g}"
        )


def check_seed(seed: Any, name: str = "seed") -> int | None:
    """None or a non-negative integer (numpy integers included, bools not) as an int."""
    return None if seed is None else check_int(name, seed, 0)


def check_seeds(seed: Any, k: int) -> list[int | None]:
    """The vector env's seeds: None, an int ``s`` (sub-env ``i`` gets ``s + i``) or ``k`` seeds."""
    if seed is None or not isinstance(seed, Sequence | np.ndarray):
        s = check_seed(seed)
        return [None] * k if s is None else [s + i for i in range(k)]
    if len(seed) != k:
        raise InvalidInputError(f"`seed` must be an int or a list of {k} seeds, got {seed!r}")
    return [check_seed(s, f"seed[{i}]") for i, s in enumerate(seed)]


def check_options(options: Any, known: tuple[str, ...]) -> dict[str, Any]:
    """``options`` (None or a mapping with only ``known`` keys) as a new dict."""
    if options is None:
        return {}
    if not isinstance(options, Mapping):
        raise InvalidInputError(f"`options` must be a dict or None, got {options!r}")
    unknown = [key for key in options if key not in known]
    if unknown:
        raise InvalidInputError(
            f"unknown reset option(s) {', '.join(map(repr, unknown))} in `options`; "
            f"known: {', '.join(known)}"
        )
    return dict(options)


def check_mask(mask: Any, k: int) -> np.ndarray:
    """``reset_mask``: a bool array of shape ``(k,)`` (all True where None)."""
    if mask is None:
        return np.ones(k, dtype=bool)
    arr = np.asarray(mask) if not isinstance(mask, str) else np.asarray(None)
    if arr.dtype.kind != "b" or arr.shape != (k,):
        raise InvalidInputError(f"`reset_mask` must be a bool array of shape ({k},), got {mask!r}")
    return arr.copy()


def _shapes(size: int, rows: int | None) -> tuple[tuple[int, ...], ...]:
    return ((size,),) if rows is None else ((size,), (rows, size))


def _shape_text(shapes: tuple[tuple[int, ...], ...]) -> str:
    return " or ".join(str(s) for s in shapes)


def check_q0(robot: Robot, q0: ArrayLike, rows: int | None = None) -> np.ndarray:
    """A start configuration ``(n,)`` (or ``(rows, n)``) within the joint limits of ``robot``.

    Values within ``1e-12`` outside a limit are accepted and clipped onto it, so the returned
    configuration always lies within the limits. With ``rows``, an ``(n,)`` value is repeated.
    Entries must lie within ``+-Q0_MAX_ABS`` (half of ``MAX_ABS``), so that the goals drawn around
    the start and the steps of an episode stay within the bound the kinematics accept.
    """
    q = finite_array("q0", q0, Q0_MAX_ABS)
    shapes = _shapes(robot.n, rows)
    if q.shape not in shapes:
        raise InvalidInputError(
            f"`q0` must have shape {_shape_text(shapes)} for {robot.name!r}, got {q.shape}"
        )
    inside = np.atleast_1d(robot.within_limits(q, atol=1e-12))
    if not inside.all():
        where = "" if q.ndim == 1 else f" (rows {np.flatnonzero(~inside).tolist()})"
        raise InvalidInputError(
            f"`q0` must lie within the joint limits of {robot.name!r} (lower "
            f"{np.round(robot.lower, 4).tolist()}, upper {np.round(robot.upper, 4).tolist()})"
            f"{where}, got {q.tolist()}"
        )
    q = robot.clip(q)
    return q if rows is None else np.broadcast_to(q, (rows, robot.n)).copy()


def check_goal(
    robot: Robot, goal: ArrayLike, task_high: np.ndarray, rows: int | None = None
) -> np.ndarray:
    """A goal ``(m,)`` (or ``(rows, m)``) of ``robot``, angles wrapped, within ``+-task_high``."""
    x = finite_array("goal", goal)
    shapes = _shapes(robot.goal_dim, rows)
    if x.shape not in shapes:
        raise InvalidInputError(
            f"`goal` must have shape {_shape_text(shapes)} ({', '.join(robot.task_names)}) for "
            f"{robot.name!r}, got {x.shape}"
        )
    x = wrap_task(robot.check_x(x) if robot.pose else x, robot)  # (unit quaternion of a pose)
    if np.any(np.abs(x) > task_high):
        raise InvalidInputError(
            f"`goal` must lie within the observation bounds +-{task_high.tolist()}, "
            f"got {x.tolist()}"
        )
    return x if rows is None else np.broadcast_to(x, (rows, robot.goal_dim)).copy()


def check_task_options(
    robot: Robot,
    task_high: np.ndarray,
    options: Mapping[str, Any],
    rows: int | None = None,
) -> tuple[np.ndarray | None, np.ndarray | None]:
    """Validated ``q0`` and ``goal`` of reset options (None where absent).

    Args:
        robot: The env's robot.
        task_high: Bound on ``|goal_i|`` ``(m,)`` (:func:`.layout.task_bounds`).
        options: Reset options already checked by :func:`check_options`.
        rows: The vector env's ``num_envs`` (values ``(n,)``/``(m,)`` or one row per sub-env,
            returned as ``(rows, n)``/``(rows, m)``); None for a single env.
    """
    q0, goal = options.get("q0"), options.get("goal")
    return (
        None if q0 is None else check_q0(robot, q0, rows),
        None if goal is None else check_goal(robot, goal, task_high, rows),
    )


def check_goal_pair(
    achieved_goal: ArrayLike, desired_goal: ArrayLike, m: int
) -> tuple[np.ndarray, np.ndarray]:
    """``compute_reward``'s goals: finite ``(..., m)`` arrays whose shapes broadcast."""
    ach = finite_array("achieved_goal", achieved_goal)
    des = finite_array("desired_goal", desired_goal)
    for name, arr in (("achieved_goal", ach), ("desired_goal", des)):
        if arr.ndim == 0 or arr.shape[-1] != m:
            raise InvalidInputError(f"`{name}` must have shape (..., {m}), got {arr.shape}")
    try:
        np.broadcast_shapes(ach.shape, des.shape)
    except ValueError:
        raise InvalidInputError(
            f"`achieved_goal` {ach.shape} and `desired_goal` {des.shape} must broadcast"
        ) from None
    return ach, des


def check_observation(name: str, value: Any, size: int) -> np.ndarray:
    """A flat observation (batch) ``(..., size)``: finite, within ``MAX_ABS``, as float64."""
    arr = finite_array(name, value)
    if arr.ndim == 0 or arr.shape[-1] != size:
        raise InvalidInputError(f"`{name}` must have shape (..., {size}), got {arr.shape}")
    return arr


def check_dict_observation(value: Mapping[str, Any], sizes: dict[str, int]) -> dict[str, Any]:
    """A goal-conditioned observation: exactly the keys of ``sizes``, batches of equal shape."""
    if set(value) != set(sizes):
        raise InvalidInputError(
            f"`observation` must have the keys {', '.join(sizes)}, got {', '.join(map(str, value))}"
        )
    out = {
        key: check_observation(f"observation[{key!r}]", value[key], n) for key, n in sizes.items()
    }
    leads = {arr.shape[:-1] for arr in out.values()}
    if len(leads) != 1:
        raise InvalidInputError(f"the entries of `observation` must share batch shape, got {leads}")
    return out


def check_render(
    render_mode: str | None, width: Any, height: Any, modes: tuple[str, ...]
) -> tuple[int, int]:
    """A render mode of ``modes`` (or None) and the frame size ``(width, height)`` [pixels]."""
    if render_mode is not None:
        check_choice("render_mode", render_mode, modes)
    return check_int("width", width, 1, MAX_PIXELS), check_int("height", height, 1, MAX_PIXELS)
