"""No user file is ever lost or silently changed (issue 17).

Each test names the defect it pins ("fails if ..."): writes are atomic (a failed write leaves
the previous file, checked under a file-size limit), outputs never clobber inputs or each
other, ``reproduce --out`` replaces only what a report wrote, a cut or malformed TOML file is a
named error, names collide loudly, and wide logs and huge worker counts stay bounded.
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import textwrap
import threading
import time
from pathlib import Path

import niasa
import numpy as np
import pandas as pd
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from niasa._model import read
from niasa.cli import main

STAGE = niasa.Stage.als130h()
PID = niasa.tunings.factory(STAGE)
MOVE = niasa.profiles.point_to_point(1e-3, 1.0)
ONE = niasa.StepPattern(up=1, back=1, passes=1)
TOLS = np.array([3, 10]) * 1e-9


def _python(code: str, timeout: float = 120) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, "-c", textwrap.dedent(code)],
        capture_output=True,
        text=True,
        timeout=timeout,
    )


_FSIZE = """
import resource, signal
signal.signal(signal.SIGXFSZ, signal.SIG_IGN)   # a write past the limit fails with EFBIG
resource.setrlimit(resource.RLIMIT_FSIZE, ({limit}, {limit}))
"""
"""Preamble of a child process whose writes fail beyond ``limit`` bytes per file."""


@pytest.fixture(scope="module")
def small_result():
    return niasa.campaign(
        STAGE,
        {"PID": PID},
        MOVE,
        ONE,
        tolerances=TOLS,
        record=0.3,
        in_position_window=0.1,
        progress=False,
    )


# -- atomic writes ----------------------------------------------------------------------------


def test_failed_result_save_leaves_the_previous_file(tmp_path, small_result):
    """Fails if ``CampaignResult.save`` writes the target in place (pyarrow deletes a file
    it fails to write: the previous result would be lost)."""
    path = tmp_path / "r.parquet"
    small_result.save(path)
    before = path.read_bytes()
    code = (
        _FSIZE.format(limit=len(before) + 100)
        + f"""
import niasa, pandas as pd
res = niasa.CampaignResult.load({str(path)!r})
big = niasa.CampaignResult(pd.concat([res.steps] * 200, ignore_index=True), res.tolerances,
                           res.controllers, res.settings)
try:
    big.save({str(path)!r})
except OSError as e:
    print("refused", e.errno)
"""
    )
    out = _python(code)
    assert "refused" in out.stdout, out.stderr[-2000:]
    assert path.read_bytes() == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["r.parquet"], "temporary left behind"
    assert niasa.CampaignResult.load(path).steps.equals(small_result.steps)


def test_failed_toml_save_leaves_the_previous_file(tmp_path):
    """Fails if ``Model.save`` writes with ``Path.write_text`` (a write cut by a full disk
    leaves half a stage)."""
    path = tmp_path / "stage.toml"
    STAGE.save(path)
    before = path.read_bytes()
    code = (
        _FSIZE.format(limit=200)
        + f"""
import niasa
try:
    niasa.Stage.als130h().replace(mass=2.0).save({str(path)!r})
except OSError as e:
    print("refused", e.errno)
"""
    )
    out = _python(code)
    assert "refused" in out.stdout, out.stderr[-2000:]
    assert path.read_bytes() == before
    assert niasa.Stage.load(path) == STAGE
    assert [p.name for p in tmp_path.iterdir()] == ["stage.toml"]


def test_failed_cli_table_write_leaves_the_previous_table(tmp_path):
    """Fails if the CLI truncates an existing table in place before writing it."""
    path = tmp_path / "trace.csv"
    path.write_text("precious,table\n1,2\n")
    code = (
        _FSIZE.format(limit=4096)
        + f"""
