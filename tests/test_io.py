"""Measured logs: reading, writing, and the errors for malformed files (issue 5)."""

from __future__ import annotations

from pathlib import Path

import niasa
import numpy as np
import pytest
from niasa.identify import friction_from_motion
from niasa.io import Log, LogError, load_log, save_log


@pytest.fixture(scope="module")
def trace() -> niasa.Trace:
    stage = niasa.Stage.als130h()
    prof = niasa.profiles.decaying_sine(1e-6, 16.0, duration=0.5)
    return niasa.simulate(stage, niasa.tunings.factory(stage), prof, 0.5, seed=2)


def _write(path: Path, header: str, rows: list[str]) -> Path:
    path.write_text("\n".join([header, *rows]) + "\n", encoding="utf-8")
    return path


def _rows(n: int = 20, dt: float = 1.25e-4) -> list[str]:
    return [f"{k * dt!r},{float(1e-6 * np.sin(k / 3))!r},{0.01 * k!r}" for k in range(n)]


@pytest.mark.parametrize("suffix", [".csv", ".npz"])
def test_log_round_trip_identifies_the_same(tmp_path: Path, trace, suffix: str) -> None:
    stage = niasa.Stage.als130h()
    path = save_log(tmp_path / f"log{suffix}", trace)
    log = load_log(path)
    np.testing.assert_array_equal(log.t, trace.t)
    np.testing.assert_array_equal(log.position, trace.measured)
    np.testing.assert_array_equal(log.current, trace.current)
    assert log.sample_rate == pytest.approx(8000.0)
    mem = friction_from_motion(trace.t, trace.measured, trace.current, stage).fit()
    disk = friction_from_motion(log.t, log.position, log.current, stage).fit()
    assert disk.sigma == mem.sigma and disk.fc == mem.fc


def test_units_from_header_and_caller(tmp_path: Path) -> None:
    rows = [f"{k * 0.125!r},{float(np.sin(k / 3))!r},{10.0 * k!r}" for k in range(20)]
    p = _write(tmp_path / "u.csv", "time [ms],pos [um],i [mA]", rows)
    log = load_log(p, time="time", position="pos", current="i")
    assert log.t[1] == pytest.approx(1.25e-4)
    assert np.max(np.abs(log.position)) < 1.01e-6
    assert log.current[1] == pytest.approx(0.01)
    with pytest.raises(LogError, match="declares unit 'um'") as e:
        load_log(p, time="time", position="pos", current="i", position_unit="nm")
    assert e.value.column == "pos"
    p2 = _write(tmp_path / "v.csv", "t,position,current", rows)
    with pytest.raises(LogError, match="wrong time_unit"):
        load_log(p2)  # 0.125 s per sample: the times were in ms
    log2 = load_log(p2, time_unit="ms", position_unit="um", current_unit="mA")
    np.testing.assert_allclose(log2.position, log.position)
    with pytest.raises(LogError, match="unknown position unit"):
        load_log(p2, time_unit="ms", position_unit="inch")


def test_wrong_position_unit_is_caught(tmp_path: Path) -> None:
    rows = [f"{k * 1.25e-4!r},{5e6 + k!r},0.0" for k in range(20)]  # nm written as m
    p = _write(tmp_path / "w.csv", "t,position,current", rows)
    with pytest.raises(LogError, match=r"row 1, column 'position'.*wrong position_unit"):
        load_log(p)
    assert load_log(p, position_unit="nm").position[0] == pytest.approx(5e-3)


def test_missing_column(tmp_path: Path) -> None:
    p = _write(tmp_path / "m.csv", "t,position,amps", _rows())
    with pytest.raises(LogError, match="missing column 'current'") as e:
        load_log(p)
    assert e.value.column == "current"


def test_non_monotonic_and_irregular_time(tmp_path: Path) -> None:
    rows = _rows()
    rows[5], rows[6] = rows[6], rows[5]
    p = _write(tmp_path / "n.csv", "t,position,current", rows)
    with pytest.raises(LogError, match=r"row 7, column 't'.*does not increase") as e:
        load_log(p)
    assert e.value.row == 7
    rows = _rows()
    rows = rows[:10] + rows[11:]  # one sample dropped
    p = _write(tmp_path / "g.csv", "t,position,current", rows)
    with pytest.raises(LogError, match=r"row 11, column 't'.*irregular"):
        load_log(p)


def test_nan_and_garbage(tmp_path: Path) -> None:
    rows = _rows()
    rows[3] = "0.000375,nan,0.03"
    p = _write(tmp_path / "x.csv", "t,position,current", rows)
    with pytest.raises(LogError, match=r"row 4, column 'position'.*not finite") as e:
        load_log(p)
    assert (e.value.row, e.value.column) == (4, "position")
    rows[3] = "0.000375,abc,0.03"
    p = _write(tmp_path / "y.csv", "t,position,current", rows)
    with pytest.raises(LogError, match=r"row 4, column 'position'.*'abc' is not a number"):
        load_log(p)
    rows[3] = "0.000375,0.0"
    p = _write(tmp_path / "z.csv", "t,position,current", rows)
    with pytest.raises(LogError, match="row 4: 2 fields"):
        load_log(p)


def test_npz_errors_and_missing_file(tmp_path: Path) -> None:
    p = tmp_path / "a.npz"
    t = np.arange(10) * 1.25e-4
    x = np.zeros(10)
    x[2] = np.inf
    np.savez(p, t=t, position=x, current=np.zeros(10))
    with pytest.raises(LogError, match=r"row 3, column 'position'"):
        load_log(p)
    with pytest.raises(LogError, match="no such file"):
        load_log(tmp_path / "none.csv")
    with pytest.raises(LogError, match="position and current"):
        save_log(tmp_path / "b.csv", t)
    assert isinstance(load_log(save_log(tmp_path / "c.csv", Log(t, t, t))), Log)
    assert issubclass(LogError, ValueError) and issubclass(LogError, niasa.NiasaError)
