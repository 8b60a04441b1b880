"""The seed table (``train/splits.py``): the ranges never share a seed, and the commands use it."""

from __future__ import annotations

import itertools

import pytest

from jacobian_ik.train.cli import build_parser
from jacobian_ik.train.configs import ReachTrainConfig, TrainConfig
from jacobian_ik.train.splits import (
    DISTILL,
    OWN_VALIDATION,
    REACH_TEST,
    REPORT_TEST,
    SELECTOR_TEST,
    SPLITS,
    TRAINING,
    VALIDATION,
)

#: The most training seeds a sweep or a shipped run uses (seeds 0 .. 9, far more than the
#: five of the shipped sweeps).
SEEDS = 10


def _parsed(*argv: str):
    return build_parser().parse_args(list(argv))


def _used() -> dict[str, list[range]]:
    """Every split's seeds as the commands use them by default (and at the docs' counts)."""
    train = TrainConfig.from_args(_parsed("train"))
    reach = ReachTrainConfig.from_args(_parsed("train-reach"))
    evaluate = _parsed("evaluate-selector")
    distill = _parsed("distill")
    sweep = _parsed("sweep", "--out", "x")
    training = [range(s, s + max(train.n_envs, 8)) for s in range(SEEDS)]
    own = [
        OWN_VALIDATION.seeds(max(train.eval_episodes, reach.eval_episodes, 200), s)
        for s in range(SEEDS)
    ]
    return {
        "training": training,
        "own_validation": own,
        "distill": [DISTILL.seeds(distill.tasks)],
        "validation": [
            VALIDATION.seeds(max(distill.validation_episodes, sweep.validation_episodes, 500))
        ],
        "selector_test": [SELECTOR_TEST.seeds(evaluate.episodes)],
        "reach_test": [REACH_TEST.seeds(200), range(3_000_000, 3_000_200)],
        "report_test": [REPORT_TEST.seeds(1000)],
    }


def test_every_split_stays_in_its_range() -> None:
    """At the commands' task counts, every split's seeds lie in [start, stop) of its entry."""
    used = _used()
    assert set(used) == set(SPLITS)
    for name, ranges in used.items():
        split = SPLITS[name]
        for seeds in ranges:
            assert split.start <= seeds.start and seeds.stop <= split.stop, (name, seeds)


def test_the_splits_are_disjoint() -> None:
    """No two splits share a seed: their [start, stop) ranges do not overlap."""
    for a, b in itertools.combinations(SPLITS.values(), 2):
        assert a.stop <= b.start or b.stop <= a.start, (a.name, b.name)


@pytest.mark.parametrize("name", list(SPLITS))
def test_a_split_is_a_nonempty_range(name: str) -> None:
    """Every split has at least one seed, below NumPy's legacy seed limit."""
    split = SPLITS[name]
    assert 0 <= split.start < split.stop <= 2**32 - 1


def test_the_commands_defaults_come_from_the_table() -> None:
    """evaluate-selector's default seed is the selector test split's first seed; training's
    validation starts ``OWN_VALIDATION.start`` after the training seed."""
    assert _parsed("evaluate-selector").seed == SELECTOR_TEST.start
    assert OWN_VALIDATION.first(3) == 3 + OWN_VALIDATION.start
    assert TRAINING.first(3) == TRAINING.start and not TRAINING.relative


def test_a_run_past_its_split_is_refused_naming_the_parameter() -> None:
    """A training seed outside the training split, training envs or validation tasks running
    into the next split, and distill or sweep task counts past theirs are refused, naming the
    parameter, before any work."""
    from jacobian_ik.models import InvalidInputError
    from jacobian_ik.train.splits import check_run_seeds

    check_run_seeds(0, 8, 200)  # the defaults
    check_run_seeds(
        TRAINING.stop - 8, 8, OWN_VALIDATION.stop - OWN_VALIDATION.start - TRAINING.stop
    )
    for args, name in (
        ((TRAINING.stop, 1, 1), "seed"),
        ((-1, 1, 1), "seed"),
        ((TRAINING.stop - 4, 8, 1), "n_envs"),
        ((0, 1, OWN_VALIDATION.stop), "eval_episodes"),
    ):
        with pytest.raises(InvalidInputError, match=f"`{name}`"):
            check_run_seeds(*args)
    with pytest.raises(InvalidInputError, match=r"`tasks`: .* past the distill seeds"):
        DISTILL.seeds(DISTILL.stop - DISTILL.start + 1, name="tasks")
    assert DISTILL.seeds(3) == range(DISTILL.start, DISTILL.start + 3)