from niasa.cli import main
print("exit", main(["simulate", "--duration", "0.3", "--out", {str(path)!r}]))
"""
    )
    out = _python(code)
    assert "exit 2" in out.stdout, (out.stdout, out.stderr[-2000:])
    assert path.read_text() == "precious,table\n1,2\n"
    assert [p.name for p in tmp_path.iterdir()] == ["trace.csv"]


def test_atomic_write_follows_a_symlink(tmp_path):
    """Fails if a write replaces a symbolic link by a file instead of writing its target."""
    from niasa._files import atomic_write

    target = tmp_path / "real.txt"
    target.write_text("old")
    link = tmp_path / "link.txt"
    link.symlink_to(target)
    with atomic_write(link) as fh:
        fh.write("new")
    assert link.is_symlink() and target.read_text() == "new"


# -- TOML files that know they are whole ------------------------------------------------------


@pytest.mark.parametrize(
    "obj",
    [
        STAGE,
        PID,
        niasa.tunings.niasa_for(PID),
        niasa.control.FrictionFeedforward.default(PID, STAGE.friction),
    ],
    ids=lambda o: o.kind,
)
def test_every_cut_of_a_saved_file_is_a_named_error(tmp_path, obj):
    """Fails if a file cut short loads as another object: a stage cut before ``[friction]``
    read as friction-free, a PID cut after ``kd`` read without its filter and feedforward."""
    path = tmp_path / "full.toml"
    obj.save(path)
    text = path.read_text()
    assert type(obj).load(path) == obj
    lines = text.splitlines(keepends=True)
    cut = tmp_path / "cut.toml"
    for n in range(1, len(lines)):
        cut.write_text("".join(lines[:n]))
        with pytest.raises(niasa.ParameterError, match="cut short") as e:
            type(obj).load(cut)
        assert str(cut) in str(e.value)


def test_hand_written_toml_without_the_niasa_lines_still_loads(tmp_path):
    path = tmp_path / "hand.toml"
    path.write_text('kind = "Dahl"\nsigma = 8.66e6\nfc = 0.64\n')
    assert niasa.Dahl.load(path) == niasa.Dahl(8.66e6, 0.64)


def test_toml_with_a_byte_order_mark_loads(tmp_path):
    """Fails if a file saved by Notepad (UTF-8 with BOM) is refused."""
    path = tmp_path / "bom.toml"
    STAGE.save(path)
    path.write_bytes(b"\xef\xbb\xbf" + path.read_bytes())
    assert niasa.Stage.load(path) == STAGE


@pytest.mark.parametrize(
    ("text", "words"),
    [
        (b'kind = "Stage"\nmass = \xff\n', ["not UTF-8"]),
        (b"kind = [1]\n", ["kind = [1]"]),
        (b"[kind]\nx = 1\n", ["kind = {'x': 1}"]),
        (b'kind = "Dahl"\nsigma = "8.66e6"\nfc = 0.64\n', ["sigma"]),
        (b'kind = "Dahl"\nsigma = 8.66e6\nfc = true\n', ["fc"]),
        (b'kind = "Dahl"\nsigma = [8.66e6]\nfc = 0.64\n', ["sigma"]),
        (b"kind = 'Stage'\nmass = =\n", ["not TOML"]),
    ],
)
def test_bad_toml_is_a_parameter_error_naming_file_and_key(tmp_path, text, words):
    """Fails if a malformed file leaks ``UnicodeDecodeError`` or ``TypeError: unhashable``,
    or if a boolean is read as a number (``mass = true`` as 1 kg)."""
    path = tmp_path / "bad.toml"
    path.write_bytes(text)
    with pytest.raises(niasa.ParameterError) as e:
        read(path)
    for w in [str(path), *words]:
        assert w in str(e.value), str(e.value)


def test_stage_file_with_boolean_mass_names_the_table(tmp_path):
    path = tmp_path / "s.toml"
    d = STAGE.to_dict()
    d["friction"]["sigma"] = True
    from niasa._model import to_toml

    path.write_text(to_toml(d))
    with pytest.raises(niasa.ParameterError, match=r"\[friction\].*sigma"):
        niasa.Stage.load(path)
    with pytest.raises(niasa.ParameterError, match="mass"):
        niasa.Stage(mass=True, friction=None, sample_rate=8e3, force_constant=1, current_limit=1)


@pytest.mark.parametrize("body", [b"\xff\xfe", b"kind = [1]\n", b"[kind]\n"])
def test_cli_bad_stage_file_is_one_line_exit_2(tmp_path, capsys, body):
    path = tmp_path / "s.toml"
    path.write_bytes(body)
    assert main(["simulate", "--stage", str(path)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "Traceback" not in err and str(path) in err


FUZZ_EXAMPLES = int(os.environ.get("NIASA_FILE_FUZZ_EXAMPLES", "150"))
"""Examples per file fuzz test (the TOML loader; the CLI gets twice as many); a long run:
``NIASA_FILE_FUZZ_EXAMPLES=5000 pytest tests/test_files.py -k fuzz``."""


@settings(
    max_examples=FUZZ_EXAMPLES,
    deadline=None,
    suppress_health_check=[HealthCheck.function_scoped_fixture],
)
@given(data=st.data())
def test_fuzz_toml_loader(tmp_path, data):
    """The TOML loader on mutations of saved files: every outcome is the saved object (an
    untouched or harmless change), another valid object, or a ``ParameterError``."""
    obj = data.draw(st.sampled_from([STAGE, PID, niasa.tunings.niasa_for(PID)]))
    path = tmp_path / "f.toml"
    obj.save(path)
    raw = bytearray(path.read_bytes())
    for _ in range(data.draw(st.integers(1, 4))):
        op = data.draw(st.sampled_from(["flip", "cut", "insert", "delete"]))
        k = data.draw(st.integers(0, max(len(raw) - 1, 0)))
        if op == "flip" and raw:
            raw[k] = data.draw(st.integers(0, 255))
        elif op == "cut":
            del raw[k:]
        elif op == "insert":
            raw[k:k] = data.draw(st.binary(min_size=1, max_size=8))
        elif op == "delete" and raw:
            del raw[k]
    path.write_bytes(bytes(raw))
    try:
        with niasa.unit_warnings(False):  # a mutated value may be implausible, and is used
            got = read(path)
    except niasa.ParameterError as e:
        assert str(path) in str(e)
    else:
        assert got.kind in niasa._model.kinds()


# -- outputs never clobber inputs or each other -----------------------------------------------


def _log(tmp_path: Path) -> Path:
    run = niasa.identify.identification_run(STAGE, PID, 16.0, amplitude=1e-6, seed=1)
    return niasa.io.save_log(tmp_path / "log.csv", run.trace)


@pytest.fixture
def no_work(monkeypatch):
    """Makes every workflow command's work raise: a test then shows the refusal came first."""
    import niasa.campaigns
    import niasa.cli as cli

    def boom(*_a, **_k):
        raise AssertionError("the work started before the paths were checked")

    for name in ("_simulate", "_campaign", "_shootout", "_identify"):
        monkeypatch.setattr(cli, name, boom)
    monkeypatch.setattr(niasa.campaigns, "campaign", boom)


