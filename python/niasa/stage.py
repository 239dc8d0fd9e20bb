"""The simulated stage and its drive, and the embedded default stage (ALS-130H)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, ClassVar

from niasa import _core
from niasa._args import integer
from niasa._model import Model, from_dict
from niasa._params import instance_of, param
from niasa.friction import KINDS_TEXT, MODELS, FrictionModel
from niasa.mode import Mode

__all__ = ["ALS130H_FLEXIBLE_MODE", "DEFAULT_SUBSTEPS", "Stage"]

DEFAULT_SUBSTEPS: int = _core.DEFAULT_SUBSTEPS
"""Plant integration substeps per control period of a :class:`Stage` by default (niasa-core's
value, 4: the smallest count whose settling times agree within 1 % with four times as many on a
5 mm step of the default stage, ``tests/test_convergence.py``)."""

ALS130H_FLEXIBLE_MODE = Mode(*_core.ALS130H_FLEXIBLE_MODE)
"""The structural mode of :meth:`Stage.als130h_flexible`: 1.2 kHz, damping ratio 0.02, load 20 %
of the moving mass. Neither the paper (section 6 models inertia and friction only) nor the
manufacturer data available to the project give the ALS-130H's first mode: these are the figures
issue 22 proposed as typical of a direct-drive stage of this size, an assumption rather than a
calibration (the values are niasa-core's ``ALS130H_FLEXIBLE_MODE``, documented there)."""


def _count(name: str, value: Any, unit: str) -> int:
    """A non-negative integer below 2**32 (so that niasa-core can take it and check its range)."""
    return integer(name, value, 0, 2**32 - 1, unit)


@dataclass(frozen=True, kw_only=True, repr=False)
class Stage(Model):
    """A precision linear stage under digital servo control (SI units).

    Parameters
    ----------
    mass : float
        Moving mass [kg].
    friction : FrictionModel or None
        Bearing friction (any model of :data:`niasa.friction.MODELS`); ``None`` is a
        friction-free (linear) stage.
    sample_rate : float
        Servo sample rate [Hz].
    force_constant : float
        Motor force constant [N/A].
    current_limit : float
        Amplifier peak current [A]; commands beyond it saturate.
    encoder_resolution : float, default 0.0
        Encoder resolution [m] (scale period / interpolation); 0 disables quantisation.
    current_bandwidth : float or None, default None
        First-order current-loop bandwidth [Hz]; ``None`` is an ideal current loop.
    substeps : int, default 4
        Plant integration substeps per control period [-].
    delay_samples : int, default 1
        Computational delay from measurement to applied output [control samples].
    sensor_noise : float, default 0.0
        White sensor noise added before quantisation [m rms].
    force_noise : float, default 0.0
        White force disturbance, constant over each control period [N rms].
    bias_force : float, default 0.0
        Constant force on the stage, e.g. amplifier offset [N].
    viscous : float, default 0.0
        Viscous damping [N·s/m].
    travel : float, default 0.1
        Length of travel [m]; a position beyond ten travels counts as divergence.
    mode : Mode or None, default None
        A structural mode between motor and load (:class:`~niasa.Mode`: the encoder and the
        friction on the load, the force on the motor); ``None`` is the rigid stage.

    Examples
    --------
    >>> stage = Stage.als130h()
    >>> quiet = stage.replace(sensor_noise=0.0, force_noise=0.0)
    >>> stage.save("my_stage.toml")  # doctest: +SKIP
    >>> Stage.load("my_stage.toml") == stage  # doctest: +SKIP
    True
    """

    kind: ClassVar[str] = "Stage"

    mass: float = param("kg", quantity="mass")
    friction: FrictionModel | None = param(
        optional=True, convert=instance_of(MODELS, f"{KINDS_TEXT} or None")
    )
    sample_rate: float = param("Hz", quantity="sample_rate")
    force_constant: float = param("N/A")
    current_limit: float = param("A")
    encoder_resolution: float = param("m", default=0.0, quantity="resolution")
    current_bandwidth: float | None = param("Hz", default=None)
    substeps: int = param(default=DEFAULT_SUBSTEPS, convert=_count)
    delay_samples: int = param("samples", default=1, convert=_count)
    sensor_noise: float = param("m", default=0.0, quantity="small_length")
    force_noise: float = param("N", default=0.0)
    bias_force: float = param("N", default=0.0)
    viscous: float = param("N·s/m", default=0.0)
    travel: float = param("m", default=0.1, quantity="travel")
    mode: Mode | None = param(default=None, convert=instance_of(Mode, "a niasa.Mode or None"))

    def _check(self) -> None:
        _core.validate_stage(self)

    @classmethod
    def als130h(cls, *, noise: bool = True, **overrides: Any) -> Stage:
        """The embedded default stage after the paper's Aerotech ALS-130H.

        1.8 kg moving mass, 8 kHz servo rate, 4 µm / 65536 ≈ 61 pm encoder, 10 A peak amplifier
        with a 7.24 N/A force constant, Dahl friction sigma = 8.66 N/µm and fc = 0.64 N (Table 2),
        one sample of computational delay, and noise calibrated to about 0.5 nm rms in-position
        noise (Table 3). The reasons for every value are documented in ``niasa-core``'s
        ``stage.rs``.

        Parameters
        ----------
        noise : bool, default True
            ``False`` zeroes the sensor and force noise (deterministic runs).
        **overrides
            Any :class:`Stage` field, e.g. ``substeps=16``.
        """
        changes: dict[str, Any] = {"sensor_noise": 0.0, "force_noise": 0.0} if not noise else {}
        stage: Stage = from_dict(_core.als130h())
        return stage.replace(**{**changes, **overrides})

    @classmethod
    def als130h_flexible(cls, *, noise: bool = True, **overrides: Any) -> Stage:
        """The default stage with a structural mode (:data:`ALS130H_FLEXIBLE_MODE`: 1.2 kHz,
        damping 0.02, load 20 % of the 1.8 kg): the realistic variant for comparisons of
        high-bandwidth laws, which a rigid plant with only a delay flatters. Parameters as
        :meth:`als130h`."""
        return cls.als130h(noise=noise, **{"mode": ALS130H_FLEXIBLE_MODE, **overrides})

    def to_control(self) -> Any:
        """The stage's friction-free plant as a python-control discrete ``StateSpace``: force
        command [N] → measured position [m], the exact zero-order hold of niasa-core's loop with
        the computational delay as extra states, ``dt`` the sample period [s] (needs the
        ``control`` extra; :func:`niasa.frequency.loop_systems` adds the PID and ``L``, ``S``,
        ``T``)."""
        from niasa._lti import plant_system

        return plant_system(self)

    def without_noise(self) -> Stage:
        """A copy with sensor and force noise set to zero."""
        return self.replace(sensor_noise=0.0, force_noise=0.0)

    @property
    def period(self) -> float:
        """Control period [s]."""
        return 1.0 / self.sample_rate

    @property
    def force_limit(self) -> float:
        """Largest force the amplifier can produce [N]."""
        return self.force_constant * self.current_limit
