"""One grid runner for the training sweeps: every unfinished run as a Ray Tune trial.

The selector's sweep (:mod:`jacobian_ik.train.sweep`) and the reach baselines' grid
(:mod:`jacobian_ik.train.reach_grid`) both hand :func:`run_trials` a job (a module-level function
that trains, evaluates and returns the trial's metrics) and the trials to run (one dict each,
with ``out``, the run's directory); they skip what is finished themselves
(:meth:`jacobian_ik.train.runs.RunDir.finished`), so rerunning a sweep resumes it. Ray is the
engine: without an address it starts on this machine with its cores; with ``address`` it joins
an existing cluster (``ray start --head`` on one machine, ``ray start --address=...`` on the
others), so the same command runs on many machines. A failed trial is returned with its error,
never dropped; there are no retries.

A local Ray (no ``address``) runs its trials at normal priority (``RAY_worker_niceness=0``
unless set): Ray's default, nice 15, starves them behind any other CPU-bound process.
"""

from __future__ import annotations

import os
import socket
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from ..models import InvalidInputError

__all__ = ["TrialResult", "check_address", "fit_grid", "run_trials"]

#: A job: one trial's work, ``job(trial) -> metrics`` (runs in a Ray worker process).
Job = Callable[[dict[str, Any]], dict[str, Any]]


@dataclass(frozen=True)
class TrialResult:
    """What a trial returned: its metrics, or the error it failed with (then ``error`` is
    ``"<type>: <message>"`` and the metrics are what it reported, usually none)."""

    metrics: dict[str, Any] = field(default_factory=dict)
    error: str = ""


def check_address(address: str | None, timeout: float = 3.0) -> None:
    """Check, before Ray starts, that a cluster answers at ``address`` (``host:port`` of its GCS,
    as ``ray start --head`` prints it; ``ray://host:port`` for Ray Client): a TCP connection
    within ``timeout`` seconds. ``None`` (start Ray here) and ``"auto"`` (Ray looks up the
    cluster of this machine and says at once when there is none) are not tried.

    Raises:
        InvalidInputError: naming the address, if it is malformed or nothing answers there
            (``ray.init`` would otherwise retry for minutes).
    """
    if address is None or address == "auto":
        return
    host, sep, port = address.removeprefix("ray://").rpartition(":")
    host = host.strip("[]")
    if not (sep and host and port.isdigit() and 0 < int(port) < 65536):
        raise InvalidInputError(
            f"`address` must be auto or host:port (e.g. 127.0.0.1:6379), got {address!r}"
        )
    try:
        socket.create_connection((host, int(port)), timeout=timeout).close()
    except OSError as exc:
        raise InvalidInputError(
            f"no Ray cluster answers at {address!r} ({exc.strerror or exc}); start one with "
            "`ray start --head`, or leave the address out to start Ray on this machine"
        ) from None


def fit_grid(
    trainable: Any,
    todo: list[dict[str, Any]],
    storage: Path,
    name: str,
    cpus_per_trial: float = 1.0,
    address: str | None = None,
) -> Any:
    """Run ``trainable`` once per entry of ``todo`` (its ``params["trial"]``) as Ray Tune trials
    (a grid search; no retries) and return Tune's ``ResultGrid``. Without ``address`` Ray starts
    here at normal priority (see the module docstring); its records go to ``storage/<name>-<time>``.
    """
    import ray
    from ray import tune

    if not ray.is_initialized():
        check_address(address)
        if address is None:
            os.environ.setdefault("RAY_worker_niceness", "0")
        ray.init(address=address, include_dashboard=False, log_to_driver=False)
    tuner = tune.Tuner(
        tune.with_resources(trainable, {"cpu": cpus_per_trial}),
        param_space={"trial": tune.grid_search(todo)},
        run_config=tune.RunConfig(
            name=f"{name}-{time.strftime('%Y%m%d-%H%M%S')}",
            storage_path=str(storage),
            failure_config=tune.FailureConfig(max_failures=0),
            verbose=0,
        ),
    )
    return tuner.fit()


def _trainable(params: dict[str, Any], job: Job) -> None:
    """One Ray Tune trial: the job's metrics, reported to Tune."""
    from ray import tune

    tune.report(job(params["trial"]))


def run_trials(
    job: Job,
    todo: list[dict[str, Any]],
    storage: Path,
    name: str,
    cpus_per_trial: float = 1.0,
    address: str | None = None,
) -> dict[str, TrialResult]:
    """Run ``job`` on every trial of ``todo`` as Ray Tune trials (:func:`fit_grid`).

    Args:
        job: A module-level function, ``job(trial) -> metrics`` (it is sent to Ray's workers).
        todo: The trials; each a JSON-like dict with ``out``, the run's directory.
        storage: Where Tune keeps its experiment state and logs.
        name: The experiment's name (``storage/<name>-<time>``).
        cpus_per_trial: CPUs Ray reserves per trial.
        address: A Ray cluster to join (``"auto"`` or ``host:port``); None starts Ray here.

    Returns:
        The result of every trial, by its ``out``.
    """
    from ray import tune

    trainable = tune.with_parameters(_trainable, job=job)
    results = fit_grid(trainable, todo, storage, name, cpus_per_trial, address)
    found: dict[str, TrialResult] = {}
    for index in range(len(results)):
        result = results[index]
        out = str((result.config or {})["trial"]["out"])
        error = f"{type(result.error).__name__}: {result.error}" if result.error else ""
        found[out] = TrialResult(dict(result.metrics or {}), error)
    return found
