"""`niasa reproduce`: every experiment of the paper on the embedded default stage, one report.

:func:`reproduce` runs the experiments in order and writes ``report.html`` (self-contained),
``report.md``, the figures as PNG and ``results.json`` into the output directory. The paper's
numbers come only from :data:`niasa.reproduce.paper.PAPER` and appear only in the "paper"
column; every other number is measured by the run that wrote the report.
"""

from __future__ import annotations

import contextlib
import datetime
import hashlib
import json
import os
import platform
import shutil
import signal
import subprocess
import sys
import tempfile
import threading
import time
import warnings
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

from niasa._core import __version__
from niasa._display import exact_repr
from niasa._files import atomic_write, resolve
from niasa.errors import ModelWarning, ParameterError
from niasa.reproduce import (
    exp_drift,
    exp_hysteresis,
    exp_identify,
    exp_linear,
    exp_loops,
    exp_movers,
    exp_noise,
    exp_plants,
    exp_robustness,
    exp_sensitivity,
    exp_settling,
    exp_shootout,
    exp_tau,
)
from niasa.reproduce.context import Context, Counts
from niasa.reproduce.paper import PAPER
from niasa.reproduce.report import Report, Section

__all__ = ["EXPERIMENTS", "MANIFEST", "PAPER", "Context", "Counts", "check_out", "reproduce"]

EXPERIMENTS: list[tuple[str, str, Callable[[Context], Section]]] = [
    ("hysteresis", "Dahl hysteresis (Fig. 4)", exp_hysteresis.run),
    ("linear-vs-friction", "the linear loop against the friction stage (Fig. 3)", exp_linear.run),
    ("loop-family", "loop transmissions over drive (Figs. 2, 5, 14)", exp_loops.run_family),
    ("identification", "friction identification (Table 1, Figs. 6-9)", exp_identify.run),
    ("experiment-1", "experiment 1, factory PID (Figs. 10-13)", exp_settling.experiment_1),
    (
        "experiment-2",
        "experiment 2, high-performance PID + AFF (Fig. 15)",
        exp_movers.experiment_2,
    ),
    ("in-position-noise", "in-position noise (Table 3)", exp_noise.run),
    ("small-steps", "5 um and 50 nm steps (Figs. 16-20)", exp_settling.experiment_small),
    ("loops-niasa", "loop transmissions with NIASA (Figs. 21-25)", exp_loops.run_niasa),
    ("time-constant", "the effective time constant (section 8)", exp_tau.run),
    ("sensitivities", "sensitivities the paper leaves open", exp_sensitivity.run),
    ("plants", "when the plant is not Dahl: LuGre and Maxwell-slip", exp_plants.run),
    ("shootout", "NIASA against the other friction compensators", exp_shootout.run),
    ("drift", "does the friction model hold its force? (drift after the move)", exp_drift.run),
    ("robustness", "robustness maps and the fair, tuned shoot-out", exp_robustness.run),
]
"""The report's experiments as ``(slug, title, function)``, in the order they run and are
numbered (the first is section 1); the slugs are
what ``niasa reproduce --only`` takes (``niasa reproduce --list`` prints them with titles)."""

FIGURE_FORMATS = ("png", "svg", "pdf")
"""Figure file formats of :func:`reproduce`."""

_INTRO = [
    "This report reruns the experimental evaluation of Bucci, Vipperman, Cole and Ludwick, "
    "*Evaluation of a servo settling algorithm*, on niasa's embedded default stage (a model of "
    "the paper's Aerotech ALS-130H: 1.8 kg, 8 kHz, 61 pm encoder, Dahl friction with the "
    "paper's Table 2 parameters, noise, quantisation, one sample of computational delay).",
    "Every number in the 'this simulation' columns was measured by the run that wrote this "
    "report; the 'paper' column comes from the package's one reference table "
    "(`niasa.reproduce.paper.PAPER`). The model settings that the paper does not give (sensor "
    "and force noise, force constant, bias, delay) were calibrated once, from the paper's own "
    "statements, and are used by every experiment; nothing is tuned per experiment.",
]


def _git(*args: str) -> str | None:
    """Standard output of ``git *args`` run in niasa's source directory, or None when git is
    missing, fails or it is not a checkout."""
    try:
        out = subprocess.run(
            ["git", *args],
            cwd=Path(__file__).resolve().parent,
            capture_output=True,
            text=True,
            timeout=5,
            check=False,
        )
    except (OSError, subprocess.SubprocessError):
        return None
    return out.stdout.strip() if out.returncode == 0 else None


def _git_revision() -> str | None:
    """The git revision of the source tree niasa was imported from, when it is a checkout."""
    revision = _git("rev-parse", "--short=12", "HEAD")
    if revision is None:
        return None
    dirty = _git("status", "--porcelain", "--untracked-files=no")
    return revision + (" (with local changes)" if dirty else "")


MANIFEST = "manifest.json"
"""The last file a report writes into its directory: the name and SHA-256 digest of every other
file it wrote. A later run replaces a directory only when everything in it is listed there,
unchanged."""

