"""Errors that tell the user what to change.

Every error raised at a boundary (config files, CLI arguments, data files, save files) is a
`WindscoutError`: the CLI prints its one-line message and exits with code 2, never a traceback.
`Terminated` is SIGTERM as an exception (the CLI's one handler raises it; exit code 143).
"""

from __future__ import annotations


class WindscoutError(ValueError):
    """A problem with the user's input; the message names the field and what is allowed."""


class ConfigError(WindscoutError):
    """A scenario or experiment config is malformed, wrong-typed or inconsistent."""


class DataFileError(WindscoutError):
    """A data file (drag table, wind grid, save file) is missing, malformed or truncated."""


class InvalidActionError(WindscoutError):
    """`step` was called with an action the action mask forbids."""


class ResetNeededError(WindscoutError):
    """`step` was called with no episode running: before the first `reset`, or after the
    episode ended (terminated or truncated); call `reset` first."""


class Terminated(BaseException):
    """SIGTERM, raised in the main thread like Ctrl-C's KeyboardInterrupt (not an Exception,
    so no `except Exception` swallows it); the CLI installs the one handler that raises it
    (`cli.root.sigterm_raises`) around every command."""
