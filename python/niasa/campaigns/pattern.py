"""The step pattern of a campaign: passes of steps up and back along the travel."""

from __future__ import annotations

import operator
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from niasa.errors import ParameterError

__all__ = ["StepPattern"]


@dataclass(frozen=True)
class StepPattern:
    """``passes`` repetitions of ``up`` steps forward then ``back`` steps backward.

    The paper's experiments use ``StepPattern(up=5, back=5, passes=25)`` (250 steps of 5 mm over
    a 25 mm section) and ``passes=50`` (500 steps).

    Parameters
    ----------
    up : int, default 5
        Steps in the direction of the move's distance per pass.
    back : int, default 5
        Steps in the opposite direction per pass.
    passes : int, default 25
        Number of passes; each pass is an independent chain of steps (see :func:`campaign`).
    """

    up: int = 5
    back: int = 5
    passes: int = 25

    def __post_init__(self) -> None:
        for name in ("up", "back", "passes"):
            value = getattr(self, name)
            try:
                value = operator.index(value)
            except TypeError:
                raise ParameterError(
                    f"invalid {name} = {value!r}: must be an integer", name
                ) from None
            if value < 0:
                raise ParameterError(f"invalid {name} = {value}: must be >= 0", name)
            object.__setattr__(self, name, value)
        if self.up + self.back == 0:
            raise ParameterError("invalid pattern: up + back must be >= 1", "pattern")
        if self.passes == 0:
            raise ParameterError("invalid passes = 0: must be >= 1", "passes")

    @property
    def steps_per_pass(self) -> int:
        """Steps in one pass."""
        return self.up + self.back

    @property
    def steps(self) -> int:
        """Steps in all passes."""
        return self.passes * self.steps_per_pass

    def positions(self, origin: float, distance: float) -> NDArray[np.float64]:
        """Start [m] of one pass, then the target of each of its steps [m]."""
        k = np.concatenate([np.arange(self.up + 1), self.up - np.arange(1, self.back + 1)]).astype(
            np.float64
        )
        return origin + distance * k
