"""`niasa reproduce --quick`: the report's structure and the physics directions it must show."""

from __future__ import annotations

import json
import os
import re
import shutil
import subprocess

import niasa
import numpy as np
import pytest
from niasa.campaigns.shootout import rivals
from niasa.reproduce import EXPERIMENTS, PAPER, reproduce
from niasa.reproduce.report import Comparison

pytestmark = pytest.mark.slow


@pytest.fixture(scope="module")
def report(tmp_path_factory):
    out = tmp_path_factory.mktemp("report")
    rep = reproduce(out, quick=True, seed=0, progress=False)
    return out, rep, json.loads((out / "results.json").read_text())


def _section(results: dict, number: int) -> dict:
    return next(s for s in results["sections"] if s["number"] == number)


def test_report_structure(report):
    out, rep, results = report
    assert [s.number for s in rep.sections] == sorted(s.number for s in rep.sections)
    assert {s.number for s in rep.sections} == set(range(1, 16))
    assert len(EXPERIMENTS) == 15
    md = (out / "report.md").read_text()
    html = (out / "report.html").read_text()
    assert "| quantity | paper | this simulation | difference | note |" in md
    assert "## Headline numbers" in md and len(rep.headlines()) >= 10
    for s in rep.sections:
        assert f"## {s.number}. {s.title}" in md
        for f in s.figures:
            assert (out / f.file).stat().st_size > 1000
            assert f.caption
    # Self-contained: every figure is embedded, nothing is fetched.
    assert html.count("data:image/png;base64,") == sum(len(s.figures) for s in rep.sections)
    assert not re.search(r'src="(?!data:)', html)
    assert results["settings"]["quick"] is True
    assert "stage" in results["settings"]


def test_paper_numbers_only_in_the_paper_column(report):
    """Fails if an experiment reports a paper number as its simulated value (e.g.
    ``Comparison(q, key, PAPER[key].value)``, in the paper's unit or scaled back from it): no
    simulated value equals the paper's to 12 digits, which a simulation does not hit by chance."""
    _, rep, _ = report
    checked = 0
    for s in rep.sections:
        for c in s.comparisons:
            assert c.key is None or c.key in PAPER
            assert np.isfinite(c.value) or np.isnan(c.value)
            if c.key is None or not np.isfinite(c.value):
                continue
            paper = PAPER[c.key].value
            for simulated in (c.value, c.simulation):
                assert not np.isclose(simulated, paper, rtol=1e-12, atol=0.0), (
                    f"section {s.number}, {c.quantity}: the simulated value is the paper's {paper}"
                )
            checked += 1
    assert checked >= 20, checked
    # A comparison's paper column comes from the table, its simulated value from the caller.
    c = Comparison("x", "exp1.crossover", 99.0)
    assert c.paper == PAPER["exp1.crossover"].value and c.value == 99.0


def test_niasa_reduces_settling_at_every_tolerance(report):
    _, _, results = report
    for number in (5, 6):
        reductions = _section(results, number)["results"]["reduction_percent"]
        assert len(reductions) == 6
        assert all(r > 0 for r in reductions.values()), reductions


def test_in_position_noise(report):
    """NIASA does not raise the in-position noise: with and without it, the noise floor (last
    0.5 s of the record) agrees within 25 % for each tuning, and the Table-3 figure (0.5 s after
    settling to ±3 nm, which for the PID still holds its slow creep) is no higher with NIASA."""
    _, _, results = report
    r = _section(results, 7)["results"]
    floor = r["noise_floor_m"]
    for base in ("PID", "HP PID+AFF"):
        a, b = floor[base], floor[f"{base}+NIASA"]
        assert max(a, b) / min(a, b) < 1.25, floor
    assert all(0.2e-9 < v < 1e-9 for v in floor.values()), floor
    table3 = r["in_position_noise_m"]
    assert table3["PID+NIASA"] <= table3["PID"]
    assert table3["HP PID+AFF+NIASA"] <= table3["HP PID+AFF"]
    assert (
        max(table3["PID+NIASA"], table3["HP PID+AFF+NIASA"])
        / min(table3["PID+NIASA"], table3["HP PID+AFF+NIASA"])
        < 1.25
    )


