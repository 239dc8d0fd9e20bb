"""Each parameter object is declared once (``niasa._params``): its fields' units, plausible
ranges and conversions, from which the checks, repr, TOML comments and docs tables derive."""

from __future__ import annotations

import dataclasses
import re

import niasa
import pytest
from niasa import _params
from niasa._model import kinds
from niasa.control import CONTROLLERS
from niasa.errors import ParameterError
from niasa.friction import MODELS

CLASSES = sorted(kinds().values(), key=lambda c: c.__name__)


@pytest.mark.parametrize("cls", CLASSES, ids=lambda c: c.__name__)
def test_every_field_is_declared(cls: type) -> None:
    """Fails if a parameter class has a field without a declaration (its unit, range and
    conversion would then be written somewhere else, or nowhere)."""
    bare = [f.name for f in dataclasses.fields(cls) if "niasa" not in f.metadata]
    assert not bare, f"{cls.__name__}: fields without param(): {bare}"


@pytest.mark.parametrize("cls", CLASSES, ids=lambda c: c.__name__)
def test_docstring_units_agree_with_the_declaration(cls: type) -> None:
    """Fails if a class docstring gives a field another unit than its declaration (the
    docstring is the description the docs table shows)."""
    described = _params._described(cls)
    for name, unit in _params.units(cls).items():
        assert name in described, f"{cls.__name__}.{name} is not in the docstring"
        if unit:
            assert re.search(rf"\[[^\]]*{re.escape(unit)}[^\]]*\]", described[name]), (
                f"{cls.__name__}.{name}: declared [{unit}], docstring: {described[name]!r}"
            )


@pytest.mark.parametrize("cls", CLASSES, ids=lambda c: c.__name__)
def test_the_docs_table_has_every_parameter(cls: type) -> None:
    """Fails if the generated table loses a field or its unit."""
    table = cls.parameter_table()
    for name, unit in _params.units(cls).items():
        row = next(line for line in table.splitlines() if line.startswith(f"| `{name}` |"))
        assert f"| {unit or '-'} |" in row


def test_the_registries_are_exported_and_loadable() -> None:
    """Fails if a member of MODELS or CONTROLLERS is missing from ``niasa``'s namespace or
    ``__all__``, or cannot be read back by kind."""
    for cls in (*MODELS, *CONTROLLERS):
        assert getattr(niasa, cls.__name__) is cls
        assert cls.__name__ in niasa.__all__
        assert kinds()[cls.kind] is cls


def test_conversion_names_the_parameter_and_its_declared_unit() -> None:
    """Fails if the generic conversion stops naming the field and its unit, or accepts a
    string for a number."""
    with pytest.raises(ParameterError, match=r"sigma1 = '1': must be a real number \[N·s/m\]"):
        niasa.LuGre(1e6, "1", 0.0, 0.5, 0.6, 1e-3)
    pid = niasa.Pid(1e5, 1e7, 100.0)
    with pytest.raises(ParameterError, match=r"invalid pid = 3: must be a niasa.Pid"):
        niasa.ResetPid(3, 1e-8)  # type: ignore[arg-type]
    with pytest.raises(ParameterError, match="invalid mode = 'x': one of"):
        niasa.ResetPid(pid, 1e-8, "x")  # type: ignore[arg-type]
    with pytest.raises(ParameterError, match="must be a friction model"):
        niasa.FrictionFeedforward(pid, pid)  # type: ignore[arg-type]


def test_unit_warning_comes_from_the_declared_range() -> None:
    """Fails if a declared quantity no longer warns (N/µm typed as N/m)."""
    with pytest.warns(niasa.UnitWarning, match="Dahl.sigma"):
        niasa.Dahl(8.66, 0.64)


def test_saved_toml_comments_come_from_the_declaration(tmp_path) -> None:
    """Fails if a saved file's unit comments disagree with the declared units."""
    stage = niasa.Stage.als130h()
    text = stage.save(tmp_path / "s.toml").read_text()
    assert "mass = 1.8  # [kg]" in text
    assert "viscous = 0.0  # [N·s/m]" in text
    assert re.search(r"\nsigma = \S+  # \[N/m\]", text)
    assert niasa.Stage.load(tmp_path / "s.toml") == stage


def test_replace_is_shared_and_validates() -> None:
    """Fails if ``replace`` (declared once on Model) stops validating or returns another
    class."""
    n = niasa.Niasa(niasa.Pid(1e5, 1e7, 100.0), 0.01, 4e6, 0.6)
    assert type(n.replace(tau_d=0.02)) is niasa.Niasa and n.replace(tau_d=0.02).tau_d == 0.02
    with pytest.raises(ParameterError, match="tau_d"):
        n.replace(tau_d="x")