def test_identify_output_on_its_log_is_refused(tmp_path, capsys, no_work):
    """Fails if ``niasa identify log.csv --out log.csv`` replaces the measured log."""
    log = _log(tmp_path)
    before = log.read_bytes()
    assert main(["identify", str(log), "--out", str(log)]) == 2
    err = capsys.readouterr().err
    assert "input LOG" in err and err.count("\n") == 1
    assert log.read_bytes() == before
    alias = tmp_path / "alias.csv"
    alias.symlink_to(log)
    assert main(["identify", str(log), "--out", str(alias)]) == 2
    hard = tmp_path / "hard.csv"
    os.link(log, hard)
    assert main(["identify", str(hard), "--out", str(log)]) == 2
    assert log.read_bytes() == before


@pytest.mark.parametrize(
    "argv",
    [
        ["campaign", "--out", "a.csv", "--table", "a.csv"],
        ["shootout", "--out", "a.parquet", "--summary", "./a.parquet"],
        ["simulate", "--out", "x.csv", "--stage", "x.csv"],
        ["simulate", "--controller", "c.toml", "--figure", "c.toml"],
    ],
)
def test_coinciding_outputs_are_refused_before_work(tmp_path, monkeypatch, capsys, no_work, argv):
    """Fails if one output silently overwrites another, or an output an input."""
    monkeypatch.chdir(tmp_path)
    for name in ("x.csv", "c.toml"):
        (tmp_path / name).write_text("input")
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "Traceback" not in err


