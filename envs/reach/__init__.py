"""The reach family: :class:`~.core.ReachCore` (``N`` reach tasks, batch-first), the single env
(:mod:`.env`, the core at ``N = 1``), the native vector env (:mod:`.vector`, the core at
``N = num_envs``), the compiled step (:mod:`.kernel`), the observation (:mod:`.layout`), the
scripted Jacobian policies (:mod:`.policy`), the wrappers that record their method
(:mod:`.wrappers`) and the evaluation of every policy (:mod:`.evaluate`). It imports
:mod:`jacobian_ik.envs.common`, never :mod:`jacobian_ik.envs.select`."""
