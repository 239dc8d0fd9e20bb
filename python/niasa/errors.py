"""Exceptions raised by niasa.

Every error is a :class:`NiasaError`; each also inherits the matching built-in so that
``except ValueError`` keeps working.
"""

from __future__ import annotations

__all__ = [
    "CheckpointError",
    "DivergenceError",
    "InternalError",
    "NiasaError",
    "ParameterError",
    "ResultFileError",
]


class NiasaError(Exception):
    """Base class of niasa's errors."""


class ParameterError(NiasaError, ValueError):
    """A parameter is non-finite, out of range, or inconsistent with another.

    Attributes
    ----------
    parameter : str
        Name of the offending parameter, as the public API spells it.
    """

    def __init__(self, message: str, parameter: str = "") -> None:
        super().__init__(message)
        self.parameter = parameter


class DivergenceError(NiasaError, ArithmeticError):
    """The simulated state became non-finite or left the plausible range.

    Attributes
    ----------
    time : float
        Simulated time at which divergence was detected [s].
    sample : int
        Control-sample index at which divergence was detected.
    """

    def __init__(self, message: str, time: float = float("nan"), sample: int = -1) -> None:
        super().__init__(message)
        self.time = time
        self.sample = sample


class InternalError(NiasaError, RuntimeError):
    """A bug inside niasa-core (a caught Rust panic). Please report it."""


class ResultFileError(NiasaError, ValueError):
    """A saved campaign result is not one, is corrupt (its content digest does not match), or a
    directory does not hold exactly one.

    Attributes
    ----------
    path : str
        The file or directory.
    """

    def __init__(self, message: str, path: str = "") -> None:
        super().__init__(message)
        self.path = path


class CheckpointError(NiasaError, ValueError):
    """A campaign checkpoint is corrupt or was written by a different campaign.

    Attributes
    ----------
    path : str
        The checkpoint file.
    """

    def __init__(self, message: str, path: str = "") -> None:
        super().__init__(message)
        self.path = path