_TOKENS = [
    *("simulate", "campaign", "shootout", "identify", "reproduce"),
    *("--out", "--table", "--summary", "--figure", "--stage", "--controller", "--log"),
    *("--seed", "--passes", "--record", "--jobs", "--distance", "--accel", "--duration"),
    *("--quick", "--only", "--format", "--dpi", "--no-noise", "--resolution", "--list"),
    *("pid", "niasa", "X=pid", "X=niasa", "0", "-1", "2", "1e300", "nan", "inf", "hysteresis"),
    *("a.csv", "a.parquet", "b.png", "x.txt", "dir", "dir/a.csv", "missing/a.csv", "log.csv"),
    *("stage.toml", "ctrl.toml", "bad.toml", "link.csv", "", "=", "--", "-h"),
]


@settings(
    max_examples=2 * FUZZ_EXAMPLES,
    deadline=None,
    suppress_health_check=[HealthCheck.function_scoped_fixture],
)
@given(argv=st.lists(st.sampled_from(_TOKENS), max_size=8))
def test_fuzz_cli_arguments(tmp_path, monkeypatch, argv):
    """The command line on arbitrary token sequences, the work itself replaced by reading the
    stage and controller files only:
    every outcome is exit 0, exit 2 with one line on stderr, or argparse's own exit (--help,
    --version); no traceback, and no file in the directory is ever changed."""
    import contextlib
    import io

    import niasa.cli as cli
    import niasa.reproduce as rp

    monkeypatch.chdir(tmp_path)
    if not (tmp_path / "dir").exists():
        (tmp_path / "dir").mkdir()
        (tmp_path / "log.csv").write_text("t,position,current\n0,0,0\n")
        (tmp_path / "a.csv").write_text("precious")
        (tmp_path / "bad.toml").write_bytes(b"\xff kind = [1]")
        STAGE.save(tmp_path / "stage.toml")
        PID.save(tmp_path / "ctrl.toml")
        (tmp_path / "link.csv").symlink_to(tmp_path / "log.csv")
    files = {p: p.read_bytes() for p in tmp_path.rglob("*") if p.is_file()}

    def inputs_only(args):  # what each command reads before its work
        stage = cli._stage(args)
        if getattr(args, "controller", None) is not None:
            cli._controllers(args, stage, many=True)

    for name in ("_simulate", "_campaign", "_shootout", "_identify"):
        monkeypatch.setattr(cli, name, inputs_only)
    monkeypatch.setattr(rp, "reproduce", lambda *a, **k: None)
    err = io.StringIO()
    with contextlib.redirect_stderr(err), contextlib.redirect_stdout(io.StringIO()):
        try:
            code = main(list(argv))
        except SystemExit as e:  # argparse: --help, --version, or a usage error
            code = None if e.code in (0, 2) else e.code
        except AttributeError:  # the no-op reproduce returned no report
            code = 0
    assert code in (None, 0, 2), (argv, code, err.getvalue())
    assert "Traceback" not in err.getvalue()
    if code == 2 and argv and argv[0] in cli.COMMANDS:
        assert err.getvalue().count("\n") == 1, err.getvalue()
    assert {p: p.read_bytes() for p in files} == files


