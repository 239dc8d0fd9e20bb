"""The discrete PID of the paper's eq. 2, in force units (its output is a force command [N]).

The discrete form is documented in niasa-core's ``control/pid.rs``: backward-rectangular
integral on the current error, derivative of the error through a first-order low-pass.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, ClassVar, Literal

from niasa._params import as_is, instance_of, param
from niasa.control._base import ControlLaw
from niasa.control.tuning import tune_pid

if TYPE_CHECKING:
    from niasa.stage import Stage

__all__ = ["Pid", "base"]


@dataclass(frozen=True, repr=False)
class Pid(ControlLaw):
    """Discrete PID with filtered derivative and feedforward (paper eq. 2).

    Parameters
    ----------
    kp : float
        Proportional gain [N/m].
    ki : float
        Integral gain [N/(m·s)]; the paper ties it to NIASA as ``ki = kp / tau_d``.
    kd : float
        Derivative gain [N·s/m].
    derivative_cutoff : float or None, default None
        Corner of the derivative's first-order low-pass [Hz]; ``None`` is unfiltered.
    kvff : float, default 0.0
        Velocity feedforward [N·s/m].
    kaff : float, default 0.0
        Acceleration feedforward [N·s²/m]; the moving mass when tuned.
    feedforward_timing : {"interval", "sampled"}, default "interval"
        Which reference samples the feedforward uses. With ``d = stage.delay_samples`` and
        period ``T``, the command computed at sample ``k`` acts over the hold interval
        ``[(k+d)T, (k+d+1)T)``. ``"interval"``: the feedforward of that interval,
        ``kvff (r[k+d+1] - r[k+d])/T + kaff (v_ref[k+d+1] - v_ref[k+d])/T`` (the mean reference
        velocity and acceleration over it; a trajectory generator knows the reference ahead,
        and a simulation at rest starts with its delay line holding the first ``d`` intervals'
        feedforward). ``"sampled"``: ``kvff v_ref[k] + kaff a_ref[k]``, delayed with the
        feedback (niasa 0.1's form: it acts ``d`` samples plus half an interval late).
    ksff : float, default 0.0
        Snap feedforward [N·s⁴/m], interval timing only (``"sampled"`` refuses a non-zero
        ``ksff``): ``ksff (j_ref[k+d+1] - j_ref[k+d])/T``, the gain times the mean reference
        snap over the hold interval the command acts in, from the reference's jerk ``j_ref``
        [m/s³] (a :func:`~niasa.profiles.point_to_point` move carries it; any other reference
        with a non-zero ``ksff`` is refused). The held interval acceleration feedforward moves
        a mass ``kaff`` along the reference's velocity samples, so where the acceleration ramps
        its position leads by the trapezoid rule's error ``(T²/12)(a_ref − a_ref(0))``;
        ``ksff = −kaff T²/12`` removes it (see docs/concepts/timing.md). The embedded export
        refuses a non-zero ``ksff``.
    """

    kind: ClassVar[str] = "Pid"

    kp: float = param("N/m")
    ki: float = param("N/(m·s)")
    kd: float = param("N·s/m")
    derivative_cutoff: float | None = param("Hz", default=None)
    kvff: float = param("N·s/m", default=0.0)
    kaff: float = param("N·s²/m", default=0.0)
    feedforward_timing: Literal["interval", "sampled"] = param(default="interval", convert=as_is)
    ksff: float = param("N·s⁴/m", default=0.0)

    def to_control(self, stage: Stage) -> Any:
        """The discrete controller from error to force as a python-control ``TransferFunction``
        with ``dt = stage.period`` (needs the ``control`` extra).

        ``C(z) = kp + kI T z/(z-1) + kD (1-a)/T (z-1)/(z-a)``, ``a = exp(-2π f_d T)`` (0
        unfiltered): niasa-core's law (backward-rectangular integral on the current error,
        filtered backward-difference derivative). Feedforward, the integral's clamp and the
        computational delay are not part of it (:func:`niasa.linear_loop` has the whole loop).
        """
        import math

        from niasa._extras import require
        from niasa.errors import ParameterError

        if type(stage).__name__ != "Stage" or not hasattr(stage, "period"):
            raise ParameterError(f"invalid stage = {stage!r}: must be a niasa.Stage", "stage")
        control = require("control", "control", "Pid.to_control")
        T = stage.period
        a = (
            0.0
            if self.derivative_cutoff is None
            else math.exp(-2 * math.pi * self.derivative_cutoff * T)
        )
        z = control.tf([1.0, 0.0], [1.0], T)
        c = self.kp + self.ki * T * z / (z - 1) + self.kd * (1 - a) / T * (z - 1) / (z - a)
        return control.minreal(c, verbose=False) if a == 0.0 else c

    @classmethod
    def tune(
        cls,
        stage: Stage,
        crossover_hz: float,
        phase_margin_deg: float,
        integral_time: float = 0.01,
        derivative_cutoff: float | None = None,
        kvff: float = 0.0,
        kaff: float = 0.0,
        ksff: float = 0.0,
    ) -> Pid:
        """Loop-shape a PID to a crossover and phase margin on ``stage``'s discrete loop.

        ``kp`` and ``kd`` are solved exactly on the discrete rigid-body loop (ZOH plant,
        amplifier, computational delay, derivative filter) and the result is checked on that
        loop's own frequency response and closed-loop poles; see
        :func:`niasa.control.tuning.tune_pid`.

        Parameters
        ----------
        stage : Stage
            The stage; friction is ignored (rigid-body loop).
        crossover_hz : float
            Crossover frequency [Hz], below Nyquist.
        phase_margin_deg : float
            Phase margin at the crossover [deg], in (0, 90).
        integral_time : float, default 0.01
            ``kp / ki`` [s]; the paper's ``kI = kP / tau_d`` with tau_d = 0.01 s.
        derivative_cutoff : float, optional
            Derivative low-pass corner [Hz]; by default ``min(5 crossover_hz, sample_rate / 4)``.
        kvff : float, default 0.0
            Velocity feedforward [N·s/m].
        kaff : float, default 0.0
            Acceleration feedforward [N·s²/m] (the moving mass when tuned).
        ksff : float, default 0.0
            Snap feedforward [N·s⁴/m] (``−kaff T²/12`` cancels the interval acceleration
            feedforward's lead on a ramping acceleration).

        Raises
        ------
        ParameterError
            A target no PID can reach (the message gives the best achievable margin, or the
            highest reachable crossover), an ``integral_time`` so short that the solution is
            unstable or crosses ``|L| = 1`` below the target, or an invalid argument.
        """
        return tune_pid(
            cls,
            stage,
            crossover_hz,
            phase_margin_deg,
            integral_time=integral_time,
            derivative_cutoff=derivative_cutoff,
            kvff=kvff,
            kaff=kaff,
            ksff=ksff,
        )

    def _c_abi(
        self, pid: dict[str, float], period: float, delay: int
    ) -> tuple[str, dict[str, Any]] | None:
        return "pid", pid


def base() -> Any:
    """The ``pid`` field of a compensator: its base :class:`Pid`, declared once for all."""
    return param(convert=instance_of(Pid))
