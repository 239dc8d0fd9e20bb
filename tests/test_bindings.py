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


class _Dict:
    """A duck-typed parameter object: only its ``to_dict()``, as a user's own class has it."""

    def __init__(self, d: dict) -> None:
        self.d = d

    def to_dict(self) -> dict:
        return self.d


def test_a_bridge_error_names_the_field_not_only_the_object() -> None:
    """Fails if the bridge (to_dict → core struct) reports a bad field as the whole object:
    the ParameterError's ``parameter`` is the field's path (``controller.pid.kp``), and an
    unknown ``kind`` or a missing field names what is wrong."""
    stage = niasa.Stage.als130h()
    pid = niasa.tunings.factory(stage).to_dict()
    bad = niasa.tunings.niasa_for(niasa.tunings.factory(stage)).to_dict()
    bad["pid"] = {**pid, "kp": "fast"}
    with pytest.raises(niasa.ParameterError, match=r"kp.*real number") as info:
        _core.validate_controller(_Dict(bad))
    assert info.value.parameter == "controller.pid.kp"
    with pytest.raises(niasa.ParameterError, match="Pidd") as info:
        _core.validate_controller(_Dict({**pid, "kind": "Pidd"}))
    assert info.value.parameter == "controller"
    friction = {k: v for k, v in stage.friction.to_dict().items() if k != "fc"}
    with pytest.raises(niasa.ParameterError, match="fc") as info:
        _core.validate_friction(_Dict(friction))
    assert info.value.parameter.startswith("friction")
