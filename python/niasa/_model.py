"""What every parameter object (stage, friction model, controller) shares: a short repr and an
HTML view (built by :mod:`niasa._display`), plausibility warnings (:mod:`niasa._plausible`),
and exact export to a dict and a TOML file.

The dict of an object is its fields plus a ``kind`` key naming its class (``"Stage"``,
``"Dahl"``, ``"Niasa"``, …); nested objects (a stage's friction, a compensator's base PID and
model) are nested dicts with their own ``kind``; ``None`` fields are left out, and a field
that may be ``None`` reads as ``None`` when absent (TOML has no null). Floats are written
with ``repr``, which reads back to the same double, so ``from_dict(to_dict())`` and
``load(save())`` are exact.

A file written by :meth:`Model.save` knows it is whole: its first line names the niasa version
and the kind, its last line is the end marker ``# end of niasa <kind>``; a file that has the
first line but not the last was cut short and is refused, never read as another object (a
stage cut before ``[friction]`` is not a friction-free stage). Hand-written files (no first
line) load as they are. Every error of a file, decoding, TOML syntax, a key of the wrong type
or shape, names the file and the key.
"""

from __future__ import annotations

import dataclasses
import json
import math
import os
import re
from pathlib import Path
from typing import Any, ClassVar, TypeVar

import tomllib

from niasa import _params, _plausible
from niasa._display import params_html, params_repr
from niasa._files import atomic_write
from niasa.errors import ParameterError

__all__ = ["Model", "from_dict", "kinds", "load", "read", "to_toml"]

M = TypeVar("M", bound="Model")

_KINDS: dict[str, type] = {}


class Model:
    """Mixin of the parameter dataclasses, whose fields are declared with
    :func:`niasa._params.param`: conversion and checks on construction (then :meth:`_check`,
    then the unit warnings), repr, ``_repr_html_``, ``replace``, ``to_dict``/``from_dict``,
    ``save``/``load`` (TOML with unit comments)."""

    kind: ClassVar[str]

    def __init_subclass__(cls, **kwargs: Any) -> None:
        super().__init_subclass__(**kwargs)
        if "kind" in cls.__dict__:  # a family's base class declares no kind
            _KINDS[cls.kind] = cls

    def __post_init__(self) -> None:
        _params.converted(self)
        self._check()
        _plausible.check(self, _params.quantities(type(self)))

    def _check(self) -> None:
        """Checks across fields, after each field is converted (a family validates in
        niasa-core here)."""

    def replace(self: M, **changes: Any) -> M:
        """A copy with some parameters changed (validated like a new object)."""
        new: M = dataclasses.replace(self, **changes)  # type: ignore[type-var]
        return new

    def __repr__(self) -> str:
        return params_repr(self, _params.units(type(self)))

    def _repr_html_(self) -> str:
        return params_html(self, _params.units(type(self)))

    @classmethod
    def parameter_table(cls) -> str:
        """The parameters as a Markdown table: name, SI unit, default, plausible range and
        description (what the docs show)."""
        return _params.table(cls)

    def to_dict(self) -> dict[str, Any]:
        """The parameters as plain Python values, with a ``kind`` key (exact: floats are the
        same doubles; ``None`` fields are left out)."""
        out: dict[str, Any] = {"kind": self.kind}
        for name, _ in _params.specs(type(self)):
            v = getattr(self, name)
            if v is not None:
                out[name] = v if type(v) is float else _plain(v)
        return out

    @classmethod
    def from_dict(cls: type[M], data: dict[str, Any]) -> M:
        """The object :meth:`to_dict` describes.

        Raises
        ------
        ParameterError
            ``data`` is not a dict, its ``kind`` is not this class's, or it holds an unknown key
            or an invalid value.
        """
        obj = from_dict(data)
        if not isinstance(obj, cls):
            raise ParameterError(
                f"invalid data: kind {data.get('kind')!r} is not a {cls.kind}", "data"
            )
        return obj

    def save(self, path: str | os.PathLike[str]) -> Path:
        """Write :meth:`to_dict` as a TOML file (suffix ``.toml``), atomically (a failed write
        leaves the previous file); returns the path."""
        p = Path(os.fspath(path))
        if p.suffix.lower() != ".toml":
            raise ParameterError(
                f"invalid path = {os.fspath(path)!r}: {self.kind}.save writes TOML (.toml)", "path"
            )
        from niasa._core import __version__

        text = f"# niasa {__version__}: {self.kind}\n" + to_toml(self.to_dict(), units=_units(self))
        with atomic_write(p) as fh:
            fh.write(text + f"\n{_END}{self.kind}\n")
        return p

    @classmethod
    def load(cls: type[M], path: str | os.PathLike[str]) -> M:
        """Read a file written by :meth:`save` (or by hand in the same layout).

        Raises
        ------
        ParameterError
            The file is unreadable, not UTF-8, not TOML, cut short (written by :meth:`save`
            but without its end marker), not a ``cls``, or holds an unknown key or an invalid
            value; the message names the file and the key.
        """
        obj = read(path)
        if not isinstance(obj, cls):
            raise ParameterError(
                f"invalid path = {os.fspath(path)!r}: it holds a {obj.kind}, not a {cls.kind}",
                "path",
            )
        return obj


def _plain(v: Any) -> Any:
    if isinstance(v, Model):
        return v.to_dict()
    if isinstance(v, tuple | list):
        return [_plain(x) for x in v]
    if isinstance(v, bool | int | str) or v is None:
        return v
    return float(v)


def kinds() -> dict[str, type]:
    """Every class that :func:`from_dict` builds, by ``kind`` (each registers itself when it
    is defined: ``import niasa`` defines them all)."""
    return dict(_KINDS)


