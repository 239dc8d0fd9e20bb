"""Experiments 3 and 9: loop transmissions of the nonlinear stage (Figs. 2, 5, 14, 21-25)."""

from __future__ import annotations

import dataclasses
import warnings
from typing import Any

import numpy as np

from niasa.control import Controller, Niasa
from niasa.frequency import LoopTransmission, linear_loop, loop_transmission
from niasa.reproduce.context import Context
from niasa.reproduce.figures import legend_right, new_figure, save
from niasa.reproduce.paper import PAPER
from niasa.reproduce.report import Comparison, Figure, Section, Table
from niasa.stage import Stage

DRIVES = (0.1, 0.05, 0.025, 0.0125, 0.00625, 0.003125, 0.0015625, 0.00078125)
"""The paper's Fig. 5 drives, fractions of the amplifier's peak output (10 % … 0.078 %)."""

HIGH, LOW, LOWER, LOWEST = 0.1, 0.0125, 0.00625, 0.00078125
"""Drives of section 9: the paper does not give its 'high' and 'low' amplitudes; we report the
top of Fig. 5, its two drives on either side of the transition, and its lowest drive (0.078 %),
where the force reaching the plant stays below fc (checked in the section)."""

SECTION9_DRIVES = (HIGH, LOW, LOWER, LOWEST)


def _freqs(ctx: Context, low: float = 1.0) -> np.ndarray:
    return np.geomspace(low, 2000.0, ctx.counts.sweep_frequencies)


def _sweep(
    ctx: Context, ctrl: Controller, drive: float, label: str, stage: Stage | None = None
) -> LoopTransmission:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)  # saturation warnings at the top drives
        lt = loop_transmission(
            stage or ctx.stage, ctrl, drive, _freqs(ctx), seed=ctx.seed, workers=ctx.workers
        )
    return dataclasses.replace(lt, label=label)


def _resonance(lt: LoopTransmission) -> float:
    peaks = [r for r in lt.resonances() if r.freq_hz > 50]
    return max(peaks, key=lambda r: r.prominence_db).freq_hz if peaks else float("nan")


def bode_figure(
    curves: list[LoopTransmission], title: str, reference: LoopTransmission | None = None
) -> tuple[Any, Any, Any]:
    """A family of Bode curves on one pair of axes, the legend right of the magnitude plot
    (a single curve: in the magnitude plot's free lower left, with its crossover and margin).

    ``reference`` (the linear loop of the curves' controller, on a dense grid) anchors each
    curve's phase at the top of the sweep, so that a coarse sweep across a friction resonance
    is not left a turn off (:meth:`LoopTransmission.anchored_phase_deg`); it is drawn dotted
    and grey on both axes.
    """
    single = len(curves) == 1 and reference is None
    fig, (m, p) = new_figure(2, 1, figsize=(6.4 if single else 8.0, 6.4), sharex=True)
    # Where the action is: the sweep's band (a dense reference may reach further).
    lo = min(lt.freqs[0] for lt in curves) / 1.1
    hi = max(lt.freqs[-1] for lt in curves) * 1.1
    style = {"color": "0.4", "lw": 0.9, "ls": ":", "zorder": 1}
    if reference is not None:
        band = (reference.freqs >= lo) & (reference.freqs <= hi)
        for ax, y in ((m, reference.magnitude_db), (p, reference.phase_deg)):
            ax.plot(reference.freqs[band], y[band], **style)
    for k, lt in enumerate(curves):
        label = None
        if single and np.isfinite(lt.crossover_hz):
            label = (
                f"{lt.label}: crossover {lt.crossover_hz:.0f} Hz, "
                f"phase margin {lt.phase_margin_deg:.0f}°"
            )
        lt.plot((m, p), label=label, color=f"C{k % 10}", phase_reference=reference, legend=None)
    if reference is not None:
        m.plot([], [], label=reference.label or "linear", **style)
    if single:
        m.legend(fontsize="small", loc="lower left")
    else:
        legend_right(m)
    m.set_xlim(lo, hi)
    m.set_title(title)
    return fig, m, p


def _bode(
    ctx: Context,
    curves: list[LoopTransmission],
    name: str,
    title: str,
    reference: LoopTransmission | None = None,
) -> Figure:
    fig, _, _ = bode_figure(curves, title, reference)
    return save(fig, ctx, name, title)


