"""Every error urvel reports to the user, and the exit code each one ends with (urvel.cli ``guarded``).

``UrvelError`` is the base: the CLI prints ``error: <message>`` on one line and exits with the
class's ``exit_code``. Bad input (``ScenarioError``) is 2; a run that could not finish (``RunError``:
I/O, a folder that cannot be used) is 1. Stop signals are not errors: urvel.signals gives 128 + N.

The robot errors below (``UnknownRobot``, ``FrameNotFound``, ``UrdfModelError``) are plain
``ValueError``s about a model, without a file or key: ``plan.build_robot`` turns each into a
ScenarioError that names the scenario and its key. This module imports only the standard library, so
the CLI can import it before knowing which command runs.
"""

from __future__ import annotations


class UrvelError(Exception):
    """A failure the CLI reports as one line ``error: <message>`` and ``exit_code``."""

    exit_code = 1


class ScenarioError(UrvelError, ValueError):
    """Bad input: a file, a key path inside it, and what is wrong. Printed as one line, exit code 2."""

    exit_code = 2

    def __init__(self, file: str, key: str, what: str):
        super().__init__(f"{file}: {key}: {what}" if key else f"{file}: {what}")
        self.file, self.key, self.what = file, key, what


class RunError(UrvelError, RuntimeError):
    """A run or report that could not finish: I/O, a folder that cannot be written or used, a figure that
    could not be drawn. Exit code 1."""

    exit_code = 1


class FolderInUse(RunError):
    """Another process holds the run or sweep folder's lock. Exit code 1."""


class UnknownRobot(ValueError):
    """A robot model name that is not in the registry."""


class FrameNotFound(ValueError):
    """A frame name that the model does not have."""


class UrdfModelError(ValueError):
    """Pinocchio could not build a model from the text: its message, on one line."""
