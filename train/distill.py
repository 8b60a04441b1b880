"""A distilled gate: a small decision tree fitted to a trained selector's decisions.

The agent's network costs thousands of flops per step; the IK arithmetic it gates costs about a
hundred. :func:`distill` fits a depth-limited decision tree (scikit-learn) to the agent's actions
on a few observation features, DAgger-style: round 0 labels the states the agent visits, every
further round the states the current tree visits (always with the agent's action), and the tree
is refitted on everything so far; the best candidates (on validation tasks) then have their
thresholds refined on the distillation tasks (:func:`_refine`), and the validation tasks choose.
:class:`DistilledGate` runs the tree with numpy only (no torch, no scikit-learn) from a small JSON
file shipped beside ``model.zip`` (``distilled.json``).

Cost of a decision (:attr:`DistilledGate.ops`), counted like
:func:`jacobian_ik.solvers.complexity.iteration_ops` (additions and multiplications, and
here every comparison too): the worst root-to-leaf path's comparisons plus what its features
cost beyond the candidates' own computation (:data:`FEATURE_OPS`). A threshold on a monotone
function of a quantity the candidates compute anyway is a comparison with a precomputed constant:
``log_error > c`` is ``|e| > tol 10^c``, ``log_trace > c`` is ``tr M > 10^c``, ``uphill`` is the
sign of ``<e, u>``. A ratio costs the multiplication of the cross-multiplied test
(``diag_i > c`` is ``M_ii > c tr M``), a cosine two (``<e, u> > c |u| |e|``); the remaining
distance ``|e - xi u|^2 = |e|^2 - 2 xi <e, u> + xi^2 |u|^2`` six; an off-diagonal entry of M
(which neither the transpose nor mLM forms) ``2 n`` more; a joint's cos/sin is a transcendental
and is not offered.

The robot-agnostic observation (:class:`jacobian_ik.envs.AgnosticLayout`) adds ``iteration``
(``t / T > c`` is ``t > c T``, a counter against a constant: 0 extra) and three blocks that are
not offered: ``trend`` (a running mean of logarithms: a transcendental per step), and
``at_limit``, ``limit_margin`` and ``joint_share``, whose cost grows with the joints (a test per
joint, or the norms of the joint steps). So a tree on that observation costs the same on every
arm, and a gate distilled across a pool of arms (:func:`distill_pool`) is checked against the
smallest budget of its arms.
"""

from __future__ import annotations

import functools
import itertools
import json
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np

from ..envs import MethodSelectEnv, SelectLayout
from ..models import InvalidInputError
from ..models.atomic import atomic_write_text
from .splits import DISTILL, VALIDATION

__all__ = [
    "DISTILL_SEED",
    "FEATURE_OPS",
    "FILE_NAME",
    "FINGERPRINT",
    "DistillArm",
    "DistilledGate",
    "collect",
    "decision_budget",
    "distill",
    "distill_arms",
    "distill_model",
    "distill_pool",
    "feature_names",
    "feature_ops",
    "load_distilled",
    "model_fingerprint",
    "pool_budget",
    "save_distilled",
]

#: File name of a distilled gate beside its ``model.zip``.
FILE_NAME = "distilled.json"

#: Extra operations of one threshold test on a feature of each observation block (beyond the
#: comparison itself); blocks not listed are not offered to the tree.
FEATURE_OPS: dict[str, int] = {
    "log_error": 0,
    "log_trace": 0,
    "uphill": 0,
    "last_action": 0,
    "no_progress": 0,
    "limited": 0,
    "diag": 1,
    "direction": 1,
    "last_progress": 1,
    "cosine": 2,
    "remaining": 6,
    "iteration": 0,
}


def feature_names(layout: SelectLayout, methods: tuple[str, ...]) -> tuple[str, ...]:
    """A readable name per observation index: ``cosine[mlm]``, ``diag[1]``, ``log_error``."""
    per_method = ("cosine", "remaining", "uphill", "joint_share", "last_action")
    out = []
    for name, sl in layout.slices.items():
        size = sl.stop - sl.start
        for i in range(size):
            label = methods[i] if name in per_method else str(i)
            out.append(name if size == 1 and name not in per_method else f"{name}[{label}]")
    return tuple(out)


