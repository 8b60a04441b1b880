"""Training of the method selector and the command line."""

from importlib.metadata import PackageNotFoundError, version

try:
    #: The installed distribution's version (``jacobian-ik --version`` prints it).
    __version__ = version("jacobian-ik")
except PackageNotFoundError:  # imported from a source tree that was never installed
    __version__ = "0+unknown"