def from_dict(data: Any, where: str = "") -> Any:
    """The stage, friction model or controller a ``to_dict`` dict describes (by its ``kind``).

    ``where`` prefixes error messages (e.g. the file and the table being read)."""
    at = f"{where}: " if where else ""
    if not isinstance(data, dict):
        raise ParameterError(f"invalid data: {at}a dict with a 'kind' key, not {data!r}", "data")
    table = kinds()
    kind = data.get("kind")
    if not isinstance(kind, str) or kind not in table:
        raise ParameterError(
            f"invalid data: {at}kind = {kind!r}; one of {', '.join(sorted(table))}", "data"
        )
    cls = table[kind]
    names = {f.name for f in dataclasses.fields(cls)}
    unknown = sorted(set(data) - names - {"kind"})
    if unknown:
        raise ParameterError(
            f"invalid data: {at}unknown key(s) {unknown} for a {kind}; known: {sorted(names)}",
            "data",
        )
    args = {
        k: (from_dict(v, _key(where, k)) if isinstance(v, dict) else v)
        for k, v in data.items()
        if k != "kind"
    }
    for f in dataclasses.fields(cls):
        # A required field that may be None and is left out is None (a stage without a
        # [friction] table is friction-free).
        if f.name not in args and f.default is dataclasses.MISSING and "None" in str(f.type):
            args[f.name] = None
    try:
        return cls(**args)
    except TypeError as e:  # a missing required field
        raise ParameterError(f"invalid data for a {kind}: {at}{e}", "data") from None
    except ParameterError as e:
        if not where:
            raise
        raise ParameterError(f"{where}: {e}", e.parameter) from None


def _key(where: str, key: str) -> str:
    """``where`` extended by the table ``key`` (``file.toml [friction]``)."""
    head, _, table = where.partition(" [")
    table = table.rstrip("]")
    return f"{head} [{table + '.' if table else ''}{key}]"


_END = "# end of niasa "
"""The last line of a file :meth:`Model.save` writes starts with this, then the kind."""

_FIRST = re.compile(r"# niasa \S+: (?P<kind>\w+)\s*$")
"""The first line of a file :meth:`Model.save` writes."""


def load(path: str | os.PathLike[str]) -> Any:
    """The dict a TOML file holds (``ParameterError`` naming the file when it is unreadable,
    not UTF-8 text, not TOML, or written by :meth:`Model.save` and cut short). A UTF-8
    byte-order mark is accepted."""
    p = os.fspath(path)
    try:
        with open(p, "rb") as fh:
            raw = fh.read()
    except OSError as e:
        raise ParameterError(f"invalid path = {p!r}: {e.strerror or e}", "path") from None
    try:
        text = raw.decode("utf-8-sig")
    except UnicodeDecodeError as e:
        raise ParameterError(
            f"invalid path = {p!r}: not UTF-8 text (byte {e.start}: "
            f"{raw[e.start : e.start + 1]!r}); save the file as UTF-8",
            "path",
        ) from None
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as e:
        raise ParameterError(f"invalid path = {p!r}: not TOML ({e})", "path") from None
    lines = text.splitlines()
    first = _FIRST.match(lines[0]) if lines else None
    if first is not None:
        last = next((ln.strip() for ln in reversed(lines) if ln.strip()), "")
        if last != _END + first.group("kind"):
            raise ParameterError(
                f"invalid path = {p!r}: the file was written by niasa's save (line 1 "
                f"{lines[0].strip()!r}) but lacks its last line {_END + first.group('kind')!r}:"
                " it was cut short; write it again (a hand-written file has no niasa line 1)",
                "path",
            )
    return data


def read(path: str | os.PathLike[str]) -> Any:
    """The stage, friction model or controller a TOML file describes; every error is a
    :class:`ParameterError` naming the file (and the key)."""
    return from_dict(load(path), repr(os.fspath(path)))


def _scalar(v: Any) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        if math.isnan(v):
            return "nan"
        if math.isinf(v):
            return "inf" if v > 0 else "-inf"
        return repr(v)  # shortest text that reads back to the same double
    if isinstance(v, str):
        return json.dumps(v)  # a TOML basic string (JSON's escapes are TOML's)
    if isinstance(v, list):
        return "[" + ", ".join(_scalar(x) for x in v) + "]"
    raise ParameterError(f"cannot write {v!r} to TOML", "data")


def _units(obj: Model) -> dict[str, Any]:
    """The SI unit of each field of ``obj`` (nested objects as nested dicts), for comments."""
    out: dict[str, Any] = {}
    for name, unit in _params.units(type(obj)).items():
        value = getattr(obj, name)
        out[name] = _units(value) if isinstance(value, Model) else unit
    return out


def to_toml(data: dict[str, Any], prefix: str = "", units: dict[str, Any] | None = None) -> str:
    """A TOML document of ``data`` (scalars and lists, nested dicts as tables); ``units`` (the
    same nesting) adds each value's unit as a comment (``mass = 1.8  # [kg]``)."""
    units = units or {}
    lines = []
    for k, v in data.items():
        if not isinstance(v, dict):
            unit = units.get(k)
            note = f"  # [{unit}]" if isinstance(unit, str) and unit else ""
            lines.append(f"{k} = {_scalar(v)}{note}")
    text = "\n".join(lines) + ("\n" if lines else "")
    for k, v in data.items():
        if isinstance(v, dict):
            name = f"{prefix}{k}"
            sub = units.get(k)
            text += f"\n[{name}]\n" + to_toml(v, f"{name}.", sub if isinstance(sub, dict) else None)
    return text