def feature_ops(layout: SelectLayout, n: int) -> np.ndarray:
    """Extra operations of a test on each observation index (``-1``: not offered)."""
    ops = np.full(layout.size, -1)
    for name, sl in layout.slices.items():
        if name in FEATURE_OPS:
            ops[sl] = FEATURE_OPS[name]
        elif name == "offdiag":
            ops[sl] = 2 * n + 1
    return ops


@dataclass(frozen=True)
class DistilledGate:
    """A decision tree over observation features (arrays as scikit-learn's ``tree_``).

    ``feature[i]`` / ``threshold[i]``: node ``i``'s test ``obs[feature] <= threshold`` (go to
    ``left[i]``, else ``right[i]``); a leaf has ``feature[i] == -1`` and acts ``action[i]``.
    """

    feature: np.ndarray
    threshold: np.ndarray
    left: np.ndarray
    right: np.ndarray
    action: np.ndarray
    names: tuple[str, ...]
    ops: int

    def __post_init__(self) -> None:
        _check_tree(self)

    def predict(self, obs: Any, deterministic: bool = True) -> tuple[np.ndarray, None]:
        """Actions of a batch of observations ``(N, size)`` (or one ``(size,)``), as SB3."""
        x = np.asarray(obs, dtype=np.float32)
        flat = x.reshape(-1, x.shape[-1])
        node = np.zeros(flat.shape[0], dtype=np.int64)
        for _ in range(self.feature.size):
            f = self.feature[node]
            inner = f >= 0
            if not inner.any():
                break
            value = flat[np.arange(flat.shape[0]), np.maximum(f, 0)]
            go = np.where(value <= self.threshold[node], self.left[node], self.right[node])
            node = np.where(inner, go, node)
        actions = self.action[node]
        return (actions.reshape(x.shape[:-1]) if x.ndim > 1 else actions[0]), None

    def rules(self) -> list[str]:
        """The tree as readable rules, one per leaf (``feature <= t and ... -> action``)."""
        out: list[str] = []

        def walk(i: int, path: list[str]) -> None:
            if self.feature[i] < 0:
                out.append(" and ".join(path or ["always"]) + f" -> {self.action[i]}")
                return
            name, t = self.names[self.feature[i]], float(self.threshold[i])
            walk(int(self.left[i]), [*path, f"{name} <= {t:.4g}"])
            walk(int(self.right[i]), [*path, f"{name} > {t:.4g}"])

        walk(0, [])
        return out

    def to_json(self) -> dict[str, Any]:
        return {
            "kind": "decision_tree",
            "feature": self.feature.tolist(),
            "threshold": [float(t) for t in self.threshold],
            "left": self.left.tolist(),
            "right": self.right.tolist(),
            "action": self.action.tolist(),
            "names": list(self.names),
            "ops": int(self.ops),
            "rules": self.rules(),
        }

    @classmethod
    def from_json(cls, data: Any, where: str = "distilled gate") -> DistilledGate:
        """The gate of :meth:`to_json`'s output, checked against the file format (types, equal
        lengths, index ranges, one tree, finite thresholds, the size bounds); anything else is
        an InvalidInputError starting with ``where`` and naming the field."""
        bad = f"{where}: not a distilled gate"
        if not isinstance(data, dict) or data.get("kind") != "decision_tree":
            raise InvalidInputError(f'{bad} (an object with "kind": "decision_tree")')
        names = data.get("names")
        if not isinstance(names, list) or not 0 < len(names) <= MAX_FEATURES:
            raise InvalidInputError(f"{bad}: `names` must be a list of 1 to {MAX_FEATURES} names")
        if not all(isinstance(name, str) for name in names):
            raise InvalidInputError(f"{bad}: `names` must be strings")
        arrays = {
            key: _int_array(data, key, bad, low, high)
            for key, low, high in (
                ("feature", -1, len(names) - 1),
                ("left", -1, MAX_NODES - 1),
                ("right", -1, MAX_NODES - 1),
                ("action", 0, MAX_ACTION),
            )
        }
        ops = data.get("ops")
        if isinstance(ops, bool) or not isinstance(ops, int) or not 0 <= ops <= MAX_OPS:
            raise InvalidInputError(f"{bad}: `ops` must be an integer in [0, {MAX_OPS}]")
        try:
            return cls(
                threshold=_float_array(data, "threshold", bad),
                names=tuple(names),
                ops=ops,
                **arrays,
            )
        except InvalidInputError as exc:
            raise InvalidInputError(f"{bad}: {exc}") from None

    def check_env(self, env: MethodSelectEnv, where: str = "distilled gate") -> None:
        """Raise InvalidInputError unless the gate was made for ``env``: its feature names are
        the env's observation indices, its actions the env's methods and its ``ops`` the cost
        :func:`feature_ops` gives its tree."""
        names = feature_names(env.core.layout, env.methods)
        if self.names != names:
            raise InvalidInputError(
                f"{where}: its features are not the observation of this selector env "
                f"({len(self.names)} names, the env has {len(names)})"
            )
        leaves = self.feature < 0
        if np.any(self.action[leaves] >= len(env.methods)):
            raise InvalidInputError(f"{where}: an action beyond the env's {len(env.methods)}")
        ops = _path_ops(
            self.feature, self.left, self.right, feature_ops(env.core.layout, env.robot.n)
        )
        if ops != self.ops:
            raise InvalidInputError(f"{where}: `ops` is {self.ops}, its tree costs {ops}")


