"""Hand-written method gates for the selector env: the baselines a learned selector must beat.

Every gate is a function of the selector observation alone (:class:`SelectLayout`), with
Stable-Baselines3's ``predict`` signature, so gates and trained agents run through the same
evaluation loop, batched or not.

=================  ==========================================================================
rule               action
=================  ==========================================================================
``"transpose"``    always the Jacobian transpose (eq 7)
``"mlm"``          always modified Levenberg-Marquardt (eq 8)
``"paper_gate"``   mLM; one transpose step whenever the last mLM step did not shorten the
                   distance (the paper's advice, section 3; "did not shorten" rather than
                   "lengthened", because under the step rule an uphill mLM direction gives
                   ``xi = 0``, a step that leaves the distance unchanged)
``"safeguard"``    mLM unless the ``O(m^2)`` test ``<e, M B e> <= 0`` says its step would
                   ascend (the sign of the ``cosine`` feature), then the transpose
``"greedy"``       the candidate whose predicted motion ``M B e`` is best aligned with ``e``
any method name    always that method (e.g. ``"pinv"`` in an env whose action set holds it)
=================  ==========================================================================
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ...models import InvalidInputError
from ..common.checks import check_methods, check_observation
from .layout import SelectLayout

__all__ = ["GATES", "GatePolicy"]

#: The gate rules besides "always method X".
GATES = ("paper_gate", "safeguard", "greedy")


class GatePolicy:
    """A scripted selector: one of :data:`GATES`, or always one method of the action set.

    Args:
        methods: The env's action set (``env.unwrapped.methods``).
        layout: The env's :class:`SelectLayout` or :class:`AgnosticLayout`
            (``env.unwrapped.layout``; the gates read only blocks both have).
        rule: A rule of :data:`GATES` (these need ``"transpose"`` and ``"mlm"`` in ``methods``)
            or a method name of ``methods``.
    """

    def __init__(self, methods: tuple[str, ...], layout: SelectLayout, rule: str) -> None:
        self.methods = check_methods(methods)
        if not isinstance(layout, SelectLayout) or layout.size_of("cosine") != len(self.methods):
            raise InvalidInputError(
                f"`layout` must be the SelectLayout of an env with {len(self.methods)} methods, "
                f"got {layout!r}"
            )
        self.layout = layout
        if not isinstance(rule, str):
            raise InvalidInputError(f"`rule` must be a gate or method name, got {rule!r}")
        self.rule = rule
        if rule in GATES:
            missing = {"transpose", "mlm"} - set(self.methods)
            if missing:
                raise InvalidInputError(
                    f"gate {rule!r} needs 'transpose' and 'mlm' in the action set, "
                    f"got {self.methods}"
                )
            self.transpose = self.methods.index("transpose")
            self.mlm = self.methods.index("mlm")
        elif rule not in self.methods:
            raise InvalidInputError(
                f"unknown rule {rule!r}; known: {', '.join(GATES + self.methods)}"
            )

    @classmethod
    def for_env(cls, env: Any, rule: str) -> GatePolicy:
        """The gate for a selector env (wrapped or not)."""
        base = getattr(env, "unwrapped", env)
        return cls(base.methods, base.layout, rule)

    def __repr__(self) -> str:
        return f"GatePolicy({self.rule!r}, methods={self.methods})"

    def predict(
        self,
        observation: Any,
        state: Any = None,
        episode_start: Any = None,
        deterministic: bool = True,
    ) -> tuple[np.ndarray, Any]:
        """Actions ``(...)`` int64 for observations ``(..., size)``; returns ``(action, state)``.

        The observation must be real, finite, within ``+-1e9`` and of shape ``(..., size)``,
        else :class:`jacobian_ik.models.InvalidInputError`.
        """
        obs = check_observation("observation", observation, self.layout.size)
        lead = obs.shape[:-1]
        if self.rule not in GATES:
            return np.full(lead, self.methods.index(self.rule), dtype=np.int64), state
        lay = self.layout
        cosine = lay.read(obs, "cosine")
        if self.rule == "greedy":
            pick = np.where(
                cosine[..., self.transpose] > cosine[..., self.mlm], self.transpose, self.mlm
            )
        elif self.rule == "safeguard":
            pick = np.where(cosine[..., self.mlm] <= 0.0, self.transpose, self.mlm)
        else:  # paper_gate
            last = lay.read(obs, "last_action")[..., self.mlm] > 0.5
            stuck = lay.read(obs, "last_progress")[..., 0] <= 0.0
            pick = np.where(last & stuck, self.transpose, self.mlm)
        return np.asarray(pick, dtype=np.int64).reshape(lead), state
