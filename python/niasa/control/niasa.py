"""PID + NIASA (the paper's eq. 4): the integral rate grows with the model friction's slope.

One NIASA model update per sample from the measured position increment (direction kept when the
measurement does not change; the slope is taken after the update); see niasa-core's
``control/niasa.rs``.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Any, ClassVar

from niasa import _core, _plausible
from niasa._args import reals
from niasa._model import Model
from niasa.control.pid import Pid
from niasa.errors import ParameterError

__all__ = ["Niasa"]


@dataclass(frozen=True, repr=False)
class Niasa(Model):
    """PID + NIASA: integral rate ``(ki + (1/tau_d) dF̂/dx) e`` (paper eq. 4).

    Parameters
    ----------
    pid : Pid
        The base PID.
    tau_d : float
        Design time constant [s] (the paper uses 0.01).
    sigma_hat : float
        Model contact stiffness [N/m] (the paper uses 4 N/µm = 4e6); 0 gives the base PID.
    fc_hat : float
        Model Coulomb level [N] (the paper uses 0.6).
    shape : float, default 1.0
        Model shape factor [-].
    """

    kind: ClassVar[str] = "Niasa"
    _units: ClassVar[dict[str, str]] = {
        "tau_d": "s",
        "sigma_hat": "N/m",
        "fc_hat": "N",
        "shape": "",
    }

    pid: Pid
    tau_d: float
    sigma_hat: float
    fc_hat: float
    shape: float = 1.0

    def __post_init__(self) -> None:
        if not isinstance(self.pid, Pid):
            raise ParameterError(f"invalid pid = {self.pid!r}: must be a niasa.Pid", "pid")
        reals(self, {"tau_d": "s", "sigma_hat": "N/m", "fc_hat": "N", "shape": ""})
        _core.validate_controller(self)
        _plausible.check(
            self, {"tau_d": "time_constant", "sigma_hat": "stiffness", "fc_hat": "force"}
        )

    def replace(self, **changes: Any) -> Niasa:
        """A copy with some parameters changed."""
        return dataclasses.replace(self, **changes)