#: Bounds of a distilled gate's file (the gates ``distill`` makes have at most 31 nodes and
#: depth 4): nodes, depth, feature names, an action index, ``ops``, the file's bytes.
MAX_NODES = 4096
MAX_DEPTH = 64
MAX_FEATURES = 4096
MAX_ACTION = 255
MAX_OPS = 10**6
MAX_FILE_BYTES = 4 << 20


def _int_array(data: dict[str, Any], key: str, bad: str, low: int, high: int) -> np.ndarray:
    """``data[key]``, a list of at most :data:`MAX_NODES` integers in ``[low, high]``."""
    value = data.get(key)
    if not isinstance(value, list) or not 0 < len(value) <= MAX_NODES:
        raise InvalidInputError(f"{bad}: `{key}` must be a list of 1 to {MAX_NODES} integers")
    for i, v in enumerate(value):
        if isinstance(v, bool) or not isinstance(v, int) or not low <= v <= high:
            raise InvalidInputError(f"{bad}: `{key}[{i}]` must be an integer in [{low}, {high}]")
    return np.asarray(value, dtype=np.int64)


def _float_array(data: dict[str, Any], key: str, bad: str) -> np.ndarray:
    """``data[key]``, a list of at most :data:`MAX_NODES` finite float32 numbers."""
    value = data.get(key)
    if not isinstance(value, list) or not 0 < len(value) <= MAX_NODES:
        raise InvalidInputError(f"{bad}: `{key}` must be a list of 1 to {MAX_NODES} numbers")
    for i, v in enumerate(value):
        if isinstance(v, bool) or not isinstance(v, int | float):
            raise InvalidInputError(f"{bad}: `{key}[{i}]` must be a number, got {v!r}")
        if not abs(v) <= float(np.finfo(np.float32).max):  # also NaN, inf, 10**400
            raise InvalidInputError(f"{bad}: `{key}[{i}]` must be a finite float32, got {v!r}")
    return np.asarray(value, dtype=np.float32)


def _check_tree(gate: DistilledGate) -> None:
    """Raise InvalidInputError unless ``gate``'s arrays are one tree (see
    :meth:`DistilledGate.from_json`): equal lengths, leaves ``feature == left == right ==
    -1``, children in range, every node reached exactly once from node 0, depth and size
    bounded, thresholds finite."""
    arrays = {k: getattr(gate, k) for k in ("feature", "threshold", "left", "right", "action")}
    size = gate.feature.size
    for key, array in arrays.items():
        if array.ndim != 1 or array.size != size:
            raise InvalidInputError(f"`{key}` has {array.size} entries, `feature` {size}")
    if not 0 < size <= MAX_NODES:
        raise InvalidInputError(f"a tree of 1 to {MAX_NODES} nodes, got {size}")
    if not np.all(np.isfinite(gate.threshold)):
        raise InvalidInputError("`threshold` must be finite")
    if np.any(gate.action < 0) or np.any(gate.feature < -1):
        raise InvalidInputError("`action` must be >= 0 and `feature` >= -1")
    if np.any(gate.feature >= len(gate.names)):
        raise InvalidInputError(f"`feature` must index `names` ({len(gate.names)} of them)")
    leaf = gate.feature < 0
    if np.any(gate.left[leaf] != -1) or np.any(gate.right[leaf] != -1):
        raise InvalidInputError("a leaf (`feature` -1) has `left` and `right` -1")
    children = np.concatenate([gate.left[~leaf], gate.right[~leaf]])
    if np.any((children < 0) | (children >= size)):
        raise InvalidInputError(f"`left` and `right` of a test must be nodes in [0, {size})")
    _check_reached(gate.left, gate.right, leaf)


