"""A controller's per-sample coefficients for a drive running niasa-control (its C ABI in
``crates/niasa-control-ffi/include/niasa_control.h``).

:func:`export` returns the coefficients of a law on a stage as a JSON-able dict, in SI and per
encoder count; :func:`c_header` writes them as a C initialiser of the C ABI's parameter struct
(``niasa_<law>_<precision>_params``). The values are those the C ABI's ``niasa_<law>_<p>_init``
computes from the same gains (in f64, then rounded to the precision), so a drive loading them
runs the simulator's law: bit for bit in f64 (tests/test_embedded.py checks both).

>>> import niasa
>>> from niasa.export import export
>>> stage = niasa.Stage.als130h()
>>> law = niasa.Niasa(niasa.tunings.factory(stage), tau_d=0.01, sigma_hat=4e6, fc_hat=0.6)
>>> coefficients = export(law, stage, precision="f32")
>>> coefficients["law"], coefficients["c_type"]
('niasa', 'niasa_niasa_f32_params')
"""

from __future__ import annotations

import math
from typing import Any, Literal

import numpy as np

from niasa.control import CONTROLLERS, Pid
from niasa.control._base import ControlLaw
from niasa.errors import ParameterError
from niasa.stage import Stage

__all__ = ["c_header", "export"]

Precision = Literal["f32", "f64"]

_ENUM_NAMES = {
    "mode": ("RESET_MODE_EVERY", "RESET_MODE_DWELL", "RESET_MODE_ONCE_PER_MOVE"),
    "model": (
        "FEEDFORWARD_MODEL_DAHL",
        "FEEDFORWARD_MODEL_MAXWELL_SLIP",
        "FEEDFORWARD_MODEL_LU_GRE",
        "FEEDFORWARD_MODEL_GMS",
        "FEEDFORWARD_MODEL_ELASTOPLASTIC",
    ),
    "drive": ("FEEDFORWARD_DRIVE_MEASURED", "FEEDFORWARD_DRIVE_REFERENCE"),
}
"""The C enums of the parameter structs, by field name: their constants in value order."""


def _pid(pid: Pid, period: float, limit: float, resolution: float) -> dict[str, float]:
    """niasa-control's ``PidParams::new`` (pid.rs), operation for operation, in f64."""
    f = pid.derivative_cutoff or 0.0
    alpha = math.exp(-2.0 * math.pi * f * period) if f > 0.0 else 0.0
    return {
        "kp": pid.kp,
        "ki_t": pid.ki * period,
        "kd_gain": pid.kd * (1.0 - alpha) / period,
        "alpha": alpha,
        "kvff": pid.kvff,
        "kaff": pid.kaff,
        "limit": limit,
        "resolution": resolution,
        "ksff": pid.ksff,
    }


def _held() -> list[str]:
    """The family's laws niasa-control holds: those whose class gives its C-ABI fields."""
    return [
        cls.__name__
        for cls in CONTROLLERS
        if issubclass(cls, ControlLaw) and cls._c_abi is not ControlLaw._c_abi
    ]


def _unsupported(c: Any) -> ParameterError:
    held = ", ".join(_held())
    return ParameterError(
        f"invalid controller = {type(c).__name__}: niasa-control has {held}", "controller"
    )


def _rounded(fields: dict[str, Any], precision: Precision) -> dict[str, Any]:
    """Every float field rounded to the precision (as the C ABI's ``T::from_f64``)."""
    out: dict[str, Any] = {}
    for k, v in fields.items():
        if isinstance(v, dict):
            out[k] = _rounded(v, precision)
        elif isinstance(v, list):
            out[k] = [float(np.float32(x)) if precision == "f32" else x for x in v]
        elif isinstance(v, float):
            out[k] = float(np.float32(v)) if precision == "f32" else v
        else:
            out[k] = v
    return out


