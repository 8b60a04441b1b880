"""Iterative IK methods of the paper (filled in by the solvers issue)."""