def _check_reached(left: np.ndarray, right: np.ndarray, leaf: np.ndarray) -> None:
    """Every node reached exactly once from node 0 (no cycle, no shared or orphan node),
    depth at most :data:`MAX_DEPTH`; iterative (no recursion on a file's nesting)."""
    seen = np.zeros(leaf.size, dtype=bool)
    stack = [(0, 0)]
    while stack:
        node, depth = stack.pop()
        if seen[node]:
            raise InvalidInputError(f"node {node} is reached twice (a cycle or a shared node)")
        if depth > MAX_DEPTH:
            raise InvalidInputError(f"deeper than {MAX_DEPTH} tests")
        seen[node] = True
        if not leaf[node]:
            stack += [(int(left[node]), depth + 1), (int(right[node]), depth + 1)]
    if not seen.all():
        raise InvalidInputError(f"node {int(np.argmin(seen))} is not reached from node 0")


def _path_ops(feature: np.ndarray, left: np.ndarray, right: np.ndarray, cost: np.ndarray) -> int:
    """Worst root-to-leaf cost: one per comparison plus each distinct feature's extra ops."""

    def walk(i: int, used: frozenset[int]) -> int:
        f = int(feature[i])
        if f < 0:
            return 0
        extra = 0 if f in used else int(cost[f])
        sub = max(walk(int(left[i]), used | {f}), walk(int(right[i]), used | {f}))
        return 1 + extra + sub

    return walk(0, frozenset())


def _pruned(
    feature: np.ndarray, threshold: np.ndarray, left: np.ndarray, right: np.ndarray,
    action: np.ndarray, low: np.ndarray | None = None, high: np.ndarray | None = None,
) -> tuple[np.ndarray, ...]:  # fmt: skip
    """The same decisions, compacted (preorder), without the tests whose two sides act alike
    and without the tests whose outcome the path to them already fixes: the earlier tests on
    the same feature, and the features' bounds ``low`` <= obs <= ``high`` when given."""
    nodes: list[list[Any]] = []  # [feature, threshold, left, right, action]
    size = int(feature.max(initial=-1)) + 1 if low is None else low.size
    # obs > lo and obs <= hi along the path (obs >= low is obs > the float below low)
    lo0 = np.full(size, -np.inf) if low is None else np.nextafter(low.astype(float), -np.inf)
    hi0 = np.full(size, np.inf) if high is None else high.astype(float)

    def walk(i: int, lo: np.ndarray, hi: np.ndarray) -> int:
        while feature[i] >= 0 and (
            threshold[i] >= hi[feature[i]] or threshold[i] <= lo[feature[i]]
        ):
            i = int(left[i] if threshold[i] >= hi[feature[i]] else right[i])
        at = len(nodes)
        nodes.append([-1, 0.0, -1, -1, int(action[i])])
        f = int(feature[i])
        if f < 0:
            return at
        hi_left, lo_right = hi.copy(), lo.copy()
        hi_left[f], lo_right[f] = float(threshold[i]), float(threshold[i])
        a_at, b_at = walk(int(left[i]), lo, hi_left), walk(int(right[i]), lo_right, hi)
        a, b = nodes[a_at], nodes[b_at]
        if a[0] < 0 and b[0] < 0 and a[4] == b[4]:
            del nodes[a_at:]  # both sides are the same leaf: this node is that leaf
            nodes[at][4] = a[4]
            return at
        nodes[at] = [f, float(threshold[i]), a_at, b_at, a[4]]
        return at

    walk(0, lo0, hi0)
    cols = list(zip(*nodes))
    return (
        np.asarray(cols[0], dtype=np.int64),
        np.asarray(cols[1], dtype=np.float32),
        np.asarray(cols[2], dtype=np.int64),
        np.asarray(cols[3], dtype=np.int64),
        np.asarray(cols[4], dtype=np.int64),
    )