def test_low_drive_crossover_order(report):
    _, _, results = report
    c = _section(results, 9)["results"]["crossover_hz"]
    low = 0.00625
    assert c[f"PID @ {low}"] < c[f"NIASA σ̂=4 @ {low}"] < c[f"NIASA σ̂=8 @ {low}"]


def test_settings_block_says_how_the_report_was_made(report):
    out, _, results = report
    md = (out / "report.md").read_text()
    head = md.split("## Headline numbers")[0]
    assert "## How this report was made" in head
    for key in ("quick (reduced counts)", "seed", "git revision", "wall time", "date"):
        assert key in head, key
    assert "**This is a quick run**" in head
    assert results["settings"]["mode"].startswith("quick")


def test_differences_carry_units_and_percentage_points(report):
    _, rep, _ = report
    rows = {r[1]: r for r in rep.headlines()}
    reduction = rows["smallest reduction over the tolerances"]
    assert reduction[4].endswith("pp"), reduction
    crossover = rows["factory PID crossover (discrete loop)"]
    assert " Hz" in crossover[4], crossover


def test_deviation_notes_are_backed_by_measured_numbers(report):
    """Every explanation of an experiment-1/2 reduction row names a measured share or error."""
    _, rep, results = report
    for s in rep.sections:
        if s.number in (5, 6):
            for c in s.comparisons:
                if c.headline:
                    assert re.search(r"\d+ %", c.note), c.note
    exp2 = _section(results, 6)["results"]
    ev = exp2["evidence"]["HP PID+AFF"]
    late = exp2["sampled_feedforward"]["end_error_m"][1]
    # The interval feedforward leaves the stage far closer at the end of the profile.
    assert ev["end_error_abs"] < 0.5 * late
    assert len(exp2["corners"]["reductions"]) >= 2


def test_lowest_drive_stays_below_fc_and_both_readings_are_compared(report):
    _, rep, results = report
    r = _section(results, 9)["results"]
    fc = niasa.Stage.als130h().friction.fc
    assert all(f < fc for f in r["plant_force_at_lowest_drive_N"].values())
    assert r["reading_that_fits"] in ("Hz", "rad/s")
    readings = [c.unit for s in rep.sections for c in s.comparisons if "0.078 %" in c.quantity]
    assert readings.count("Hz") == 3 and readings.count("rad/s") == 3


def test_time_constant_compares_only_prerolling_tails(report):
    _, _, results = report
    rows = _section(results, 10)["results"]["rows"]
    assert any(r["prerolling"] for r in rows)
    for r in rows:
        assert (r["tau_law_s"] is not None) == r["prerolling"]
        if not r["prerolling"]:
            assert r["reversals"] == 0 and r["slope_ratio"] < 0.2


def test_plants_section_compares_three_friction_families(report):
    _, _, results = report
    r = _section(results, 12)["results"]
    keys = {f"{e} {p}" for e in ("exp1", "exp2") for p in ("Dahl", "LuGre", "Maxwell-slip")}
    assert set(r["reduction_percent"]) == keys
    # NIASA still helps at ±3 nm on every plant, with its Dahl model.
    assert all(v[0] > 0 for v in r["reduction_percent"].values())
    assert all(np.isfinite(v) for v in r["tail_stiffness_N_per_m"].values())
    # The Dahl plant's numbers are sections 5 and 6's own campaigns.
    exp1 = _section(results, 5)["results"]["reduction_percent"]
    assert r["reduction_percent"]["exp1 Dahl"] == pytest.approx(list(exp1.values()))


