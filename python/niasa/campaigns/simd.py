"""The instruction-set path of a campaign's lock-step lanes: force one, read the one in use.

A campaign batch runs its chains side by side in lock-step; on the ``"avx2"`` path two to
eight lanes of a shape-1 Dahl plant (the default stage's friction) under a plain PID or
PID + NIASA in f64 run whole samples four to a 256-bit register (noise, quantiser, controller,
delay line, amplifier, plant), and other lanes' noise draws and plant substeps (of a shape-1
Dahl, LuGre or Maxwell-slip plant) run so; on
``"portable"`` lane by lane, in groups of four. Both paths give the same bits (the tests
compare them), so the choice changes only the speed. The default is the widest path the
CPU runs, or the one the environment variable ``NIASA_SIMD`` names (read once per process: the
way to set the path of Dask workers, which are other processes).

>>> import niasa
>>> niasa.simd() in niasa.simd_paths()
True
>>> niasa.set_simd("portable")
>>> niasa.simd()
'portable'
>>> niasa.set_simd(None)  # back to the default
"""

from __future__ import annotations

from niasa import _core


def set_simd(path: str | None) -> None:
    """Force every later campaign batch of this process onto ``path`` (``"portable"`` or
    ``"avx2"``), or back to the default with ``None``.

    Raises :class:`~niasa.ParameterError` naming ``simd`` for an unknown path or one this CPU
    cannot run (see :func:`simd_paths`). Process-wide (every thread); results do not depend on
    it.
    """
    _core.set_simd(path)


def simd() -> str:
    """The name of the path the next campaign batch runs.

    Raises :class:`~niasa.ParameterError` naming ``NIASA_SIMD`` when that variable names no
    path or one this CPU cannot run.
    """
    return _core.selected_simd()


def simd_paths() -> tuple[str, ...]:
    """The paths this CPU runs, narrowest first (``"portable"`` always)."""
    return tuple(_core.simd_paths())