def _fit_tree(obs: np.ndarray, actions: np.ndarray, allowed: np.ndarray, depth: int, names: Any,
              cost: np.ndarray, weight: np.ndarray | None = None,
              balanced: bool = False) -> DistilledGate:  # fmt: skip
    from sklearn.tree import DecisionTreeClassifier

    tree = DecisionTreeClassifier(
        max_depth=depth,
        random_state=0,
        min_samples_leaf=20,
        class_weight="balanced" if balanced else None,
    )
    tree.fit(obs[:, allowed], actions, sample_weight=weight)
    t = tree.tree_
    feature = np.where(t.feature >= 0, allowed[np.maximum(t.feature, 0)], -1).astype(np.int64)
    action = tree.classes_[np.argmax(t.value[:, 0, :], axis=1)].astype(np.int64)
    left, right = t.children_left.astype(np.int64), t.children_right.astype(np.int64)
    threshold = t.threshold.astype(np.float32)
    feature, threshold, left, right, action = _pruned(feature, threshold, left, right, action)
    return DistilledGate(
        feature, threshold, left, right, action, names, _path_ops(feature, left, right, cost)
    )


@dataclass(frozen=True)
class DistillArm:
    """One arm a gate is distilled on: its selector env, the tasks the tree is fitted on
    (``tasks``) and chosen on (``validation``), and its episode budget."""

    env: MethodSelectEnv
    tasks: tuple[np.ndarray, np.ndarray]
    validation: tuple[np.ndarray, np.ndarray]
    max_steps: int


def collect(
    env: MethodSelectEnv, policy: Any, tasks: tuple[np.ndarray, np.ndarray], max_steps: int
) -> np.ndarray:
    """The observations ``policy`` meets on ``tasks`` (before each of its steps), ``(N, size)``."""
    from .rollout import rollout

    seen: list[np.ndarray] = []
    rollout(env, policy, tasks, max_steps, seen=seen)
    return np.concatenate(seen)


def _collect_all(arms: list[DistillArm], policy: Any) -> np.ndarray:
    """:func:`collect` on every arm's fitting tasks, concatenated."""
    return np.concatenate([collect(a.env, policy, a.tasks, a.max_steps) for a in arms])


def _dagger(
    arms: list[DistillArm], agent: Any, fit: Any, rounds: int,
    start: tuple[np.ndarray, tuple[np.ndarray, np.ndarray]],
) -> DistilledGate:  # fmt: skip
    """``rounds`` fits, each adding the states the previous tree visits, labelled by the agent."""
    states, (labels, weights) = start
    gate = fit(states, labels, weight=weights)
    for _ in range(rounds - 1):
        new = _collect_all(arms, gate)
        more, more_w = _act(agent, new)
        states = np.concatenate([states, new])
        labels, weights = np.concatenate([labels, more]), np.concatenate([weights, more_w])
        gate = fit(states, labels, weight=weights)
    return gate