def test_shootout_section_compares_every_compensator_on_every_plant(report):
    out, rep, results = report
    r = _section(results, 13)["results"]
    stage = niasa.Stage.als130h()
    pid = niasa.tunings.factory(stage)
    rows = set(rivals(stage, pid, niasa.profiles.point_to_point(5e-3, 1.0))[0])
    for key in ("exp1", "exp2", "exp1.flexible", "exp2.flexible"):
        red = r[key]["reduction"]
        assert set(red["plant"]) == {"Dahl", "LuGre", "Maxwell-slip", "Elastoplastic", "GMS"}
        assert set(red["compensator"]) == rows - {"PID"}
    # Each verdict's driver is measured: the friction held and the law's integral [N].
    assert set(r["drivers"]) >= {"PID", "HIGS", "impulsive"}
    for exp in ("exp1", "exp2"):
        case = r["drivers"]["PID"][exp]["Elastoplastic"]
        assert case["held"] > 0.01 and case["integral"] > 0 and case["rest"] > 0
    md = (out / "report.md").read_text()
    assert "not at each method's best" in md
    section = next(s for s in rep.sections if s.number == 13)
    assert sum("**" in line for line in section.text) == 11  # one verdict per compensator
    # The shaped baseline's times count from the end of the unshaped move (issue 23).
    for key in ("exp1", "exp2", "exp1.flexible", "exp2.flexible"):
        offsets = r[key]["offsets"]
        assert offsets["PID"] == 0.0 and offsets["PID + shaped ref."] > 0.0
    assert "the end of the unshaped move" in md


def test_identification_recovers_the_truth(report):
    _, _, results = report
    r = _section(results, 4)["results"]
    for group in r["profile_summary"].values():
        assert group["sigma_error"]["median_abs"] < 0.10
        assert group["fc_error"]["median_abs"] < 0.10
    for group in r["settling_summary"].values():
        assert group["sigma_error"]["median_abs"] < 0.25
        assert group["fc_error"]["median_abs"] < 0.25


def _chromium() -> str | None:
    for name in ("chromium", "chromium-browser", "google-chrome"):
        if path := shutil.which(name):
            return path
    return None


def test_report_renders_in_headless_chromium(report):
    out, rep, _ = report
    browser = _chromium()
    if browser is None:
        if os.environ.get("NIASA_SKIP_BROWSER"):
            pytest.skip("no Chromium and NIASA_SKIP_BROWSER is set")
        pytest.fail("headless Chromium not found: scripts/setup.sh test installs Debian's chromium")
    proc = subprocess.run(
        [
            browser,
            "--headless",
            "--no-sandbox",
            "--disable-gpu",
            "--virtual-time-budget=10000",
            "--dump-dom",
            (out / "report.html").as_uri(),
        ],
        capture_output=True,
        text=True,
        timeout=120,
        check=True,
    )
    body = re.search(r"<body[^>]*>", proc.stdout)
    assert body, proc.stdout[:500]
    total = int(re.search(r'data-images-total="(\d+)"', body.group(0)).group(1))
    loaded = int(re.search(r'data-images-loaded="(\d+)"', body.group(0)).group(1))
    assert total == sum(len(s.figures) for s in rep.sections) > 20
    assert loaded == total


def test_cli_quick(tmp_path):
    """Fails if the command writes no report, or one that does not say which niasa made it."""
    from niasa.cli import main

    assert main(["reproduce", "--quick", "--out", str(tmp_path), "--only", "hysteresis"]) == 0
    assert (tmp_path / "report.html").exists()
    settings = json.loads((tmp_path / "results.json").read_text())["settings"]
    assert settings["niasa_version"] == niasa.__version__ != ""
    assert niasa.__version__ in (tmp_path / "report.md").read_text()


def test_cli_lists_typeable_slugs_and_refuses_unknown_ones(tmp_path, capsys):
    from niasa.cli import main

    assert main(["reproduce", "--list"]) == 0
    listed = [line.split()[0] for line in capsys.readouterr().out.splitlines()]
    assert listed == [slug for slug, _, _ in EXPERIMENTS]
    assert all(re.fullmatch(r"[a-z0-9-]+", slug) for slug in listed)
    assert main(["reproduce", "--out", str(tmp_path), "--only", "Dahl hysteresis"]) == 2
    assert "hysteresis" in capsys.readouterr().err


@pytest.mark.parametrize("fmt", ["svg", "pdf"])
def test_figure_formats(tmp_path, fmt):
    out = tmp_path / fmt
    rep = reproduce(out, quick=True, only=["hysteresis"], figure_format=fmt, dpi=50)
    figures = [f for s in rep.sections for f in s.figures]
    assert figures and all(f.file.endswith(f".{fmt}") and (out / f.file).exists() for f in figures)
    html = (out / "report.html").read_text()
    mime = "image/svg+xml" if fmt == "svg" else "image/png"
    assert html.count(f"data:{mime};base64,") == len(figures)