def run_family(ctx: Context) -> Section:
    """Section 3: the factory tuning's loop (Fig. 2), its family over drive (Fig. 5), and the
    high-performance tuning (Fig. 14)."""
    s = Section("Loop transmissions over drive amplitude (Figs. 2, 5, 14)")
    f_lin = np.geomspace(5.0, 3000.0, 400)
    lin_f = linear_loop(ctx.stage, ctx.factory, f_lin)
    lin_f = dataclasses.replace(lin_f, label="factory PID, linear")
    lin_h = linear_loop(ctx.stage, ctx.high_performance, f_lin)
    lin_h = dataclasses.replace(lin_h, label="high-performance PID, linear")
    s.figures.append(
        _bode(ctx, [lin_f], "fig02_factory_loop.png", "Fig. 2 — factory PID, discrete loop")
    )
    s.figures.append(
        _bode(ctx, [lin_h], "fig14_hp_loop.png", "Fig. 14 — high-performance PID, discrete loop")
    )
    family = [_sweep(ctx, ctx.factory, d, f"{d * 100:.3g} %") for d in DRIVES]
    s.figures.append(
        _bode(
            ctx,
            family,
            "fig05_family.png",
            "Fig. 5 — factory PID, loop transmission vs drive",
            reference=lin_f,
        )
    )
    rows = []
    rolling = []
    for d, lt in zip(DRIVES, family, strict=True):
        fc_hz = lt.crossover_hz
        rolling.append(np.isfinite(fc_hz) and abs(fc_hz / lin_f.crossover_hz - 1) < 0.1)
        rows.append(
            [
                f"{d * 100:.3g}",
                f"{d * ctx.stage.force_limit:.3g}",
                f"{fc_hz:.3g}",
                f"{lt.phase_margin_deg:.0f}" if np.isfinite(fc_hz) else "",
                f"{_resonance(lt):.0f}",
                "rolling" if rolling[-1] else "pre-rolling / transition",
            ]
        )
    s.tables.append(
        Table(
            "Factory PID on the nonlinear stage (noise on): crossover = lowest downward crossing "
            "(blank: |L| < 1 already at 1 Hz)",
            [
                "drive [% of peak]",
                "drive [N]",
                "crossover [Hz]",
                "phase margin [°]",
                "resonance [Hz]",
                "regime",
            ],
            rows,
        )
    )
    last_rolling = min((d for d, r in zip(DRIVES, rolling, strict=True) if r), default=float("nan"))
    # Largest force reaching the plant, injection / |1 + L| from the measured L, per drive.
    plant = {
        d: float(np.max(d * ctx.stage.force_limit / np.abs(1.0 + lt.L)))
        for d, lt in zip(DRIVES, family, strict=True)
    }
    first_not = max(
        (d for d, r in zip(DRIVES, rolling, strict=True) if not r), default=float("nan")
    )
    s.comparisons = [
        Comparison(
            "factory PID crossover (discrete loop)",
            "exp1.crossover",
            lin_f.crossover_hz,
            headline=True,
        ),
        Comparison("factory PID phase margin", "exp1.phase_margin", lin_f.phase_margin_deg),
        Comparison(
            "high-performance PID crossover", "exp2.crossover", lin_h.crossover_hz, headline=True
        ),
        Comparison(
            "high-performance PID phase margin", "exp2.phase_margin", lin_h.phase_margin_deg
        ),
        Comparison(
            "smallest drive still rolling (crossover within 10 % of linear)",
            "fig5.transition_above",
            last_rolling,
            100,
        ),
        Comparison(
            "largest drive no longer rolling",
            "fig5.transition_below",
            first_not,
            100,
            note=(
                f"largest force reaching the plant (D/|1+L|, measured L): "
                f"{plant.get(first_not, float('nan')):.2f} N here, "
                f"{plant.get(last_rolling, float('nan')):.2f} N at {last_rolling * 100:.3g} %, "
                f"against fc = {ctx.dahl.fc:g} N; see the Kf table"
            ),
            headline=True,
        ),
    ]
    # Sensitivity of the transition to the force constant (the drive is a fraction of Kf·10 A).
    kf_rows = []
    for kf in (5.5, ctx.stage.force_constant, 10.0, 14.5):
        st = ctx.stage.replace(force_constant=kf)
        cells = [f"{kf:.2f}"]
        for d in (0.025, 0.0125, 0.00625):
            lt = _sweep(ctx, ctx.factory, d, "", stage=st)
            cells.append(f"{lt.crossover_hz:.3g}")
        kf_rows.append(cells)
    s.tables.append(
        Table(
            "Sensitivity: factory-PID crossover [Hz] at three drives against the force constant",
            ["force constant [N/A]", "2.5 %", "1.25 %", "0.625 %"],
            kf_rows,
        )
    )
    sigma = ctx.dahl.sigma
    s.text = [
        "Swept-sine loop transmissions of the nonlinear stage (`niasa.loop_transmission`): a sine "
        "of the given fraction of the amplifier's peak force injected at the controller output, "
        "L = −U/(U+D) by correlation over whole periods after the transient, noise on.",
        f"Where the model changes regime: drives down to {last_rolling * 100:.3g} % keep the "
        f"linear crossover; at {first_not * 100:.3g} % and below the crossover collapses and a "
        "resonance appears that rises towards the pre-rolling frequency "
        f"sqrt(σ/m)/2π = {np.sqrt(sigma / ctx.stage.mass) / (2 * np.pi):.0f} Hz as the drive falls "
        "(the friction acts as a spring of the Dahl describing-function stiffness). The paper "
        "places the change between 1.25 % and 0.625 %; the force constant 7.24 N/A was calibrated "
        "once to put fc between those drives, but the transition in the loop is broader than fc "
        "alone suggests, because the force reaching the plant is the injection divided by "
        "|1 + L|. The table above shows how the force constant moves it.",
        "Below crossover the large-drive curves flatten at |L| ≈ D/fc (D the injected "
        "amplitude): the plant input D/|1 + L| cannot fall below the Coulomb level while the "
        "stage still slides, so the loop gain the friction stage shows is capped — "
        + ", ".join(
            f"{20 * np.log10(d * ctx.stage.force_limit / ctx.dahl.fc):.0f} dB" for d in DRIVES[:3]
        )
        + " by this estimate for 10, 5 and 2.5 % — where the linear loop's integral action "
        "keeps rising.",
    ]
    s.results = {
        "drives": list(DRIVES),
        "crossover_hz": [lt.crossover_hz for lt in family],
        "resonance_hz": [_resonance(lt) for lt in family],
        "plant_force_N": [plant[d] for d in DRIVES],
        "linear_factory": [lin_f.crossover_hz, lin_f.phase_margin_deg],
        "linear_high_performance": [lin_h.crossover_hz, lin_h.phase_margin_deg],
    }
    return s


