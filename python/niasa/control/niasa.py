"""PID + NIASA (the paper's eq. 4): the integral rate grows with the model friction's slope.

One NIASA model update per sample from the measured position increment (direction kept when the
measurement does not change; the slope is taken after the update); see niasa-core's
``control/niasa.rs``.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, ClassVar

from niasa import _core
from niasa._params import param
from niasa.control._base import ControlLaw
from niasa.control.pid import Pid, base
from niasa.errors import ParameterError
from niasa.friction import Dahl, shape_of

__all__ = ["PAPER_FC_HAT", "PAPER_SIGMA_HAT", "TAU_D", "Niasa"]

TAU_D: float = 0.01
"""The paper's NIASA design time constant [s] (sections 7.1, 7.2, 8)."""

PAPER_SIGMA_HAT: float = 4e6
"""The paper's model stiffness [N/m] (4 N/µm, section 7), about 46 % of the stage's identified
8.66 N/µm."""

PAPER_FC_HAT: float = 0.6
"""The paper's model Coulomb level [N] (section 7), about 94 % of the identified 0.64 N."""


def _paper_fractions() -> tuple[float, float]:
    """The paper's ``sigma_hat`` and ``fc_hat`` as fractions of the default stage's friction."""
    friction = _core.als130h()["friction"]
    sigma, fc = friction["sigma"], friction["fc"]
    return PAPER_SIGMA_HAT / sigma, PAPER_FC_HAT / fc


@dataclass(frozen=True, repr=False)
class Niasa(ControlLaw):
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

    pid: Pid = base()
    tau_d: float = param("s", quantity="time_constant")
    sigma_hat: float = param("N/m", quantity="stiffness")
    fc_hat: float = param("N", quantity="force")
    shape: float = param(default=1.0)

    @classmethod
    def for_stage(
        cls,
        pid: Pid,
        stage: Any,
        fraction: float | None = None,
        *,
        fc_fraction: float | None = None,
        tau_d: float = TAU_D,
    ) -> Niasa:
        """NIASA set from ``stage``'s own friction model, as the paper set it from its stage's.

        ``sigma_hat = fraction × presliding_stiffness`` and ``fc_hat = fc_fraction ×
        sliding_force`` of ``stage.friction`` (any model of the family; a Dahl stage's
        ``sigma`` and ``fc``).

        Parameters
        ----------
        pid : Pid
            The base PID.
        stage : Stage
            The stage whose friction sets the model (it must have friction).
        fraction : float, optional
            ``sigma_hat`` over the stage's pre-sliding stiffness [-], in (0, 1] for the paper's
            stability argument; default the paper's 4 / 8.66 = 0.462.
        fc_fraction : float, optional
            ``fc_hat`` over the stage's sliding force [-]; default the paper's 0.6 / 0.64 =
            0.9375.
        tau_d : float, default 0.01
            Design time constant [s].
        """
        friction = getattr(stage, "friction", None)
        if friction is None:
            raise ParameterError(
                "invalid stage: it has no friction to set NIASA's model from", "stage"
            )
        return cls._from_model(pid, friction, fraction, fc_fraction, tau_d)

    @classmethod
    def _from_model(
        cls,
        pid: Pid,
        friction: Any,
        fraction: float | None = None,
        fc_fraction: float | None = None,
        tau_d: float = TAU_D,
    ) -> Niasa:
        """:meth:`for_stage` on a friction model: what the compensators' default rules are given
        (the same model information and detuning NIASA gets)."""
        from niasa._args import finite_real

        frac, fc_frac = _paper_fractions()
        frac = frac if fraction is None else finite_real("fraction", fraction)
        fc_frac = fc_frac if fc_fraction is None else finite_real("fc_fraction", fc_fraction)
        for name, v in (("fraction", frac), ("fc_fraction", fc_frac)):
            if not v > 0:
                raise ParameterError(f"invalid {name} = {v}: must be > 0", name)
        return cls(
            pid,
            tau_d,
            frac * friction.presliding_stiffness,
            fc_frac * friction.sliding_force,
            shape_of(friction),
        )

    @property
    def dahl_model(self) -> Dahl:
        """NIASA's model as a Dahl friction model (``sigma_hat``, ``fc_hat``, ``shape``): what a
        model-based compensator given NIASA's information carries."""
        return Dahl(self.sigma_hat, self.fc_hat, self.shape)

    @classmethod
    def from_fit(
        cls,
        pid: Pid,
        fit: Any,
        fraction: float | None = None,
        *,
        fc_fraction: float | None = None,
        tau_d: float = TAU_D,
    ) -> Niasa:
        """NIASA set from an identified Dahl model (a successful :class:`~niasa.identify.DahlFit`):
        ``sigma_hat = fraction × fit.sigma``, ``fc_hat = fc_fraction × fit.fc``, the fit's
        shape; the fractions as :meth:`for_stage`. A fit that is not a success is refused."""
        if not all(hasattr(fit, a) for a in ("sigma", "fc", "shape", "success")):
            raise ParameterError(f"invalid fit = {fit!r}: must be a DahlFit", "fit")
        if not fit.success:
            raise ParameterError(
                f"invalid fit: not identified ({getattr(fit, 'reason', '') or 'no success'}); "
                "NIASA's model needs an identified sigma and fc",
                "fit",
            )
        model = Dahl(fit.sigma, fit.fc, fit.shape)
        return cls._from_model(pid, model, fraction, fc_fraction, tau_d)

    def _c_abi(
        self, pid: dict[str, float], period: float, delay: int
    ) -> tuple[str, dict[str, Any]] | None:
        model = {
            "sigma": self.sigma_hat,
            "fc": self.fc_hat,
            "shape": self.shape,
            "rate": self.sigma_hat / self.fc_hat,
            "unit_shape": self.shape == 1.0,
        }
        return "niasa", {"pid": pid, "slope_t": period / self.tau_d, "model": model}
