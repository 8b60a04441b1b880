"""What both env families use: argument checks (:mod:`.checks`), per-robot defaults
(:mod:`.defaults`), task-space arithmetic and goal sampling (:mod:`.sampling`), the rewards
(:mod:`.rewards`), layout helpers (:mod:`.layout`), rendering (:mod:`.rendering`, drawn through
:mod:`.trail`), the engine choice and shared constants (:mod:`.engine`) and the lockstep
vector-env base (:mod:`.vector`). Nothing here imports :mod:`jacobian_ik.envs.reach` or
:mod:`jacobian_ik.envs.select`."""
