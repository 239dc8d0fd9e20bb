"""Experiment 7: in-position noise of the four configurations (Table 3)."""

from __future__ import annotations

import numpy as np

from niasa.reproduce.context import Context
from niasa.reproduce.exp_settling import (
    RECORD,
    example_traces,
    run_campaign,
    setup_exp1,
    setup_exp2,
)
from niasa.reproduce.report import Comparison, Section, Table

_CONFIGS = (
    ("exp1", "PID", "PID", "table3.PID"),
    ("exp1", "PID+NIASA", "PID+NIASA", "table3.PID+NIASA"),
    ("exp2", "HP PID+AFF", "HP PID+AFF", "table3.HP PID+AFF"),
    ("exp2", "HP PID+AFF+NIASA", "HP PID+AFF+NIASA", "table3.HP PID+AFF+NIASA"),
)


def run(ctx: Context) -> Section:
    """Reads the campaigns of experiments 1 and 2 (run here if they have not run yet)."""
    s = Section("In-position noise (Table 3)")
    setups = {"exp1": setup_exp1(ctx), "exp2": setup_exp2(ctx)}
    for key, setup in setups.items():
        run_campaign(ctx, setup, key)
    rows = []
    values = {}
    for key, name, label, _ in _CONFIGS:
        steps = ctx.campaigns[key].steps
        ip = steps.loc[steps.controller == name, "in_position_noise"].to_numpy()
        ok = ip[np.isfinite(ip)]
        mean = float(ok.mean()) if ok.size else float("nan")
        values[label] = mean
        rows.append(
            [
                label,
                f"{mean * 1e9:.3f}",
                f"{np.median(ok) * 1e9:.3f}" if ok.size else "n/a",
                f"{ok.size} / {ip.size}",
            ]
        )
    # The noise floor: RMS over the last 0.5 s of a full record, re-simulated steps.
    floor = {}
    for key, name, label, _ in _CONFIGS:
        setup = setups[key]
        ctrl = setup.pid if name == setup.base else ctx.niasa(setup.pid)
        traces = example_traces(ctx, setup, ctx.campaigns[key], ctrl, count=8, record=RECORD)
        tail = int(0.5 * ctx.stage.sample_rate)
        floor[label] = float(np.mean([np.sqrt(np.mean(t.error[-tail:] ** 2)) for t in traces]))
    for row, label in zip(rows, floor, strict=True):
        row.append(f"{floor[label] * 1e9:.3f}")
    for _, _, label, paper_key in _CONFIGS:
        s.comparisons.append(
            Comparison(
                f"in-position noise, {label}",
                paper_key,
                values[label],
                1e9,
                f"noise floor (last 0.5 s of the record) {floor[label] * 1e9:.2f} nm rms; the "
                f"Table-3 figure is {values[label] / floor[label]:.2f} × that",
                headline=True,
            )
        )
    finite = [v for v in values.values() if np.isfinite(v)]
    spread = (max(finite) / min(finite) - 1) * 100 if finite else float("nan")
    floor_spread = (max(floor.values()) / min(floor.values()) - 1) * 100
    s.tables.append(
        Table(
            "RMS position error over 0.5 s after settling to ±3 nm [nm rms]",
            [
                "configuration",
                "mean",
                "median",
                "steps with a full window",
                "noise floor: last 0.5 s of a 3 s record",
            ],
            rows,
        )
    )
    s.text = [
        "The paper's definition: the RMS of the position error over the 500 ms that follow "
        "settling to ±3 nm, per step, averaged over the steps. Here the error is the encoder's "
        "(quantised, noisy) reading, as on the real drive.",
        f"The four configurations differ by {spread:.0f} % (largest over smallest); measured "
        f"here, the Table-3 figure is {min(finite) * 1e9:.2f}–{max(finite) * 1e9:.2f} nm rms "
        "against the paper's 0.48–0.50 nm. The simulated levels follow from one calibration of "
        "the stage's noise (niasa-core stage.rs); section 11 reruns experiment 1 with the noise "
        "scaled from 0 to 2 ×. The last column separates the noise from the end of the settling: "
        f"the RMS error over the last 0.5 s of a {RECORD:g} s record (8 re-simulated steps per "
        "configuration), when every controller has settled, is "
        f"{min(floor.values()) * 1e9:.2f}–{max(floor.values()) * 1e9:.2f} nm rms and differs by "
        f"{floor_spread:.0f} % across the four (largest over smallest; the paper: 'no "
        "significant change … with or without the settling compensation'). Where a row's "
        "Table-3 figure is above its floor, its 0.5 s window after the ±3 nm crossing still "
        "holds part of the settling.",
    ]
    s.results = {
        "in_position_noise_m": values,
        "spread_percent": spread,
        "noise_floor_m": floor,
        "noise_floor_spread_percent": floor_spread,
    }
    return s