@pytest.mark.parametrize("option", ["--out", "--table", "--figure"])
def test_missing_output_directory_is_refused_before_work(tmp_path, capsys, no_work, option):
    """Fails if an output's directory is checked only after the work (the README promises
    before anything runs): the fixture makes the work raise."""
    suffix = ".png" if option == "--figure" else ".csv"
    argv = ["campaign", option, str(tmp_path / "missing" / f"x{suffix}")]
    assert main(argv) == 2
    assert "does not exist" in capsys.readouterr().err


def test_output_that_is_a_directory_is_refused(tmp_path, capsys, no_work):
    (tmp_path / "d.csv").mkdir()
    assert main(["simulate", "--out", str(tmp_path / "d.csv")]) == 2
    assert "is a directory" in capsys.readouterr().err


def test_cli_ctrl_c_is_one_line_exit_130(tmp_path, monkeypatch, capsys):
    """Fails if Ctrl-C in ``niasa identify`` prints a traceback."""
    import niasa.cli as cli

    def interrupted(_args):
        raise KeyboardInterrupt

    monkeypatch.setattr(cli, "_identify", interrupted)
    assert main(["identify", str(_log(tmp_path))]) == 130
    err = capsys.readouterr().err
    assert err == "niasa identify: interrupted\n"


# -- names ------------------------------------------------------------------------------------


def test_colliding_plant_names_are_refused():
    """Fails if ``{1: dahl, "1": maxwell}`` runs both plants and returns one."""
    plants = {1: STAGE.friction, "1": niasa.MaxwellSlip.matching(STAGE.friction, 4)}
    with pytest.raises(niasa.ParameterError, match="collide") as e:
        niasa.shootout(STAGE, {"PID": PID}, MOVE, plants, ONE, progress=False)
    assert e.value.parameter == "plants"


def test_cli_repeated_controller_name_is_refused(capsys, no_work):
    """Fails if ``--controller X=pid --controller X=niasa`` keeps only the second."""
    import niasa.cli as cli

    args = cli._command_parser("campaign").parse_args(
        ["--controller", "X=pid", "--controller", "X=niasa"]
    )
    with pytest.raises(cli._Usage, match="'X' is given twice"):
        cli._controllers(args, STAGE, many=True)


# -- reproduce --out: only what a report wrote ------------------------------------------------


@pytest.fixture
def tiny_report(monkeypatch):
    """``reproduce`` with one fast section that writes one figure."""
    import niasa.reproduce as rp
    from niasa.reproduce.figures import new_figure, save
    from niasa.reproduce.report import Section

    def section(ctx):
        fig, ax = new_figure()
        ax.plot([0, 1], [0, 1])
        return Section("tiny", ["a tiny section"], figures=[save(fig, ctx, "tiny.png", "x")])

    monkeypatch.setattr(rp, "EXPERIMENTS", [("tiny", "a tiny section", section)])
    return rp


def test_reproduce_never_deletes_foreign_files(tmp_path, capsys):
    """Fails if ``reproduce --out mine`` replaces a directory holding the user's ``.pdf`` and
    ``.png`` files (they looked like report figures)."""
    mine = tmp_path / "mine"
    mine.mkdir()
    (mine / "thesis.pdf").write_text("x")
    (mine / "holiday.png").write_text("y")
    argv = ["reproduce", "--quick", "--only", "hysteresis", "--out", str(mine)]
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert "holiday.png" in err and err.count("\n") == 1
    assert sorted(p.name for p in mine.iterdir()) == ["holiday.png", "thesis.pdf"]


def test_reproduce_replaces_only_its_own_unchanged_report(tmp_path, tiny_report):
    """A report directory is reusable; a changed or added file makes it foreign."""
    out = tmp_path / "rep"
    tiny_report.reproduce(out, quick=True, progress=False)
    names = sorted(p.name for p in out.iterdir())
    assert "manifest.json" in names and "tiny.png" in names
    tiny_report.reproduce(out, quick=True, progress=False)  # its own report: replaced
    assert sorted(p.name for p in out.iterdir()) == names
    (out / "report.md").write_text("my notes")
    with pytest.raises(niasa.ParameterError, match=r"'report\.md', changed"):
        tiny_report.reproduce(out, quick=True, progress=False)
    assert (out / "report.md").read_text() == "my notes"
    (out / "report.md").unlink()
    (out / "notes.txt").write_text("mine")
    with pytest.raises(niasa.ParameterError, match=r"'notes\.txt'"):
        tiny_report.check_out(out)
    assert not list(tmp_path.glob(".rep.*")), "staging left behind"


