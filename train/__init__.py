"""Training of the method selector and the command line."""
