"""Type stub of the compiled extension ``niasa._core`` (crates/niasa-py). SI units throughout."""

from typing import Any

import numpy as np
from numpy.typing import NDArray

__all__ = [
    "ALS130H_FLEXIBLE_MODE",
    "DEFAULT_SUBSTEPS",
    "MAX_ELEMENTS",
    "__version__",
    "als130h",
    "closed_loop_poles",
    "controller_response",
    "dahl_fit_costs",
    "dahl_slope",
    "decaying_sine_sample",
    "friction_force",
    "loop_response",
    "maxwell_slip_matching",
    "normal_cdf",
    "normal_ppf",
    "panic",
    "pid_terms",
    "plant_matrices",
    "plant_response",
    "point_to_point_plan",
    "point_to_point_sample",
    "record_samples",
    "reference_from_positions",
    "run_chains",
    "selected_simd",
    "set_simd",
    "simd_paths",
    "simulate",
    "trace_metrics",
    "truncated_normal_fit",
    "truncated_normal_moments",
    "truncated_normal_sample",
    "validate_controller",
    "validate_friction",
    "validate_stage",
]

__version__: str
ALS130H_FLEXIBLE_MODE: tuple[float, float, float]
DEFAULT_SUBSTEPS: int
MAX_ELEMENTS: int

_F = NDArray[np.float64]
_C = NDArray[np.complex128]

def als130h() -> dict[str, Any]: ...
def validate_friction(model: Any) -> None: ...
def validate_stage(stage: Any) -> None: ...
def validate_controller(controller: Any) -> None: ...
def friction_force(model: Any, path: _F, t: _F, f0: float) -> _F: ...
def dahl_slope(sigma: float, fc: float, shape: float, force: _F, direction: _F) -> _F: ...
def maxwell_slip_matching(
    sigma: float, fc: float, shape: float, elements: int
) -> tuple[list[float], list[float]]: ...
def dahl_fit_costs(path: _F, target: _F, params: NDArray[np.float64]) -> tuple[_F, _F]: ...
def point_to_point_plan(
    distance: float,
    accel: float,
    vmax: float | None = None,
    jerk: float | None = None,
    snap: float | None = None,
) -> tuple[float, float, float]: ...
def point_to_point_sample(
    distance: float,
    accel: float,
    vmax: float | None,
    jerk: float | None,
    t: _F,
    snap: float | None = None,
) -> tuple[_F, _F, _F, _F]: ...
def decaying_sine_sample(
    amplitude: float, frequency: float, decay: float, duration: float, t: _F
) -> tuple[_F, _F, _F]: ...
def reference_from_positions(
    positions: _F, n: int, sample_rate: float
) -> tuple[_F, _F, _F, float]: ...
def panic(message: str) -> None: ...
def record_samples(duration: float, sample_rate: float, channels: int) -> int: ...
def simulate(
    stage: Any,
    controller: Any,
    position: _F,
    velocity: _F,
    acceleration: _F,
    move_end: float,
    seed: int,
    start: Any,
    injection: _F | None = None,
    lookahead: _F | None = None,
    jerk: _F | None = None,
    controller_precision: str = "f64",
) -> dict[str, Any]: ...
def trace_metrics(
    t: _F,
    error: _F,
    move_end: float,
    direction: float,
    tolerances: _F,
    in_position_tol: float,
    in_position_window: float,
) -> dict[str, Any]: ...
def run_chains(
    stage: Any,
    lanes: list[Any],
    accel: float,
    vmax: float | None,
    jerk: float | None,
    record: float,
    tolerances: _F,
    in_position_tol: float,
    in_position_window: float,
    snap: float | None = None,
    controller_precision: str = "f64",
) -> list[dict[str, Any]]: ...
def plant_matrices(stage: Any) -> tuple[_F, _F, _F, int, float]: ...
def plant_response(stage: Any, freqs: _F) -> _C: ...
def controller_response(stage: Any, controller: Any, freqs: _F) -> _C: ...
def loop_response(stage: Any, controller: Any, freqs: _F) -> _C: ...
def pid_terms(stage: Any, derivative_cutoff: float | None, freqs: _F) -> tuple[_C, _C]: ...
def closed_loop_poles(stage: Any, controller: Any) -> _C: ...
def normal_cdf(x: _F) -> _F: ...
def normal_ppf(p: _F) -> _F: ...
def truncated_normal_fit(
    mean: float, std: float, low: float, high: float
) -> tuple[float, float]: ...
def truncated_normal_moments(
    loc: float, scale: float, low: float, high: float
) -> tuple[float, float]: ...
def truncated_normal_sample(loc: float, scale: float, low: float, high: float, u: _F) -> _F: ...
def set_simd(path: str | None = None) -> None:
    """Force the lock-step lanes' instruction-set path (``"portable"``, ``"avx2"``) or, with
    ``None``, back to the default; raises ParameterError naming ``simd``."""

def selected_simd() -> str:
    """The path the next campaign batch runs."""

def simd_paths() -> list[str]:
    """The paths this CPU runs, narrowest first."""
