"""The error every run-time failure becomes: one line on stderr and exit code 1 (urvel.cli)."""


class RunError(RuntimeError):
    """A run that could not finish: I/O (a folder that cannot be written or is in use) or divergence."""
