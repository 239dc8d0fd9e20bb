"""Each parameter of a parameter object declared once, as a dataclass field with metadata.

``kp: float = param("N/m")`` declares a field's SI unit, its plausible range (a ``quantity``
of :data:`niasa._plausible.RANGES`, for the :class:`~niasa.UnitWarning`) and how a value is
converted and checked (``convert``: :func:`niasa._args.real` by default). Everything else is
derived from that one declaration by :class:`niasa._model.Model`: the conversion and checks on
construction, the unit warnings, the repr and ``_repr_html_``, the unit comments of a saved
TOML file and the parameter tables of the docs (:func:`table`; the description of each row is
the class docstring's ``Parameters`` entry, written once there).

>>> from niasa import Dahl
>>> units(Dahl)
{'sigma': 'N/m', 'fc': 'N', 'shape': ''}
"""

from __future__ import annotations

import dataclasses
import re
from collections.abc import Callable, Sequence
from typing import Any

from niasa._args import floats, real
from niasa.errors import ParameterError

__all__ = [
    "Spec",
    "as_is",
    "converted",
    "instance_of",
    "one_of",
    "param",
    "quantities",
    "real_tuple",
    "specs",
    "table",
    "units",
]

Convert = Callable[[str, Any, str], Any]
"""``convert(name, value, unit)``: the stored value, or :class:`ParameterError` naming ``name``."""


@dataclasses.dataclass(frozen=True)
class Spec:
    """What a field declares: ``unit`` (SI, ``""`` for a ratio or a choice), ``quantity`` (a
    key of :data:`niasa._plausible.RANGES`, or ``None``: no unit warning), ``convert`` and
    ``optional`` (``None`` is accepted and kept; always so for a field whose default is
    ``None``)."""

    unit: str = ""
    quantity: str | None = None
    convert: Convert = real
    optional: bool = False


def param(
    unit: str = "",
    *,
    default: Any = dataclasses.MISSING,
    quantity: str | None = None,
    convert: Convert = real,
    optional: bool = False,
) -> Any:
    """A dataclass field declaring its :class:`Spec` (``default`` as ``dataclasses.field``)."""
    spec = Spec(unit, quantity, convert, optional or default is None)
    return dataclasses.field(default=default, metadata={"niasa": spec})


def as_is(name: str, value: Any, unit: str) -> Any:
    """No conversion (niasa-core checks the value)."""
    return value


def real_tuple(name: str, value: Any, unit: str) -> tuple[float, ...]:
    """A sequence of real numbers as a tuple of floats."""
    return tuple(float(v) for v in floats(name, value, unit))


def instance_of(types: type | tuple[type, ...], what: str | None = None) -> Convert:
    """A converter accepting only instances of ``types`` (a nested model); the error says it
    must be ``what`` (default ``a niasa.<Name>``)."""

    def convert(name: str, value: Any, unit: str) -> Any:
        if not isinstance(value, types):
            shown = what or f"a niasa.{types.__name__}"  # type: ignore[union-attr]
            raise ParameterError(f"invalid {name} = {value!r}: must be {shown}", name)
        return value

    return convert


def one_of(options: Sequence[str]) -> Convert:
    """A converter accepting only one of the strings ``options``."""

    def convert(name: str, value: Any, unit: str) -> Any:
        if not (isinstance(value, str) and value in options):
            raise ParameterError(
                f"invalid {name} = {value!r}: one of {', '.join(map(repr, options))}", name
            )
        return value

    return convert


_SPECS: dict[type, tuple[tuple[str, Spec], ...]] = {}
""":func:`specs` by class, read once."""


def specs(cls: type) -> tuple[tuple[str, Spec], ...]:
    """Every declared field of dataclass ``cls`` with its :class:`Spec`, in field order (a field
    without one is taken as it is)."""
    if cls not in _SPECS:
        _SPECS[cls] = tuple(
            (f.name, f.metadata.get("niasa", Spec(convert=as_is))) for f in dataclasses.fields(cls)
        )
    return _SPECS[cls]


def units(cls: type) -> dict[str, str]:
    """The SI unit of each field of ``cls`` (``""`` where it has none)."""
    return {name: spec.unit for name, spec in specs(cls)}


def quantities(cls: type) -> dict[str, str]:
    """The plausible-range quantity of each field of ``cls`` that has one."""
    return {name: spec.quantity for name, spec in specs(cls) if spec.quantity is not None}


def converted(obj: Any) -> None:
    """Converts and checks every field of frozen dataclass ``obj`` by its declaration, in
    field order (the first bad one raises)."""
    for name, spec in specs(type(obj)):
        if spec.convert is as_is:
            continue
        value = getattr(obj, name)
        if value is None and spec.optional:
            continue
        new = spec.convert(name, value, spec.unit)
        if new is not value:
            object.__setattr__(obj, name, new)


def _described(cls: type) -> dict[str, str]:
    """The text of each ``Parameters`` entry of ``cls``'s docstring, by name."""
    doc = cls.__doc__ or ""
    head = re.search(r"\n\s*Parameters\n\s*-+\n", doc)
    if head is None:
        return {}
    out: dict[str, list[str]] = {}
    lines: list[str] = []
    for line in doc[head.end() :].splitlines():
        entry = re.match(r"\s{4}(\w+) : ", line)
        if entry:
            lines = out.setdefault(entry.group(1), [])
        elif re.match(r"\s{8}\S", line):
            lines.append(line.strip())
        elif line.strip():  # the next section
            break
    return {name: " ".join(text) for name, text in out.items()}


def table(cls: type) -> str:
    """A Markdown table of ``cls``'s parameters: name, SI unit, default, plausible range (of
    the unit warning) and description (from the class docstring)."""
    from niasa._plausible import RANGES

    described = _described(cls)
    defaults = {f.name: f.default for f in dataclasses.fields(cls)}
    rows = ["| parameter | unit | default | plausible range | description |", "|---" * 5 + "|"]
    for name, spec in specs(cls):
        d = defaults[name]
        default = "required" if d is dataclasses.MISSING else f"`{d!r}`"
        lo_hi = ""
        if spec.quantity is not None:
            lo, hi, _ = RANGES[spec.quantity]
            lo_hi = f"{lo:g} … {hi:g}"
        unit = spec.unit or "-"
        rows.append(f"| `{name}` | {unit} | {default} | {lo_hi} | {described.get(name, '')} |")
    return "\n".join(rows)