_MANIFEST_FORMAT = "niasa-report-manifest/1"


def _sha256(path: Path) -> str:
    h = hashlib.sha256()
    with open(path, "rb") as fh:
        for block in iter(lambda: fh.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


def _write_manifest(directory: Path) -> None:
    """Lists every file of the finished report in ``directory`` (written last)."""
    files = {p.name: _sha256(p) for p in sorted(directory.iterdir()) if p.name != MANIFEST}
    with atomic_write(directory / MANIFEST) as fh:
        json.dump({"format": _MANIFEST_FORMAT, "files": files}, fh, indent=1)


def _foreign(directory: Path) -> str | None:
    """Why ``directory`` may not be replaced by a new report (naming one entry a niasa report
    did not write, or changed since), or None when it may: it is empty, or every entry is a
    file its manifest lists with the same content."""
    entries = sorted(os.listdir(directory))
    if not entries:
        return None
    try:
        with open(directory / MANIFEST, encoding="utf-8") as fh:
            manifest = json.load(fh)
        listed = manifest["files"] if manifest.get("format") == _MANIFEST_FORMAT else None
        if not isinstance(listed, dict):
            listed = None
    except (OSError, ValueError, AttributeError, KeyError, TypeError):
        listed = None
    if listed is None:
        name = next((e for e in entries if e != MANIFEST), entries[0])
        return f"it holds {name!r} and has no niasa report manifest ({MANIFEST})"
    for name in entries:
        if name == MANIFEST:
            continue
        entry = directory / name
        if name not in listed or not entry.is_file() or entry.is_symlink():
            return f"it holds {name!r}, which no niasa report wrote there"
        if _sha256(entry) != listed[name]:
            return f"it holds {name!r}, changed since the niasa report wrote it"
    return None


def check_out(out: str | Path) -> Path:
    """``out`` as the directory a report can be written to (a symbolic link followed), or
    :class:`ParameterError` saying why not: it is a file, it holds anything a niasa report did
    not write there (a report replaces the whole directory, so that would be lost), or its
    nearest existing parent does not take new directories."""
    path = resolve(out)
    if path.exists() and not path.is_dir():
        raise ParameterError(f"invalid out = {str(out)!r}: it is a file, not a directory", "out")
    if path.is_dir():
        why = _foreign(path)
        if why is not None:
            raise ParameterError(
                f"invalid out = {str(out)!r}: {why}; choose an empty directory or one a niasa "
                "report wrote (replacing it would lose that file)",
                "out",
            )
    parent = path
    while not parent.exists():
        parent = parent.parent
    try:
        if not parent.is_dir():
            raise NotADirectoryError(f"{parent} is not a directory")
        tempfile.TemporaryDirectory(dir=parent).cleanup()  # can a directory be made there?
    except OSError as e:
        raise ParameterError(
            f"invalid out = {str(out)!r}: cannot write in {parent} ({e.strerror or e})", "out"
        ) from None
    return path


def _staging(out: Path) -> Path:
    """A fresh temporary directory path beside ``out`` for the report being written (made by
    :func:`_run`)."""
    out.parent.mkdir(parents=True, exist_ok=True)
    staging = out.with_name(f".{out.name}.tmp-{os.getpid()}")
    shutil.rmtree(staging, ignore_errors=True)
    return staging


def _move_into_place(staging: Path, out: Path) -> None:
    """Replaces ``out`` by the complete report in ``staging`` (two renames), after checking
    again that ``out`` holds nothing but an old report (a file may have been put there while
    the report ran: it is refused then, and the new report is left in ``staging``)."""
    if out.is_dir():
        why = _foreign(out)
        if why is not None:
            raise ParameterError(
                f"invalid out = {str(out)!r}: {why} (put there while the report ran); the "
                f"new report is left in {str(staging)!r}",
                "out",
            )
    old = out.with_name(f".{out.name}.old-{os.getpid()}")
    if out.exists():
        out.rename(old)
    staging.rename(out)
    shutil.rmtree(old, ignore_errors=True)


@contextlib.contextmanager
def _terminate_as_exit() -> Iterator[None]:
    """SIGTERM raises :class:`SystemExit` in the main thread while the block runs (so that the
    staging directory is removed as on Ctrl-C); elsewhere, or with a handler already set by
    the program, nothing changes."""
    main = threading.current_thread() is threading.main_thread()
    if not main or signal.getsignal(signal.SIGTERM) is not signal.SIG_DFL:
        yield
        return

    def handler(signum: int, frame: Any) -> None:
        raise SystemExit(128 + signum)

    signal.signal(signal.SIGTERM, handler)
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, signal.SIG_DFL)


