"""Golden digests: SHA-256 of fixed traces and campaign tables, bit for bit (``golden_cases``).

A change that alters any of these results must be deliberate: rerun
``python scripts/update_golden.py`` to rewrite ``tests/golden.json`` in the commit that changes
the physics, and say in that commit why and by how much. The test itself never writes the file:
it refuses to run with ``NIASA_UPDATE_GOLDEN`` set (the old update switch, which made it pass for
any result).
"""

from __future__ import annotations

import os

import niasa
import pytest
from golden_cases import CASES, stored


@pytest.mark.parametrize("name", list(CASES))
def test_golden_digest(name: str) -> None:
    """Fails if the case's digest differs from the recorded one, or none is recorded."""
    if os.environ.get("NIASA_UPDATE_GOLDEN"):
        pytest.fail("NIASA_UPDATE_GOLDEN is set: update the digests with scripts/update_golden.py")
    assert stored().get(name) == CASES[name](), f"{name}: results changed (see module docstring)"


def test_every_recorded_digest_has_its_case() -> None:
    """Fails if golden.json holds a digest no case computes (a renamed or deleted case)."""
    assert set(stored()) == set(CASES)


CAMPAIGNS = [name for name in CASES if name.startswith("campaign")]


@pytest.mark.parametrize("path", ["portable", "avx2"])
@pytest.mark.parametrize("name", CAMPAIGNS)
def test_golden_campaigns_on_every_simd_path(name: str, path: str) -> None:
    """Fails if a campaign on a forced instruction-set path of the lanes (``niasa.set_simd``)
    differs in any bit from the recorded digest (e.g. a vector kernel whose operations are not
    the scalar kernel's in the same order); skipped for a path this CPU cannot run."""
    if path not in niasa.simd_paths():
        pytest.skip(f"this CPU cannot run the {path} path")
    niasa.set_simd(path)
    try:
        assert niasa.simd() == path
        assert stored().get(name) == CASES[name](), f"{name} on {path}: results changed"
    finally:
        niasa.set_simd(None)


def test_an_unknown_simd_path_is_refused() -> None:
    """Fails if ``set_simd`` accepts a path that does not exist instead of a ParameterError
    naming ``simd``."""
    with pytest.raises(niasa.ParameterError, match="simd") as e:
        niasa.set_simd("sse9")
    assert e.value.parameter == "simd"
