"""Crossovers: where a loop transmission's magnitude ``|L|`` passes through 1.

The bandwidth a servo engineer reads is the lowest downward crossover, and the phase margin is
``180° + ∠L`` there. Both :class:`~niasa.LoopTransmission` (measured or analytic loops) and the
PID tuner (which checks its result on the discrete loop) read them here.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray

__all__ = ["Crossover", "bandwidth", "crossings", "wrap_deg"]


@dataclass(frozen=True)
class Crossover:
    """A frequency where ``|L|`` passes through 1.

    Attributes
    ----------
    freq_hz : float
        Crossing frequency [Hz], interpolated linearly in log-frequency and dB.
    direction : {"down", "up"}
        ``"down"``: ``|L|`` falls through 1 with rising frequency; ``"up"``: it rises through 1.
    phase_margin_deg : float
        ``180° + ∠L`` there, wrapped to (-180, 180] [deg].
    """

    freq_hz: float
    direction: Literal["down", "up"]
    phase_margin_deg: float


def wrap_deg(x: NDArray[np.float64] | float) -> Any:
    """Wrap angles [deg] to (-180, 180]."""
    return 180.0 - np.mod(180.0 - np.asarray(x, dtype=np.float64), 360.0)


def crossings(freqs: ArrayLike, loop: ArrayLike) -> list[Crossover]:
    """Every frequency where ``|L|`` passes through 1, with its direction, increasing.

    Parameters
    ----------
    freqs : array_like
        Frequencies [Hz], increasing.
    loop : array_like of complex
        Loop transmission ``L`` [-] at ``freqs``.
    """
    big_l = np.asarray(loop, dtype=np.complex128)
    mag = 20.0 * np.log10(np.abs(big_l))
    logf = np.log10(np.asarray(freqs, dtype=np.float64))
    ph = np.rad2deg(np.unwrap(np.angle(big_l)))
    out: list[Crossover] = []
    for k in range(len(mag) - 1):
        a, b = mag[k], mag[k + 1]
        if (a > 0) == (b > 0) or not (np.isfinite(a) and np.isfinite(b)):
            continue
        w = a / (a - b)
        f = 10.0 ** (logf[k] + w * (logf[k + 1] - logf[k]))
        pm = float(wrap_deg(180.0 + ph[k] + w * (ph[k + 1] - ph[k])))
        out.append(Crossover(float(f), "down" if a > 0 else "up", pm))
    return out


def bandwidth(found: list[Crossover]) -> Crossover | None:
    """The lowest downward crossover of ``found``, or None when there is none or the first
    crossing is upward (``|L| < 1`` already at the lowest frequency)."""
    if not found or found[0].direction != "down":
        return None
    return found[0]
