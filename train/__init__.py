"""Training of the method selector and the reach agents, and the command line.

The package's version is :func:`jacobian_ik.train.runs.package_version` (the installed
distribution's metadata; ``jacobian-ik --version`` prints it).
"""
