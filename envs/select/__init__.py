"""The method-selector family: :class:`~.core.SelectCore` (``N`` IK tasks, batch-first), the
single env (:mod:`.env`, the core at ``N = 1``), the native vector env (:mod:`.vector`), the
compiled arithmetic (:mod:`.kernel`), the observation (:mod:`.layout`) and the hand-written
gates (:mod:`.gates`). It imports :mod:`jacobian_ik.envs.common`, never
:mod:`jacobian_ik.envs.reach`."""
