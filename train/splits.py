"""The seed protocol: which task seeds train, which validate and which test, in one table.

Every seeded task of the package is ``env.reset(seed=first + i)`` for ``i`` in ``0 .. count - 1``,
and every ``first`` comes from :data:`SPLITS`. A range is either absolute (its seeds are
``start .. stop - 1``) or relative to a run's training seed (``relative=True``: its first seed is
``training seed + start``). ``tests/test_splits.py`` checks that the ranges, filled with the task
counts the commands use by default, never share a seed, so no choice is made on a test task and
no test task was seen in training.

========================  ===================  ==============================================
split                     seeds                used by
========================  ===================  ==============================================
``training``              0 .. 9 999           the agent's seed and its training envs (``--seed``)
``own_validation``        seed + 10 000 on     a run's validation during training (kept snapshot)
``distill``               200 000 on           the tasks a distilled gate is fitted on
``validation``            500 000 on           the common validation tasks (sweep's seed choice,
                                               the distilled tree's choice)
``selector_test``         1 000 000 on         ``evaluate-selector``'s held-out tasks
``reach_test``            2 000 000 on         the reach grid's held-out goals (the second test
                                               set of docs/environments.md: 3 000 000 on)
``report_test``           4 000 000 on         the reported selector tables (docs/selector.md)
                                               and ``benchmarks/selector_ceiling.py``; 4 500 000
                                               on: ``benchmarks/universal_gate.py``
========================  ===================  ==============================================
"""

from __future__ import annotations

from dataclasses import dataclass

from ..models import InvalidInputError

__all__ = [
    "DISTILL",
    "OWN_VALIDATION",
    "REACH_TEST",
    "REPORT_TEST",
    "SELECTOR_TEST",
    "SPLITS",
    "TRAINING",
    "VALIDATION",
    "Split",
    "check_run_seeds",
]


@dataclass(frozen=True)
class Split:
    """A named range of task seeds.

    Attributes:
        name: The split's name (a key of :data:`SPLITS`).
        start: Its first seed; with ``relative``, the offset from a run's training seed.
        stop: One past the last seed it may use (absolute; for a relative split, the bound of
            ``training seed + start + count`` over the training seeds of :data:`TRAINING`).
        relative: Whether the seeds count from a run's training seed.
        purpose: What the tasks are for.
    """

    name: str
    start: int
    stop: int
    relative: bool = False
    purpose: str = ""

    def first(self, training_seed: int = 0) -> int:
        """The first seed of the split (of a run trained with ``training_seed`` if relative)."""
        return self.start + training_seed if self.relative else self.start

    def seeds(self, count: int, training_seed: int = 0, name: str = "count") -> range:
        """The ``count`` seeds the split's tasks use (of a run of ``training_seed``).

        Raises:
            InvalidInputError: they would run past the split (into another split's seeds),
                naming the parameter ``name`` that asked for them.
        """
        first = self.first(training_seed)
        if count < 0 or first + count > self.stop:
            raise InvalidInputError(
                f"`{name}`: {count} tasks from seed {first:_} run past the {self.name} seeds "
                f"(they end at {self.stop - 1:_}; the seed table is jacobian_ik.train.splits)"
            )
        return range(first, first + count)


def check_run_seeds(seed: int, n_envs: int, validation_tasks: int, arms: int = 1) -> None:
    """A training run of ``seed`` keeps to the table: its envs' seeds (``seed .. seed + n_envs
    - 1``; a pool's run: ``n_envs`` counts the envs of all its ``arms``) lie in
    :data:`TRAINING` and its own validation tasks in :data:`OWN_VALIDATION`.

    Raises:
        InvalidInputError: naming ``seed``, ``n_envs`` or ``eval_episodes``.
    """
    if not 0 <= seed < TRAINING.stop:
        raise InvalidInputError(
            f"`seed` must be a training seed, 0 .. {TRAINING.stop - 1:_}, got {seed} (higher "
            "seeds are validation and test tasks: jacobian_ik.train.splits)"
        )
    if seed + n_envs > TRAINING.stop:
        per_arm = f" ({n_envs // arms} per arm x {arms} arms)" if arms > 1 else ""
        raise InvalidInputError(
            f"`n_envs`: {n_envs} envs{per_arm} from seed {seed} run past the training seeds "
            f"(they end at {TRAINING.stop - 1:_}; jacobian_ik.train.splits)"
        )
    OWN_VALIDATION.seeds(validation_tasks, seed, "eval_episodes")


TRAINING = Split("training", 0, 10_000, purpose="agent seeds and their training envs")
OWN_VALIDATION = Split(
    "own_validation", 10_000, 200_000, relative=True, purpose="validation during training"
)
DISTILL = Split("distill", 200_000, 500_000, purpose="tasks a distilled gate is fitted on")
VALIDATION = Split("validation", 500_000, 1_000_000, purpose="common validation tasks")
SELECTOR_TEST = Split("selector_test", 1_000_000, 2_000_000, purpose="evaluate-selector's tasks")
REACH_TEST = Split("reach_test", 2_000_000, 4_000_000, purpose="the reach grid's test goals")
REPORT_TEST = Split("report_test", 4_000_000, 5_000_000, purpose="the reported selector tables")

#: Every split, by name.
SPLITS: dict[str, Split] = {
    s.name: s
    for s in (
        TRAINING,
        OWN_VALIDATION,
        DISTILL,
        VALIDATION,
        SELECTOR_TEST,
        REACH_TEST,
        REPORT_TEST,
    )
}
