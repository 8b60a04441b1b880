"""The paper study: Duleba & Opalka's measures, complexity counts, data and reproduction.

This subpackage is about the paper's four robots and its Tables 1-6 / Figures 1-4; the solver
library itself (:mod:`jacobian_ik.solvers`) does not import it.
"""
