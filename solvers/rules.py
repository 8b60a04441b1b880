"""The solver's fixed rules, typed once for both engines (the numpy loop and the numba kernel).

The numpy loop (:mod:`.loop`) reads these names; the kernel (:mod:`.kernel`) receives the numeric
ones at run time in its options (:data:`KERNEL_RULES`), so a cached compiled kernel can never
hold stale values (numba's cache does not track module globals), and the status codes as
compile-time constants (their order is :data:`STATUSES`; the equivalence test compares both
engines' statuses).
"""

from __future__ import annotations

from typing import Any

__all__ = [
    "AT_LIMIT_ATOL",
    "CONVERGED",
    "DAMPING_SCALE",
    "HALVINGS",
    "KERNEL_RULES",
    "LIMIT",
    "LOCK_ATOL",
    "LOCK_PUSH_RTOL",
    "MAX_ITER",
    "RESTART_LIMIT_RTOL",
    "RESTART_PATIENCE",
    "SINGULAR",
    "STALLED",
    "STALL_RTOL",
    "STATUSES",
    "TINY",
]

#: Final statuses of a task; a status's code is its index here.
STATUSES = ("converged", "max_iter", "stalled", "singular", "limit")

CONVERGED = STATUSES.index("converged")
MAX_ITER = STATUSES.index("max_iter")
STALLED = STATUSES.index("stalled")
SINGULAR = STATUSES.index("singular")
LIMIT = STATUSES.index("limit")

#: A limited joint this close to a bound that the direction pushes further out is locked
#: (active set); ``q0`` may lie this far outside its range [rad or m].
LOCK_ATOL = 1e-12

#: A joint at a bound is locked only if the direction pushes it out by more than this fraction of
#: the direction's largest entry: a component at rounding level (the SCARA's quill when the z
#: error is ~1e-16) must not decide the active set, or the two engines' rounding would.
LOCK_PUSH_RTOL = 1e-9

#: A stuck task with a limited joint this close to a bound ends ``limit``, else ``stalled``.
AT_LIMIT_ATOL = 1e-9

#: Backtracking halves ``xi`` at most this many times while the actual error grows.
HALVINGS = 10

#: Guard of the divisions: the floor of the adaptive damping ``DAMPING_SCALE |e|^2`` and the least
#: ``|u|^2`` for which ``xi* = <e, u> / |u|^2`` is formed (as :mod:`.methods` and :mod:`.step`).
TINY = 1e-300

#: The error-scaled damping of Levenberg/LM: ``lambda = DAMPING_SCALE * |e|^2`` (large far from
#: the goal, vanishing near it, so the last steps are Gauss-Newton steps). 0.1: chosen on random
#: reachable tasks of each robot (not the benchmark's), where it needs the fewest iterations on the
#: PUMA and is within 2 of the best elsewhere at the same success (docs/solver.md, *Solver
#: defaults*).
DAMPING_SCALE = 0.1

#: Progress that counts for ``patience``: the error must shrink by this fraction (1 %). (A task
#: creeping along a joint limit improves by ~1e-4 % per iteration for hundreds of iterations
#: without ever converging.)
STALL_RTOL = 1e-2

#: With restarts, the progress that counts for patience while a limited joint sits at a bound
#: (after the update): an attempt creeping along a limit is given up once it has not shrunk its
#: error by this fraction for ``patience`` iterations (without restarts, and in the last attempt:
#: ``STALL_RTOL``, since nothing else would be tried). 0.3: on random reachable PUMA tasks it takes
#: 15 % of the iterations off for at most 0.3 point of success (docs/solver.md, *Restarts*).
RESTART_LIMIT_RTOL = 0.3

#: Patience of a restart attempt (a random start that stops progressing is cheaper to replace):
#: an attempt stuck at a limit improves by far less than 1 % per iteration, so three iterations
#: are enough to tell; ``restarts=20`` still solves every random reachable task of each robot
#: with it, in the fewest iterations (docs/solver.md, *Restarts*).
RESTART_PATIENCE = 3

#: The numeric rules as the kernel's options name them (:class:`.kernel.KernelOptions`).
KERNEL_RULES: dict[str, Any] = {
    "lock_atol": float(LOCK_ATOL),
    "at_limit_atol": float(AT_LIMIT_ATOL),
    "halvings": int(HALVINGS),
    "tiny": float(TINY),
    "stall_rtol": STALL_RTOL,
    "lock_push_rtol": float(LOCK_PUSH_RTOL),
}
