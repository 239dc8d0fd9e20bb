"""The extension's surface: stub in sync, every error class mapped, no panic reaching Python."""

from __future__ import annotations

import ast
import pathlib

import niasa
import numpy as np
import pytest
from niasa import _core

STUB = pathlib.Path(niasa.__file__).with_name("_core.pyi")


def test_stub_lists_exactly_the_extension_functions() -> None:
    tree = ast.parse(STUB.read_text())
    stubbed = {n.name for n in tree.body if isinstance(n, ast.FunctionDef)}
    public = {n for n in dir(_core) if not n.startswith("_") and callable(getattr(_core, n))}
    assert stubbed == public
    assert pathlib.Path(niasa.__file__).with_name("py.typed").exists()


def test_error_classes_inherit_builtins() -> None:
    assert issubclass(niasa.ParameterError, ValueError)
    assert issubclass(niasa.DivergenceError, ArithmeticError)
    assert issubclass(niasa.InternalError, RuntimeError)
    for cls in (niasa.ParameterError, niasa.DivergenceError, niasa.InternalError):
        assert issubclass(cls, niasa.NiasaError)


def test_parameter_error_carries_the_parameter_name() -> None:
    with pytest.raises(niasa.ParameterError) as info:
        niasa.Stage.als130h(mass=0.0)
    assert info.value.parameter == "mass"


def test_settling_time_rejects_bad_tolerance() -> None:
    tr = niasa.simulate(niasa.Stage.als130h(), niasa.Pid(1e5, 0, 100), np.zeros(10), 0.01)
    with pytest.raises(niasa.ParameterError, match=r"tol.*m"):
        tr.settling_time(0.0)
    assert tr.settling_time([1e-3, 2e-3]).shape == (2,)
