"""The solver's fixed rules, typed once for both engines (the numpy loop and the numba kernel).

The numpy loop (:mod:`.loop`) reads these names; the kernel (:mod:`.fast`) receives the numeric
ones at run time in its option tuple (:data:`KERNEL_RULES`), so a cached compiled kernel can never
hold stale values (numba's cache does not track module globals), and the status codes as
compile-time constants (their order is :data:`STATUSES`; the equivalence test compares both
engines' statuses).
"""

from __future__ import annotations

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
#: the goal, vanishing near it, so the last steps are Gauss-Newton steps). 0.1 (was 0.5, i.e.
#: Sugihara's ``E = e^T e / 2``): chosen on 2000 random reachable tasks per robot (seed 123, not
#: the benchmark's), scales 0.5 / 0.2 / 0.1 / 0.05, the solver's default (levenberg, full step,
#: backtracking): converged tasks need PUMA 8.08 / 7.05 / 6.89 / 6.96 iterations, planar4 24.3 /
#: 15.1 / 11.8 / 10.0, SCARA 8.1 / 6.1 / 5.3 / 4.8, planar3 7.4 / 6.6 / 6.4 / 6.4, at the same
#: success without restarts (PUMA 76.5 / 76.3 / 76.7 / 76.9 %, planar4 91.7 / 92.1 / 92.5 /
#: 93.0 %); with ``restarts=20`` 100 % everywhere and PUMA 11.95 / 10.2 / 9.7 / 10.0 iterations
#: over all attempts. 0.1 is best on the PUMA and within 2 iterations of the best elsewhere.
DAMPING_SCALE = 0.1

#: Progress that counts for ``patience``: the error must shrink by this fraction (1 %). (A task
#: creeping along a joint limit improves by ~1e-4 % per iteration for hundreds of iterations
#: without ever converging.)
STALL_RTOL = 1e-2

#: With restarts, the progress that counts for patience while a limited joint sits at a bound
#: (after the update): an attempt creeping along a limit is given up once it has not shrunk its
#: error by this fraction for ``patience`` iterations (without restarts, and in the last attempt:
#: ``STALL_RTOL``, since nothing else would be tried). 0.3: on 5000 random reachable PUMA tasks
#: (seed 123; not the benchmark's), 0.01 / 0.1 / 0.3 / 0.5 / 0.7 need 10.04 / 8.98 / 8.52 / 8.22 /
#: 8.00 mean iterations with ``restarts=20`` (100 % solved each) and solve 99.42 / 99.36 / 99.32
#: / 99.12 / 98.90 % with ``restarts=5``; the SCARA does not change, the planar arms have no
#: limits.
RESTART_LIMIT_RTOL = 0.3

#: Patience of a restart attempt (a random start that stops progressing is cheaper to replace).
#: 3 (was 10): on 10 000 random reachable tasks of each robot (seed 123; not the benchmark's
#: tasks) ``restarts=20`` still solves 100 % with 3, 4, 5 or 10, and the PUMA's mean iterations
#: over all attempts fall from 18.5 (10) to 15.6 (5), 14.9 (4) and 14.2 (3); an attempt stuck
#: at a limit improves by far less than 1 % per iteration, so three are enough to tell.
RESTART_PATIENCE = 3

#: The numeric rules in the order the kernel unpacks them.
KERNEL_RULES = (
    float(LOCK_ATOL),
    float(AT_LIMIT_ATOL),
    int(HALVINGS),
    float(TINY),
    STALL_RTOL,
    float(LOCK_PUSH_RTOL),
)