def test_reproduce_follows_a_symlinked_out(tmp_path, tiny_report):
    """Fails if a symlinked ``--out`` is replaced by a directory."""
    real = tmp_path / "real"
    real.mkdir()
    link = tmp_path / "link"
    link.symlink_to(real)
    tiny_report.reproduce(link, quick=True, progress=False)
    assert link.is_symlink() and (real / "report.html").is_file()


def test_reproduce_sigterm_removes_the_staging_directory(tmp_path):
    """Fails if SIGTERM leaves ``reproduce``'s hidden staging directory behind."""
    out = tmp_path / "rep"
    proc = subprocess.Popen(
        [
            *(sys.executable, "-m", "niasa.cli", "reproduce", "--quick"),
            *("--only", "experiment-1", "--no-progress", "--out", str(out)),
        ],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    try:
        for _ in range(1200):  # the staging directory appears with the first figure or table
            if list(tmp_path.glob(".rep.tmp-*")) or proc.poll() is not None:
                break
            time.sleep(0.05)
        assert proc.poll() is None, "finished before it could be interrupted"
        assert list(tmp_path.glob(".rep.tmp-*")), "no staging directory appeared"
        proc.send_signal(signal.SIGTERM)
        proc.wait(timeout=120)
    finally:
        proc.kill()
    assert proc.returncode != 0
    assert not list(tmp_path.glob(".rep*")), list(tmp_path.iterdir())
    assert not out.exists()


# -- bounded resources ------------------------------------------------------------------------


def test_wide_log_reads_only_its_columns_under_a_memory_cap(tmp_path):
    """Fails if ``load_log`` parses every column into Python floats: 2 000 columns × 4 000 rows
    (about 8 M cells, 170 MB as Python floats) must load under a cap of 150 MB above the
    interpreter's own footprint."""
    rows, extra = 4000, 2000
    path = tmp_path / "wide.csv"
    filler = ",".join(["0.5"] * extra)
    t = np.arange(rows) / 8000.0
    x = 1e-6 * np.sin(2 * np.pi * 10 * t)
    i = 0.1 * np.cos(2 * np.pi * 10 * t)
    with open(path, "w") as fh:
        fh.write("t [s],position [m],current [A]," + ",".join(f"c{k}" for k in range(extra)))
        fh.write("\n")
        for a, b, c in zip(t, x, i, strict=True):
            fh.write(f"{float(a)!r},{float(b)!r},{float(c)!r},{filler}\n")
    small = tmp_path / "narrow.csv"
    niasa.io.save_log(small, t[:100], x[:100], i[:100])
    code = f"""
import resource
import numpy as np, pandas, tqdm.auto, niasa, niasa.io
niasa.io.load_log({str(small)!r}, progress=False)  # every lazy import done before the cap
with open("/proc/self/status") as fh:
    vm = next(int(l.split()[1]) * 1024 for l in fh if l.startswith("VmSize"))
limit = vm + 150 * 2**20
resource.setrlimit(resource.RLIMIT_AS, (limit, limit))
log = niasa.io.load_log({str(path)!r}, progress=False)
print("rows", log.t.size, float(np.max(np.abs(log.position))))
"""
    out = _python(code)
    assert f"rows {rows}" in out.stdout, out.stderr[-2000:]
    log = niasa.io.load_log(path, progress=False)
    np.testing.assert_array_equal(log.t, t)  # round-trip decimal conversion: bit for bit
    np.testing.assert_array_equal(log.position, x)
    np.testing.assert_array_equal(log.current, i)


def test_load_log_fast_path_still_names_the_bad_row(tmp_path):
    """Fails if the pandas path swallows a bad cell or a ragged row (it falls back to the row
    by row reader for the message)."""
    path = tmp_path / "log.csv"
    lines = ["t,position,current,other"] + [f"{k / 8000!r},0.0,0.0,1" for k in range(50)]
    bad = list(lines)
    bad[7] = "0.00075,abc,0.0,1"
    path.write_text("\n".join(bad) + "\n")
    with pytest.raises(niasa.io.LogError, match=r"row 7, column 'position': 'abc'"):
        niasa.io.load_log(path)
    ragged = list(lines)
    ragged[9] = "0.001,0.0"
    path.write_text("\n".join(ragged) + "\n")
    with pytest.raises(niasa.io.LogError, match="row 9: 2 fields"):
        niasa.io.load_log(path)


def test_huge_worker_count_starts_at_most_one_thread_per_task():
    """Fails if ``workers=10**6`` starts a thread per worker (``can't start new thread``, and
    threads left running)."""
    from niasa._parallel import run_parallel

    seen = []

    def task(k):
        seen.append(threading.active_count())
        time.sleep(0.01)
        return k

    before = threading.active_count()
    assert run_parallel(task, list(range(3)), workers=10**6) == [0, 1, 2]
    assert max(seen) <= before + 3
    assert threading.active_count() == before


def test_thread_start_failure_is_a_memory_error(monkeypatch):
    import concurrent.futures as cf

    from niasa._parallel import run_parallel

    def refuse(self, fn, /, *args, **kwargs):
        raise RuntimeError("can't start new thread")

    monkeypatch.setattr(cf.ThreadPoolExecutor, "submit", refuse)
    with pytest.raises(MemoryError, match="fewer workers"):
        run_parallel(abs, [1, 2, 3], workers=3)


# -- the minor items --------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("ctrl", "name"),
    [
        (niasa.control.DisturbanceObserver(PID, STAGE.mass, 4000.0), "bandwidth_hz"),
        (niasa.control.Dither(PID, 0.06, 5000.0), "frequency_hz"),
    ],
)
def test_frequencies_above_nyquist_are_refused(ctrl, name):
    """Fails if a disturbance observer or dither at or above fs/2 = 4 kHz runs silently."""
    with pytest.raises(niasa.ParameterError, match="Nyquist") as e:
        niasa.simulate(STAGE, ctrl, MOVE, 0.2)
    assert e.value.parameter == name
    ok = ctrl.replace(**{name: 3999.0})
    assert np.isfinite(niasa.simulate(STAGE, ok, MOVE, 0.2).error).all()


