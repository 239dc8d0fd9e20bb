"""A structural mode between the motor and the load: the two-mass model of a direct-drive
stage (:class:`Mode`, the ``mode`` of a :class:`~niasa.Stage`)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

from niasa._model import Model
from niasa._params import param
from niasa.errors import ParameterError

__all__ = ["Mode"]


@dataclass(frozen=True, repr=False)
class Mode(Model):
    """A structural mode: the stage's moving mass ``M`` split into a motor mass and a load mass
    coupled by a spring and a damper.

    The **motor** mass ``(1 - mass_ratio) M`` carries the coil and receives the motor force
    (with the stage's bias force and force noise, amplifier effects). The **load** mass
    ``mass_ratio × M`` carries the table, the encoder scale and the bearings: the encoder
    measures the load, the friction and the viscous term act on it. The spring and damper give
    the free-free mode ``frequency_hz`` with damping ratio ``damping``: ``k = (2π f)² μ``,
    ``c = 2 ζ (2π f) μ``, ``μ`` the reduced mass. Below the mode the stage moves as the rigid
    stage of mass ``M``. niasa-core discretises the linear part exactly over each plant substep
    (and over each period in :func:`niasa.linear_loop`, so tuning and loop transmissions see the
    resonance); the friction acts on the load between the exact flows.

    Parameters
    ----------
    frequency_hz : float
        Free-free natural frequency of the mode [Hz], > 0.
    damping : float
        Damping ratio of the coupling [-], 0 <= damping < 10.
    mass_ratio : float
        Load mass over the moving mass [-], strictly between 0 and 1.
    """

    kind: ClassVar[str] = "Mode"

    frequency_hz: float = param("Hz")
    damping: float = param()
    mass_ratio: float = param()

    def _check(self) -> None:
        if not self.frequency_hz > 0:
            raise ParameterError(
                f"invalid frequency_hz = {self.frequency_hz} Hz: must be > 0", "frequency_hz"
            )
        if not 0 <= self.damping < 10:
            raise ParameterError(f"invalid damping = {self.damping}: must be in [0, 10)", "damping")
        if not 0 < self.mass_ratio < 1:
            raise ParameterError(
                f"invalid mass_ratio = {self.mass_ratio}: the load's share of the moving mass "
                "must lie strictly between 0 and 1",
                "mass_ratio",
            )
