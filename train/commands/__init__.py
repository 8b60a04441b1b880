"""The subcommands of ``jacobian-ik``: one module each, with its ``run(args)`` and printers.

The library functions they call stay in their layers (:mod:`jacobian_ik.solvers.paper`,
:func:`jacobian_ik.envs.reach.evaluate.evaluate`, :mod:`jacobian_ik.train.selector`,
:mod:`jacobian_ik.train.training`); these modules only turn arguments into calls and results
into text, JSON and plots.
"""