def test_current_above_the_amplifier_limit_warns_of_a_unit_slip():
    """Fails if a log in mA read as A (fc = 623 N, ``success=True``) raises no warning."""
    run = niasa.identify.identification_run(STAGE, PID, 16.0, amplitude=1e-6, seed=1)
    tr = run.trace
    with pytest.warns(niasa.UnitWarning, match="current_limit"):
        niasa.identify.friction_from_motion(tr.t, tr.position, 1000 * tr.current, STAGE)


def test_shootout_checkpoint_that_is_a_directory_is_a_checkpoint_error(tmp_path):
    """Fails if ``checkpoint='.'`` raises a raw ``ValueError`` (an empty path name)."""
    for where in (".", tmp_path):
        with pytest.raises(niasa.CheckpointError, match="directory"):
            niasa.shootout(
                STAGE, {"PID": PID}, MOVE, {"Dahl": STAGE.friction}, ONE, checkpoint=where
            )


def test_cli_table_write_round_trips(tmp_path, small_result):
    """The CLI's atomic table write still gives the table pandas reads back."""
    import niasa.cli as cli

    path = tmp_path / "s.csv"
    cli._table(small_result.steps, str(path), "steps")
    back = pd.read_csv(path, index_col=0)
    assert len(back) == len(small_result.steps)