def run_niasa(ctx: Context) -> Section:
    """Section 9: high-performance PID against PID+NIASA (σ̂ = 4, 8 N/µm), high and low drive."""
    s = Section("Loop transmissions with NIASA at high and low drive (Figs. 21–25)")
    hp = ctx.high_performance
    ctrls = {"PID": hp, "NIASA σ̂=4": ctx.niasa(hp, 4e6), "NIASA σ̂=8": ctx.niasa(hp, 8e6)}
    curves = {
        (name, d): _sweep(ctx, c, d, f"{name}, {d * 100:.3g} %")
        for name, c in ctrls.items()
        for d in SECTION9_DRIVES
    }
    # The force reaching the plant is the injection D divided by |1 + L| (L measured).
    plant_force = {
        name: float(np.max(LOWEST * ctx.stage.force_limit / np.abs(1.0 + curves[(name, LOWEST)].L)))
        for name in ctrls
    }
    fc = ctx.dahl.fc
    ref = dataclasses.replace(
        linear_loop(ctx.stage, hp, np.geomspace(5.0, 3000.0, 400)),
        label="high-performance PID, linear",
    )
    s.figures += [
        _bode(
            ctx,
            [curves[("PID", HIGH)], curves[("PID", LOWER)]],
            "fig21_pid_high_low.png",
            "Fig. 21 — high-performance PID, high and low drive",
            reference=ref,
        ),
        _bode(
            ctx,
            [curves[("NIASA σ̂=4", HIGH)], curves[("NIASA σ̂=4", LOWER)]],
            "fig22_niasa4_high_low.png",
            "Fig. 22 — PID+NIASA σ̂ = 4 N/µm, high and low drive",
            reference=ref,
        ),
        _bode(
            ctx,
            [curves[("PID", HIGH)], curves[("NIASA σ̂=4", HIGH)]],
            "fig23_high_pid_niasa4.png",
            "Fig. 23 — high drive, PID against PID+NIASA σ̂ = 4",
            reference=ref,
        ),
        _bode(
            ctx,
            [curves[("NIASA σ̂=4", LOWER)], curves[("NIASA σ̂=8", LOWER)]],
            "fig24_low_niasa4_niasa8.png",
            "Fig. 24 — low drive, σ̂ = 4 against σ̂ = 8 N/µm",
            reference=ref,
        ),
        _bode(
            ctx,
            [curves[("PID", HIGH)], curves[("NIASA σ̂=8", HIGH)]],
            "fig25_high_pid_niasa8.png",
            "Fig. 25 — high drive, PID against PID+NIASA σ̂ = 8",
            reference=ref,
        ),
    ]
    rows = []
    for name in ctrls:
        rows.append(
            [name]
            + [f"{curves[(name, d)].crossover_hz:.3g}" for d in SECTION9_DRIVES]
            + [f"{plant_force[name]:.3f}"]
        )
    s.tables.append(
        Table(
            "Crossover [Hz] (lowest downward crossing), and the largest force reaching the plant "
            f"at 0.078 % drive, max over f of D/|1 + L| [N] (fc = {fc:g} N)",
            ["controller", "10 %", "1.25 %", "0.625 %", "0.078 %", "plant force at 0.078 % [N]"],
            rows,
        )
    )
    # The paper's 15 / 50 / 90 read as Hz and as rad/s, against the crossovers at 0.078 %.
    low_keys = {
        "PID": "fig21.low_drive_crossover",
        "NIASA σ̂=4": "fig22.low_drive_crossover_niasa4",
        "NIASA σ̂=8": "fig24.low_drive_crossover_niasa8",
    }
    misfit = {}
    for reading, scale in (("Hz", 1.0), ("rad/s", 2 * np.pi)):
        logs = [
            abs(np.log(curves[(n, LOWEST)].crossover_hz * scale / PAPER[k].value))
            for n, k in low_keys.items()
        ]
        misfit[reading] = float(np.exp(np.mean(logs)))
    fits = min(misfit, key=lambda r: misfit[r])

    # High drive: NIASA stays on PID's curve near crossover.
    base = curves[("PID", HIGH)]
    near = (base.freqs > base.crossover_hz / 2) & (base.freqs < base.crossover_hz * 2)
    dev = {}
    for name in ("NIASA σ̂=4", "NIASA σ̂=8"):
        c = curves[(name, HIGH)]
        dev[name] = (
            float(np.max(np.abs(c.magnitude_db[near] - base.magnitude_db[near]))),
            float(np.max(np.abs(c.phase_deg[near] - base.phase_deg[near]))),
        )
    # Low-frequency gain added by doubling sigma_hat.
    lo4, lo8 = curves[("NIASA σ̂=4", LOWER)], curves[("NIASA σ̂=8", LOWER)]
    k = lo4.freqs < 3.0
    gain = float(np.mean(lo8.magnitude_db[k] - lo4.magnitude_db[k]))

    # Effective time constants: theory and the two readings of a crossover.
    sigma = ctx.dahl.sigma
    theory = {
        n: c.tau_d * (sigma + hp.kp) / (hp.kp + c.sigma_hat)
        for n, c in ctrls.items()
        if isinstance(c, Niasa)
    }
    tau_rows = []
    for n, tau in theory.items():
        cells = [n, f"{tau * 1e3:.1f}"]
        for d in (LOW, LOWER):
            f = curves[(n, d)].crossover_hz
            cells += [f"{1e3 / (2 * np.pi * f):.1f}", f"{1e3 / f:.1f}"]
        tau_rows.append(cells)
    s.tables.append(
        Table(
            "Effective time constant [ms]: theory τ_d(σ+kP)/(kP+σ̂) against 1/ω_c with the "
            "crossover read in Hz (1/2πf) or as rad/s (1/f)",
            [
                "controller",
                "theory",
                "1.25 %: 1/2πf",
                "1.25 %: 1/f",
                "0.625 %: 1/2πf",
                "0.625 %: 1/f",
            ],
            tau_rows,
        )
    )
    s.comparisons = [
        Comparison(
            "high drive crossover, PID",
            "fig21.high_drive_crossover",
            curves[("PID", HIGH)].crossover_hz,
        ),
        *(
            Comparison(
                f"low drive crossover, {name} ({d * 100:.3g} %)",
                key,
                curves[(name, d)].crossover_hz,
                note="the paper's low drive is not stated",
            )
            for name, key in low_keys.items()
            for d in (LOW, LOWER)
        ),
        *(
            Comparison(
                f"low drive crossover, {name} (0.078 %, plant force ≤ {plant_force[name]:.2f} N "
                f"< fc), the paper's number read as {reading}",
                key,
                curves[(name, LOWEST)].crossover_hz,
                scale=scale,
                reading="" if reading == "Hz" else reading,
                note=f"geometric mean misfit of the three crossovers read as {reading}: "
                f"×{misfit[reading]:.2f}" + (" — the reading that fits" if reading == fits else ""),
                headline=True,
            )
            for name, key in low_keys.items()
            for reading, scale in (("Hz", 1.0), ("rad/s", 2 * np.pi))
        ),
        Comparison(
            "low drive resonance, PID (0.625 %)",
            "fig21.low_drive_resonance",
            _resonance(curves[("PID", LOWER)]),
        ),
        Comparison(
            "low-frequency gain, σ̂=8 over σ̂=4",
            "fig24.low_frequency_gain_increase",
            gain,
            1,
            "below 3 Hz, 0.625 %",
        ),
        Comparison(
            "effective τ, NIASA σ̂=4 (theory)",
            "sec8.tau_eff_niasa4",
            theory["NIASA σ̂=4"],
            headline=True,
        ),
        Comparison(
            "effective τ, NIASA σ̂=8 (theory)",
            "sec8.tau_eff_niasa8",
            theory["NIASA σ̂=8"],
            headline=True,
        ),
        Comparison(
            "low-drive bandwidth gain, σ̂=4 over PID (0.625 %)",
            "abstract.bandwidth_factor_min",
            curves[("NIASA σ̂=4", LOWER)].crossover_hz / curves[("PID", LOWER)].crossover_hz,
        ),
        Comparison(
            "low-drive bandwidth gain, σ̂=8 over PID (0.625 %)",
            "abstract.bandwidth_factor_max",
            curves[("NIASA σ̂=8", LOWER)].crossover_hz / curves[("PID", LOWER)].crossover_hz,
        ),
    ]
    ok_order = all(
        curves[("PID", d)].crossover_hz
        < curves[("NIASA σ̂=4", d)].crossover_hz
        < curves[("NIASA σ̂=8", d)].crossover_hz
        for d in (LOWER,)
    )
    s.text = [
        "The high-performance tuning (the paper's section 8 uses it) alone and with NIASA "
        "(τ_d = 0.01 s, fc_hat = 0.6 N), at 10 % drive (rolling) and at 1.25 % and 0.625 % "
        "(the paper does not state its drives; these are Fig. 5's two drives around its "
        "transition).",
        f"At high drive NIASA stays on PID's curve within an octave of crossover: σ̂ = 4 within "
        f"{dev['NIASA σ̂=4'][0]:.2f} dB and {dev['NIASA σ̂=4'][1]:.1f}°, σ̂ = 8 within "
        f"{dev['NIASA σ̂=8'][0]:.2f} dB and {dev['NIASA σ̂=8'][1]:.1f}°. At low drive the crossover "
        f"order PID < σ̂ = 4 < σ̂ = 8 {'holds' if ok_order else 'does not hold'} at 0.625 %.",
        "Units of the paper's low-drive crossovers: its section 8 derives effective time "
        "constants of 0.02 s and 0.011 s from crossovers 'near 50 Hz' and 'near 90 Hz'. "
        "1/(2π·50 Hz) is 3.2 ms, not 0.02 s; 1/50 = 0.02 s and 1/90 = 0.011 s hold only if "
        "the crossovers are read as 50 and 90 rad/s. The inertia-free theory gives "
        f"{theory['NIASA σ̂=4'] * 1e3:.1f} ms and {theory['NIASA σ̂=8'] * 1e3:.1f} ms for this "
        "tuning — the paper's two numbers — so its reasoning supports the rad/s reading. The "
        "table above compares both readings of the simulated crossovers against the theory.",
        "At 0.078 % drive the force reaching the plant stays below fc for every controller "
        f"(at most {max(plant_force.values()):.3f} N against fc = {fc:g} N, from the measured "
        "L), so the stage stays in pre-rolling throughout the sweep. There the crossovers are "
        + ", ".join(f"{curves[(n, LOWEST)].crossover_hz:.3g} Hz" for n in ctrls)
        + " ("
        + ", ".join(f"{2 * np.pi * curves[(n, LOWEST)].crossover_hz:.3g} rad/s" for n in ctrls)
        + f"). Finding: against the paper's 15 / 50 / 90 the {fits} reading fits (geometric "
        f"mean misfit ×{misfit[fits]:.2f}, against ×{max(misfit.values()):.2f} for the other).",
    ]
    s.results = {
        "crossover_hz": {
            f"{n} @ {d}": curves[(n, d)].crossover_hz for n in ctrls for d in SECTION9_DRIVES
        },
        "plant_force_at_lowest_drive_N": plant_force,
        "reading_misfit": misfit,
        "reading_that_fits": fits,
        "high_drive_deviation_db_deg": dev,
        "low_frequency_gain_db": gain,
        "tau_theory_s": theory,
        "low_drive_order_holds": ok_order,
    }
    return s