def _act(policy: Any, obs: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The agent's actions at ``obs`` and how sure it is of each: ``2 |p - 1/2|`` of its
    greedy action's probability ``p`` (an SB3 policy with two actions; else all ones), so
    that the states where the agent hardly cares weigh little."""
    actions = np.asarray(policy.predict(obs, deterministic=True)[0]).reshape(-1).astype(np.int64)
    weights = np.ones(actions.shape[0])
    net = getattr(policy, "policy", None)
    if net is not None and hasattr(net, "get_distribution"):
        import torch

        with torch.no_grad():
            dist = net.get_distribution(torch.as_tensor(obs, dtype=torch.float32))
            probs = dist.distribution.probs.numpy()
        if probs.shape[1] == 2:
            weights = np.abs(probs[:, 1] - probs[:, 0]) + 1e-3
    return actions, weights


def distill(
    env: MethodSelectEnv,
    agent: Any,
    tasks: tuple[np.ndarray, np.ndarray],
    validation: tuple[np.ndarray, np.ndarray],
    max_steps: int,
    max_ops: int,
    depths: tuple[int, ...] = (1, 2, 3, 4),
    rounds: int = 3,
) -> tuple[DistilledGate, list[dict[str, Any]]]:
    """The distilled gate of ``agent`` whose decision costs at most ``max_ops``.

    Candidates: every tree depth in ``depths`` times every bound on the features' extra cost
    (only the features of extra cost ``<= c`` offered) times the class weights (as labelled, or
    balanced, which moves the thresholds where the agent chooses one method rarely), each
    fitted by :func:`_dagger` on ``tasks``; the candidate kept is the one with the fewest mean
    iterations on the ``validation`` tasks (failures counted at the budget, so this weighs
    success too), then the most solved, then the fewest ops. Returns it and every candidate's
    record.
    """
    arm = DistillArm(env, tasks, validation, int(max_steps))
    return distill_arms([arm], agent, max_ops, depths, rounds)


def distill_arms(
    arms: list[DistillArm],
    agent: Any,
    max_ops: int,
    depths: tuple[int, ...] = (1, 2, 3, 4),
    rounds: int = 3,
) -> tuple[DistilledGate, list[dict[str, Any]]]:
    """:func:`distill` on several arms at once: one tree fitted on the states of all of them
    and chosen by its validation tasks of all of them (their mean success and mean iterations,
    each arm weighing alike). The arms must share one observation layout (the robot-agnostic
    one, for different arms); a feature's cost is its largest on any of them."""
    first = arms[0].env
    names = feature_names(first.core.layout, first.methods)
    for a in arms[1:]:
        if feature_names(a.env.core.layout, a.env.methods) != names:
            raise InvalidInputError(
                f"distill: the selector env of {a.env.robot_name} observes other features than "
                f"that of {first.robot_name} (distil across arms on the agnostic observation)"
            )
    cost = np.max([feature_ops(a.env.core.layout, a.env.robot.n) for a in arms], axis=0)
    start_states = _collect_all(arms, agent)
    start = (start_states, _act(agent, start_states))
    found: list[tuple[tuple[float, float, int], DistilledGate, dict[str, Any]]] = []
    bounds = sorted({int(c) for c in cost if 0 <= c <= max_ops - 1})
    for bound, depth, balanced in itertools.product(bounds, depths, (False, True)):
        allowed = np.flatnonzero((cost >= 0) & (cost <= bound))
        fit = functools.partial(
            _fit_tree, allowed=allowed, depth=depth, names=names, cost=cost, balanced=balanced
        )
        gate = _dagger(arms, agent, fit, rounds, start)
        if gate.ops <= max_ops:
            record = {"feature_cost": bound, "depth": depth, "balanced": balanced}
            found.append(_scored(arms, gate, {**record, "refined": False}))
    if not found:
        raise InvalidInputError(f"no tree fits in {max_ops} operations")
    found.sort(key=lambda item: item[0])
    for _, gate, record in found[:REFINED]:
        tuned = _refine(arms, gate, start_states, cost)
        found.append(_scored(arms, tuned, {**record, "refined": True}))
    best = min(found, key=lambda item: item[0])
    return best[1], [record for _, _, record in found]


def _scored(
    arms: list[DistillArm], gate: DistilledGate, record: dict[str, Any]
) -> tuple[tuple[float, float, int], DistilledGate, dict[str, Any]]:
    """(ranking key, gate, record with its validation outcome: the means over the arms)."""
    from .rollout import rollout

    outs = [rollout(a.env, gate, a.validation, a.max_steps, "all") for a in arms]
    success = float(np.mean([out["success"].mean() for out in outs]))
    its = float(np.mean([out["iterations"].mean() for out in outs]))
    record = {**record, "ops": gate.ops, "success": success, "mean_iterations": its}
    return (its, -success, gate.ops), gate, record


#: How many of the best candidates get their thresholds refined (:func:`_refine`).
REFINED = 3


def _refine(
    arms: list[DistillArm], gate: DistilledGate, states: np.ndarray, cost: np.ndarray
) -> DistilledGate:
    """The tree with each test's threshold (root first) moved to the one of 19 quantiles of its
    feature over ``states`` (or kept) that gives the fewest mean iterations on the arms'
    fitting tasks.

    The agent's decisions fix the tree's shape and features; where a threshold's Gini optimum
    and the task outcome disagree (a flat split that the agent's labels leave undetermined),
    the outcome decides. The result is a tree of the same shape or, simplified, a smaller one
    (never a costlier one)."""
    from .rollout import rollout

    def score(g: DistilledGate) -> float:
        return float(
            np.mean([rollout(a.env, g, a.tasks, a.max_steps, "all")["iterations"].mean()
                     for a in arms])
        )  # fmt: skip

    best, best_score = gate, score(gate)
    for node in np.flatnonzero(gate.feature >= 0):
        values = np.quantile(states[:, gate.feature[node]], np.linspace(0.05, 0.95, 19))
        for value in np.unique(values.astype(np.float32)):
            threshold = best.threshold.copy()
            threshold[node] = value
            trial = replace(best, threshold=threshold)
            trial_score = score(trial)
            if trial_score < best_score:
                best, best_score = trial, trial_score
    space = arms[0].env.core.layout.space
    return _simplified(best, space.low, space.high, cost)


def _simplified(
    gate: DistilledGate, low: np.ndarray, high: np.ndarray, cost: np.ndarray
) -> DistilledGate:
    """``gate`` without the tests that no observation can fail (threshold at or above the
    feature's upper bound) or pass (below its lower bound), pruned and recounted; the
    decisions stay."""
    arrays = _pruned(gate.feature, gate.threshold, gate.left, gate.right, gate.action, low, high)
    feature, threshold, left, right, action = arrays
    ops = _path_ops(feature, left, right, cost)
    return replace(gate, feature=feature, threshold=threshold, left=left, right=right,
                   action=action, ops=ops)  # fmt: skip


#: First seed of the tasks a gate is distilled on (:data:`jacobian_ik.train.splits.DISTILL`).
DISTILL_SEED = DISTILL.start


def decision_budget(env: MethodSelectEnv) -> int:
    """The largest decision cost allowed: 10 % of one transpose iteration (the cheapest
    candidate's :func:`jacobian_ik.solvers.complexity.iteration_ops`), rounded down."""
    from ..solvers.complexity import iteration_ops

    return iteration_ops("transpose", env.robot.n, env.robot.m) // 10


def distill_model(
    robot: str,
    agent: Any,
    env_kwargs: dict[str, Any] | None = None,
    tasks: int = 1000,
    validation: int = 500,
    rounds: int = 3,
) -> tuple[DistilledGate, list[dict[str, Any]]]:
    """:func:`distill` with the package's task seeds and :func:`decision_budget` (torch
    single-threaded, as in training: its threads starve next to another busy process)."""
    import torch

    DISTILL.seeds(tasks, name="tasks")  # (kept within their splits, before any work)
    VALIDATION.seeds(validation, name="validation_episodes")
    torch.set_num_threads(1)
    from ..envs import SELECT_DEFAULTS
    from .rollout import held_out_tasks

    env = MethodSelectEnv(**dict(env_kwargs or {}, robot=robot))
    limit = int(SELECT_DEFAULTS[robot].max_episode_steps)
    train_tasks = held_out_tasks(env, tasks, DISTILL_SEED)
    val_tasks = held_out_tasks(env, validation, VALIDATION.start)
    return distill(env, agent, train_tasks, val_tasks, limit, decision_budget(env), rounds=rounds)


def pool_budget(pool: str, env_kwargs: dict[str, Any] | None = None) -> int:
    """The decision budget of a gate for every arm of ``pool``: the smallest
    :func:`decision_budget` of its training and held-out arms."""
    from .pools import pool_of

    return min(
        decision_budget(MethodSelectEnv(**arm.env_kwargs(env_kwargs)[0]))
        for arm in pool_of(pool).arms
    )


def distill_pool(
    pool: str,
    agent: Any,
    env_kwargs: dict[str, Any] | None = None,
    tasks: int = 300,
    validation: int = 200,
    rounds: int = 3,
) -> tuple[DistilledGate, list[dict[str, Any]]]:
    """:func:`distill_arms` on the training arms of ``pool`` (``tasks`` fitting tasks and
    ``validation`` validation tasks of each; the held-out arms are not seen) within
    :func:`pool_budget`, with the package's task seeds (torch single-threaded)."""
    import torch

    from .pools import pool_of
    from .rollout import held_out_tasks

    DISTILL.seeds(tasks, name="tasks")
    VALIDATION.seeds(validation, name="validation_episodes")
    torch.set_num_threads(1)
    arms = []
    for arm in pool_of(pool).train:
        kwargs, limit = arm.env_kwargs(env_kwargs)
        env = MethodSelectEnv(**kwargs)
        arms.append(
            DistillArm(
                env,
                held_out_tasks(env, tasks, DISTILL_SEED),
                held_out_tasks(env, validation, VALIDATION.start),
                limit,
            )
        )
    return distill_arms(arms, agent, pool_budget(pool, env_kwargs), rounds=rounds)


#: The field of ``distilled.json`` holding :func:`model_fingerprint` of its model.
FINGERPRINT = "model_weights_sha256"

#: Largest weights member (``policy.pth``) of a model.zip that is fingerprinted.
MAX_WEIGHTS_BYTES = 256 << 20


def model_fingerprint(path: str | Path) -> str:
    """The sha256 of a saved SB3 model's weights (the ``policy.pth`` member of its zip, which
    shipping with :func:`jacobian_ik.train.runs.copy_portable` keeps byte for byte): what
    ties a ``distilled.json`` to the model it was distilled from. Read without unpickling."""
    import hashlib
    import zipfile

    path = Path(path)
    if not path.is_file():
        raise InvalidInputError(f"no model at {path} to fingerprint")
    try:
        with zipfile.ZipFile(path) as archive:
            info = archive.getinfo("policy.pth")
            if info.file_size > MAX_WEIGHTS_BYTES:
                raise InvalidInputError(f"{path}: policy.pth larger than {MAX_WEIGHTS_BYTES} bytes")
            digest = hashlib.sha256()
            with archive.open(info) as f:
                for chunk in iter(lambda: f.read(1 << 20), b""):
                    digest.update(chunk)
    except (zipfile.BadZipFile, KeyError, OSError) as exc:
        raise InvalidInputError(f"{path}: not an SB3 model.zip with policy.pth ({exc})") from None
    return digest.hexdigest()


def save_distilled(gate: DistilledGate, path: str | Path, extra: dict[str, Any]) -> Path:
    """Write ``gate`` (and ``extra``: how it was made) as JSON, atomically; returns the path.

    ``extra["model"]``, where given, is the file name of the model beside ``path`` that the
    gate was distilled from: its :func:`model_fingerprint` is recorded as ``FINGERPRINT``, and
    :func:`load_distilled` refuses the file once that model has changed (a retrain)."""
    path = Path(path)
    record = {**gate.to_json(), **extra}
    if "model" in extra:
        record[FINGERPRINT] = model_fingerprint(_model_beside(path, extra["model"]))
    atomic_write_text(path, json.dumps(record, indent=2) + "\n")
    return path


def _model_beside(path: Path, name: Any) -> Path:
    """The model a gate file names: a plain file name in the file's own directory."""
    if not isinstance(name, str) or not name or Path(name).name != name or name in (".", ".."):
        raise InvalidInputError(f"{path}: `model` must be a file name beside it, got {name!r}")
    return path.parent / name


def _read_json(path: Path) -> Any:
    """The JSON of a gate file, at most :data:`MAX_FILE_BYTES`; InvalidInputError for a
    missing, oversized, empty, malformed or too deeply nested file."""
    if not path.is_file():
        raise InvalidInputError(f"no distilled gate at {path}")
    try:
        with path.open("rb") as f:
            raw = f.read(MAX_FILE_BYTES + 1)
        if len(raw) > MAX_FILE_BYTES:
            raise InvalidInputError(f"{path}: not a distilled gate (over {MAX_FILE_BYTES} bytes)")
        return json.loads(raw.decode())
    except (ValueError, RecursionError, OSError) as exc:  # JSONDecodeError, UnicodeDecodeError
        raise InvalidInputError(f"{path}: not a distilled gate (not JSON: {exc})") from None


def load_distilled(path: str | Path, check_model: bool = True) -> DistilledGate:
    """A distilled gate from its JSON file, checked (:meth:`DistilledGate.from_json`).

    Args:
        path: The ``distilled.json``.
        check_model: The file must name the model beside it it was distilled from (``model``)
            and that model's :func:`model_fingerprint` (``FINGERPRINT``, written by
            :func:`save_distilled`); a file without them, or of another model (a retrain into
            the same directory), is refused. False: a gate on its own.

    Raises:
        InvalidInputError: naming the file and the field.
    """
    path = Path(path)
    data = _read_json(path)
    gate = DistilledGate.from_json(data, str(path))
    if check_model:
        model = _model_beside(path, data.get("model"))
        recorded, found = data.get(FINGERPRINT), model_fingerprint(model)
        if recorded != found:
            why = (
                f"records no fingerprint of its model ({FINGERPRINT}: from an older version)"
                if recorded is None
                else f"was distilled from another model than {model} (its weights changed)"
            )
            raise InvalidInputError(
                f"{path} {why}; distill it again (`jacobian-ik distill --model {model}`) "
                "or delete it"
            )
    return gate