def export(controller: Any, stage: Stage, precision: Precision = "f64") -> dict[str, Any]:
    """The per-sample coefficients of ``controller`` on ``stage`` for niasa-control.

    Parameters
    ----------
    controller : ControlLaw
        The law (its gains in SI, at the stage's sample rate): any of the family that
        niasa-control holds (each gives its struct's fields, ``ControlLaw._c_abi``): all
        but ExternalController (FrictionFeedforward of any friction model).
    stage : Stage
        Gives the period [s], the force limit (force constant × current limit) [N], the
        encoder resolution [m/count] (must be > 0: the drive's inputs are counts) and the
        computational delay [samples] (the disturbance observer's).
    precision : {"f64", "f32"}, default "f64"
        The float type of the drive's law; f32 values are the f64 ones rounded to nearest.

    Returns
    -------
    dict
        ``law``, ``precision``, ``c_type`` (the C struct), ``loop`` (``period_s``,
        ``force_limit_N``, ``resolution_m``), ``coefficients`` (the C struct's fields, SI:
        gains in N/m, bands in m), ``per_count`` (the error gains in N/count and the bands in
        counts, for a drive that works in counts). JSON-able.

    Raises
    ------
    ParameterError
        A law niasa-control does not hold (``controller``), a bad precision, or a stage
        without quantisation.
    """
    if precision not in ("f32", "f64"):
        raise ParameterError(
            f"invalid precision = {precision!r}: must be 'f32' or 'f64'", "precision"
        )
    res = stage.encoder_resolution
    if not res > 0.0:
        raise ParameterError(
            f"invalid encoder_resolution = {res} m: must be > 0 (a drive reads counts)",
            "encoder_resolution",
        )
    period = 1.0 / stage.sample_rate
    limit = stage.force_constant * stage.current_limit
    pid_obj = controller if isinstance(controller, Pid) else getattr(controller, "pid", None)
    if not isinstance(pid_obj, Pid):
        raise _unsupported(controller)
    if pid_obj.ksff != 0.0:
        raise ParameterError(
            f"invalid ksff = {pid_obj.ksff} N·s⁴/m: niasa-control's C ABI has no snap input "
            "(its drive supplies the velocity and acceleration feedforward inputs); export a "
            "PID with ksff = 0 and add the snap term in the trajectory generator",
            "ksff",
        )
    pid = _pid(pid_obj, period, limit, res)
    held = (
        controller._c_abi(pid, period, stage.delay_samples)
        if isinstance(controller, ControlLaw)
        else None
    )
    if held is None:
        raise _unsupported(controller)
    law, fields = held
    coefficients = _rounded(fields, precision)
    base = coefficients.get("pid", coefficients)
    per_count = {name: base[name] * res for name in ("kp", "ki_t", "kd_gain") if name in base}
    if "band" in coefficients:
        per_count["band_counts"] = coefficients["band"] / res
    return {
        "law": law,
        "precision": precision,
        "c_type": f"niasa_{law}_{precision}_params",
        "loop": {"period_s": period, "force_limit_N": limit, "resolution_m": res},
        "coefficients": coefficients,
        "per_count": per_count,
    }


def _c_value(v: Any, precision: Precision, key: str) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if key in _ENUM_NAMES:
        return _ENUM_NAMES[key][int(v)]
    if isinstance(v, int):
        return f"{v}u"
    return float(v).hex() + ("f" if precision == "f32" else "")


def _c_fields(fields: dict[str, Any], precision: Precision, indent: str) -> list[str]:
    lines = []
    for k, v in fields.items():
        if isinstance(v, dict):
            lines.append(f"{indent}.{k} = {{")
            lines += _c_fields(v, precision, indent + "  ")
            lines.append(f"{indent}}},")
        elif isinstance(v, list):
            values = ", ".join(_c_value(x, precision, k) for x in v)
            lines.append(f"{indent}.{k} = {{{values}}},")
        else:
            lines.append(f"{indent}.{k} = {_c_value(v, precision, k)},")
    return lines


def c_header(exported: dict[str, Any], name: str = "niasa_params") -> str:
    """A C header defining ``static const <c_type> <name>``: the coefficients of
    :func:`export`'s result as exact hexadecimal floating literals (include
    ``niasa_control.h`` first)."""
    if not name.isidentifier():
        raise ParameterError(f"invalid name = {name!r}: must be a C identifier", "name")
    precision = exported["precision"]
    loop = exported["loop"]
    guard = f"{name.upper()}_H"
    lines = [
        f"/* {exported['law']} ({precision}) coefficients exported by niasa: period "
        f"{loop['period_s']!r} s, force limit {loop['force_limit_N']!r} N, resolution "
        f"{loop['resolution_m']!r} m/count. */",
        f"#ifndef {guard}",
        f"#define {guard}",
        '#include "niasa_control.h"',
        f"static const {exported['c_type']} {name} = {{",
        *_c_fields(exported["coefficients"], precision, "  "),
        "};",
        f"#endif /* {guard} */",
    ]
    return "\n".join(lines) + "\n"