def reproduce(
    out: str | Path = "niasa-report",
    *,
    quick: bool = False,
    seed: int = 0,
    jobs: int | None = None,
    progress: bool | None = None,
    only: list[str] | None = None,
    figure_format: str = "png",
    dpi: int = 100,
) -> Report:
    """Run the paper's experiments and write the report into ``out``.

    Parameters
    ----------
    out : path, default "niasa-report"
        Output directory (created; a symbolic link is followed). The report is written into a
        temporary directory beside it and moved into place when complete: an interrupted run
        (Ctrl-C, SIGTERM) leaves the old report (or none), never a mix of old and new files.
        The report lists its files in ``manifest.json``; a directory holding anything else, or
        a report file changed since, is refused: nothing of yours is replaced.
    quick : bool, default False
        Reduced counts (minutes instead of the paper's full counts).
    seed : int, default 0
        Seed of every random draw.
    jobs : int, optional
        Worker threads (default: all cores).
    progress : bool, optional
        Progress bars; default only on an interactive terminal.
    only : list of str, optional
        Slugs (from :data:`EXPERIMENTS`) to run; default all.
    figure_format : {"png", "svg", "pdf"}, default "png"
        File format of the figures. The HTML report embeds PNG or SVG; with PDF a PNG copy of
        each figure is written for the HTML.
    dpi : int, default 100
        Resolution of raster figures [dots per inch].
    """
    import importlib.util

    if importlib.util.find_spec("matplotlib") is None:
        raise ImportError(
            "niasa reproduce draws figures with matplotlib: pip install 'niasa[plot]'"
        )
    slugs = [n for n, _, _ in EXPERIMENTS]
    for name in only or []:
        if name not in slugs:
            raise ParameterError(f"unknown section {name!r}: one of {', '.join(slugs)}", "only")
    if figure_format not in FIGURE_FORMATS:
        raise ParameterError(
            f"invalid figure_format = {figure_format!r}: one of {', '.join(FIGURE_FORMATS)}",
            "figure_format",
        )
    if not (isinstance(dpi, int) and 10 <= dpi <= 1200):
        raise ParameterError(f"invalid dpi = {dpi!r}: an integer in [10, 1200]", "dpi")
    final = check_out(out)
    ctx = Context(
        _staging(final),
        seed=seed,
        jobs=jobs,
        quick=quick,
        progress=progress,
        figure_format=figure_format,
        dpi=dpi,
    )
    with _terminate_as_exit():
        return _run(final, ctx, only)


def _run(final: Path, ctx: Context, only: list[str] | None) -> Report:
    """:func:`reproduce` after its checks: the experiments into the staging directory
    ``ctx.out``, then into place (the staging directory is removed on any error before the
    report is complete; once complete, a failed move leaves it, and the error says where)."""
    staging = ctx.out
    keep = False
    try:
        staging.mkdir()  # from the start, so that an interruption always has one to remove
        with warnings.catch_warnings():
            # The report runs the paper's NIASA (fc_hat 0.6 N) on drawn and swept stages on
            # purpose, weaker ones included: that is what it measures, not a slip.
            warnings.simplefilter("ignore", ModelWarning)
            report = _experiments(ctx, only)
        _write_manifest(staging)
        keep = True
        _move_into_place(staging, final)
        return report
    finally:
        if not keep:
            shutil.rmtree(staging, ignore_errors=True)


def _experiments(ctx: Context, only: list[str] | None) -> Report:
    """Runs the experiments with their output in ``ctx.out``; returns the written report."""
    quick, seed = ctx.quick, ctx.seed
    figure_format, dpi = ctx.figure_format, ctx.dpi
    settings = {
        "mode": "quick (reduced counts)" if quick else "full (the paper's counts)",
        "date": datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%d %H:%M UTC"),
        "git_revision": _git_revision(),
        "niasa_version": __version__,
        "python": platform.python_version(),
        "quick": quick,
        "seed": seed,
        "jobs": ctx.workers,
        "figures": f"{figure_format}, {dpi} dpi",
        "counts": ctx.counts.__dict__,
        "stage": exact_repr(ctx.stage),
        "factory_pid": exact_repr(ctx.factory),
        "high_performance_pid": exact_repr(ctx.high_performance),
    }
    intro = list(_INTRO)
    if quick:
        intro.insert(
            0,
            "**This is a quick run** (`--quick`): the identification studies, small steps, "
            "sweeps and sensitivity campaigns use reduced counts (the settings block above); "
            "`niasa reproduce` without `--quick` runs the paper's counts.",
        )
    report = Report("niasa — reproduction of the paper's evaluation", intro, settings)
    t_all = time.perf_counter()
    for number, (name, _, fn) in enumerate(EXPERIMENTS, 1):
        if only is not None and name not in only:
            continue
        t0 = time.perf_counter()
        print(f"niasa reproduce: {name} …", file=sys.stderr, flush=True)
        section = fn(ctx)
        section.number = number
        section.seconds = time.perf_counter() - t0
        report.sections.append(section)
        print(
            f"niasa reproduce: {name} done in {section.seconds:.1f} s", file=sys.stderr, flush=True
        )
    report.settings["seconds"] = time.perf_counter() - t_all
    report.write(ctx.out)
    return report
