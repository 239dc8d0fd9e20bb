"""The ``niasa`` workflow commands: simulate, campaign, shootout, identify, --version."""

from __future__ import annotations

import niasa
import numpy as np
import pytest
from niasa.cli import main


def test_version(capsys) -> None:
    with pytest.raises(SystemExit) as e:
        main(["--version"])
    assert e.value.code == 0 and niasa.__version__ in capsys.readouterr().out


def test_simulate_own_stage_and_controller(tmp_path, capsys) -> None:
    stage = niasa.Stage.als130h(noise=False, mass=2.0)
    stage.save(tmp_path / "stage.toml")
    niasa.tunings.niasa_for(niasa.tunings.factory(stage)).save(tmp_path / "ctrl.toml")
    pytest.importorskip("matplotlib")
    code = main(
        [
            "simulate",
            "--stage",
            str(tmp_path / "stage.toml"),
            "--controller",
            str(tmp_path / "ctrl.toml"),
            "--duration",
            "0.3",
            "--out",
            str(tmp_path / "trace.csv"),
            "--figure",
            str(tmp_path / "error.png"),
        ]
    )
    out = capsys.readouterr().out
    assert code == 0 and "settling to ±3 nm" in out and "Niasa(" in out
    import pandas as pd

    df = pd.read_csv(tmp_path / "trace.csv", index_col=0)
    assert "position" in df.columns and len(df) == 2400
    assert (tmp_path / "error.png").stat().st_size > 1000


def test_campaign_writes_tables(tmp_path, capsys) -> None:
    pytest.importorskip("pyarrow")
    code = main(
        [
            "campaign",
            "--no-noise",
            "--passes",
            "1",
            "--record",
            "0.3",
            "--controller",
            "A=pid",
            "--out",
            str(tmp_path / "steps.parquet"),
            "--summary",
            str(tmp_path / "summary.csv"),
        ]
    )
    assert code == 0
    import pandas as pd

    steps = pd.read_parquet(tmp_path / "steps.parquet")
    assert set(steps["controller"]) == {"A"} and len(steps) == 10
    assert "mean" in pd.read_csv(tmp_path / "summary.csv").columns
    assert "CampaignResult" in capsys.readouterr().out


def test_identify_a_log_in_counts(tmp_path, capsys) -> None:
    from niasa.identify import identification_run

    stage = niasa.Stage.als130h()
    run = identification_run(stage, niasa.tunings.factory(stage), 8.0)
    counts = np.round(run.trace.measured / stage.encoder_resolution)
    np.savez(tmp_path / "log.npz", time=run.trace.t, position=counts, current=run.trace.current)
    code = main(
        [
            "identify",
            str(tmp_path / "log.npz"),
            "--time-column",
            "time",
            "--position-unit",
            "counts",
            "--resolution",
            repr(stage.encoder_resolution),
            "--out",
            str(tmp_path / "fit.csv"),
        ]
    )
    out = capsys.readouterr().out
    assert code == 0 and "DahlFit(sigma=8." in out
    import pandas as pd

    fit = pd.read_csv(tmp_path / "fit.csv")
    assert fit["sigma"].iloc[0] == pytest.approx(8.66e6, rel=0.1)


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["simulate", "--distance", "abc"], "invalid float value"),
        (["simulate", "--stage", "/no/such/stage.toml"], "stage.toml"),
        (["simulate", "--controller", "pid", "--controller", "niasa"], "one --controller"),
        (["simulate", "--out", "trace.txt"], ".csv or .parquet"),
        (["campaign", "--figure", "f.gif"], ".png"),
        (["identify"], "LOG"),
        (["identify", "/no/such/log.csv"], "no such file"),
        (["simulate", "--duration=-1"], "duration"),
    ],
)
def test_bad_arguments_exit_2_with_one_line(argv, message, capsys) -> None:
    assert main(argv) == 2
    captured = capsys.readouterr()
    err = captured.err.strip()
    assert message in err and "\n" not in err and "Traceback" not in err


def test_help_has_examples(capsys) -> None:
    for name in ("simulate", "campaign", "shootout", "identify"):
        with pytest.raises(SystemExit) as e:
            main([name, "--help"])
        assert e.value.code == 0
        assert "examples:" in capsys.readouterr().out


def test_stage_file_of_the_wrong_kind(tmp_path, capsys) -> None:
    niasa.tunings.factory(niasa.Stage.als130h()).save(tmp_path / "pid.toml")
    assert main(["simulate", "--stage", str(tmp_path / "pid.toml")]) == 2
    assert "not a Stage" in capsys.readouterr().err


def test_shootout_on_the_three_plants(tmp_path, capsys) -> None:
    pytest.importorskip("pyarrow")
    code = main(
        [
            "shootout",
            "--no-noise",
            "--passes",
            "1",
            "--record",
            "0.3",
            "--controller",
            "pid",
            "--out",
            str(tmp_path / "s.parquet"),
            "--table",
            str(tmp_path / "t.csv"),
        ]
    )
    assert code == 0 and "ShootoutResult" in capsys.readouterr().out
    res = niasa.ShootoutResult.load(tmp_path / "s.parquet")
    assert res.plants == ["Dahl", "LuGre", "Maxwell-slip"] and res.compensators == ["PID"]
