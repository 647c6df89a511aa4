"""Every exception and warning of smtrack_blocks, in one module.

Each is also importable where it is raised (``smtrack_blocks.metrics.
ConvergenceWarning`` is this module's), and as ``sb.errors.<Name>``.
"""

from __future__ import annotations

__all__ = ["ParameterError", "AlgebraicLoopError", "UnsupportedBlockError",
           "LaneUnsupported", "IntegratorsMissing", "UnsafeCacheError",
           "DeadlineExceeded", "FMUError", "FMUExportError", "SweepError",
           "ConvergenceWarning", "EngineFallbackWarning",
           "FMUStandardWarning"]


# -- the model -----------------------------------------------------------------

class ParameterError(ValueError):
    """A block parameter broke its rule (the message names it)."""


class AlgebraicLoopError(ValueError):
    """Feed-through blocks form a cycle (the message names them)."""


# -- the compiled engine ------------------------------------------------------

class UnsupportedBlockError(TypeError):
    """A subsystem the compiled engine cannot fuse (the message names it).

    Attributes
    ----------
    block : str or None
        Dotted path of the subsystem in the diagram.
    reason : str
        Why, in a few words (``"is discrete-time (dt = 0.1)"``).
    """

    def __init__(self, message: str, block: str | None = None,
                 reason: str | None = None):
        super().__init__(message)
        self.block = block
        self.reason = message if reason is None else reason


class LaneUnsupported(ValueError):
    """A kernel the lane rewrite cannot take (the reason is the message)."""


class IntegratorsMissing(ImportError):
    """The C library was not built (no C compiler at install time)."""


class UnsafeCacheError(PermissionError):
    """The kernel cache can be written by another user."""


class DeadlineExceeded(RuntimeError):
    """A run given a time budget (:func:`smtrack_blocks.framework.fixed_step_solvers.with_deadline`)
    was not done in it."""


# -- FMUs -----------------------------------------------------------------------

class FMUError(RuntimeError):
    """An FMU could not be loaded or reported an error.

    Attributes
    ----------
    messages : list of str
        The FMU's own log messages (most recent last).
    """

    def __init__(self, message: str, messages=()):
        self.messages = list(messages)
        if self.messages:
            message += "\nFMU log:\n  " + "\n  ".join(self.messages)
        super().__init__(message)


class FMUExportError(RuntimeError):
    """An FMU could not be exported (the message says what to fix)."""


# -- sweeps -------------------------------------------------------------------------

class SweepError(RuntimeError):
    """A sweep could not go on (no workers, a lost scheduler); what was
    saved stays saved."""


# -- warnings -----------------------------------------------------------------------

class ConvergenceWarning(UserWarning):
    """A figure's error estimate exceeds the tolerance asked for."""


class EngineFallbackWarning(UserWarning):
    """``engine='auto'`` ran a diagram on python-control: the message names
    the block the compiled engine could not fuse, and why."""


class FMUStandardWarning(UserWarning):
    """An FMU breaks a rule of the FMI standard that does not stop it from
    loading here (the message names the variable and the rule)."""
