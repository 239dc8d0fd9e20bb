"""The paper's published numbers: the one reference table of the package.

Bucci, Vipperman, Cole, Ludwick, *Evaluation of a servo settling algorithm*. These values are
shown only in the "paper" column of the reproduction report, beside what the simulation
measured; nothing in niasa computes a result from them.
"""

from __future__ import annotations

from dataclasses import dataclass

__all__ = ["PAPER", "PaperValue", "paper"]


@dataclass(frozen=True)
class PaperValue:
    """One published number: ``value`` in ``unit``, where the paper states it."""

    value: float
    unit: str
    where: str


def _v(value: float, unit: str, where: str) -> PaperValue:
    return PaperValue(float(value), unit, where)


PAPER: dict[str, PaperValue] = {
    # Section 5.1, Figs. 3-4: step response test.
    "step_test.linear_extremum_spacing": _v(8, "ms", "sec. 5.1"),
    "step_test.reversal_637_to_115": _v(23, "ms", "sec. 5.1"),
    "step_test.reversal_115_to_19": _v(67, "ms", "sec. 5.1"),
    "step_test.linear_beyond": _v(3.8, "µm", "sec. 5.1"),
    "step_test.prerolling_feature": _v(600, "nm", "sec. 5.1, Fig. 6"),
    # Table 1: identification profile.
    **{
        f"table1.{hz}hz.{stat}.{p}": _v(val, "N/µm" if p == "sigma" else "N", "Table 1")
        for hz, rows in {
            8: {
                "mean": (8.23, 0.61),
                "std": (0.94, 0.17),
                "min": (6.60, 0.42),
                "max": (10.39, 1.14),
            },
            16: {
                "mean": (8.99, 0.66),
                "std": (1.70, 0.23),
                "min": (3.46, 0.39),
                "max": (12.87, 2.13),
            },
            32: {
                "mean": (8.74, 0.63),
                "std": (2.46, 0.13),
                "min": (4.47, 0.39),
                "max": (15.47, 0.92),
            },
        }.items()
        for stat, (sig, fc) in rows.items()
        for p, val in (("sigma", sig), ("fc", fc))
    },
    # Table 2: identification profile vs step tests.
    **{
        f"table2.{method}.{stat}.{p}": _v(val, "N/µm" if p == "sigma" else "N", "Table 2")
        for method, rows in {
            "profile": {
                "mean": (8.66, 0.64),
                "std": (1.84, 0.18),
                "min": (3.46, 0.39),
                "max": (15.47, 2.13),
            },
            "steps": {
                "mean": (8.73, 0.58),
                "std": (2.10, 0.16),
                "min": (6.09, 0.39),
                "max": (13.76, 1.16),
            },
        }.items()
        for stat, (sig, fc) in rows.items()
        for p, val in (("sigma", sig), ("fc", fc))
    },
    # Section 7.1, Fig. 2 and Fig. 10.
    "exp1.crossover": _v(100, "Hz", "Fig. 2"),
    "exp1.phase_margin": _v(35, "deg", "Fig. 2"),
    "exp1.move_duration": _v(143, "ms", "sec. 7.1"),
    "exp1.peak_velocity": _v(70, "mm/s", "sec. 7.1"),
    "exp1.reduction_min": _v(80.5, "%", "sec. 7.1, Fig. 10"),
    "exp1.reduction_max": _v(87.4, "%", "sec. 7.1, Fig. 10"),
    # Section 7.2, Fig. 14 and Fig. 15.
    "exp2.crossover": _v(315, "Hz", "Fig. 14"),
    "exp2.phase_margin": _v(50, "deg", "Fig. 14"),
    "exp2.move_duration": _v(46, "ms", "sec. 7.2"),
    "exp2.peak_velocity": _v(223.5, "mm/s", "sec. 7.2"),
    "exp2.reduction_min": _v(50.5, "%", "sec. 7.2, Fig. 15"),
    "exp2.reduction_max": _v(73.0, "%", "sec. 7.2, Fig. 15"),
    # Table 3: in-position noise.
    "table3.PID": _v(0.48, "nm rms", "Table 3"),
    "table3.PID+NIASA": _v(0.50, "nm rms", "Table 3"),
    "table3.HP PID+AFF": _v(0.49, "nm rms", "Table 3"),
    "table3.HP PID+AFF+NIASA": _v(0.48, "nm rms", "Table 3"),
    # Section 7.4: small steps.
    "small.5um.move_duration": _v(15, "ms", "sec. 7.4"),
    "small.5um.peak_velocity": _v(698, "µm/s", "sec. 7.4"),
    "small.50nm.move_duration": _v(15, "ms", "sec. 7.4"),
    "small.50nm.peak_velocity": _v(6.98, "µm/s", "sec. 7.4"),
    # Section 8: loop transmissions (Figs. 5, 21-25).
    "fig5.transition_above": _v(1.25, "% of peak output", "Fig. 5"),
    "fig5.transition_below": _v(0.625, "% of peak output", "Fig. 5"),
    "fig21.high_drive_crossover": _v(315, "Hz", "Fig. 21"),
    "fig21.low_drive_crossover": _v(15, "Hz", "Fig. 21"),
    "fig21.low_drive_resonance": _v(400, "Hz", "Fig. 21"),
    "fig22.low_drive_crossover_niasa4": _v(50, "Hz", "Fig. 22"),
    "fig24.low_drive_crossover_niasa8": _v(90, "Hz", "Fig. 24"),
    "fig24.low_frequency_gain_increase": _v(6, "dB", "Fig. 24"),
    "sec8.tau_eff_niasa4": _v(0.02, "s", "sec. 8"),
    "sec8.tau_eff_niasa8": _v(0.011, "s", "sec. 8"),
    "abstract.bandwidth_factor_min": _v(3, "x", "abstract"),
    "abstract.bandwidth_factor_max": _v(6, "x", "abstract"),
}
"""Every number the report compares against, by key."""


def paper(key: str) -> PaperValue:
    """The published value for ``key`` (a KeyError names unknown keys)."""
    return PAPER[key]
