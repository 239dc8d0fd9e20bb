"""What every parameter object (stage, friction model, controller) shares: a short repr and an
HTML view (built by :mod:`niasa._display`), plausibility warnings (:mod:`niasa._plausible`),
and exact export to a dict and a TOML file.

The dict of an object is its fields plus a ``kind`` key naming its class (``"Stage"``,
``"Dahl"``, ``"Niasa"``, …); nested objects (a stage's friction, a compensator's base PID and
model) are nested dicts with their own ``kind``; ``None`` fields are left out, and a field
that may be ``None`` reads as ``None`` when absent (TOML has no null). Floats are written
with ``repr``, which reads back to the same double, so ``from_dict(to_dict())`` and
``load(save())`` are exact.
"""

from __future__ import annotations

import dataclasses
import json
import math
import os
from pathlib import Path
from typing import Any, ClassVar, TypeVar

import tomllib

from niasa._display import params_html, params_repr
from niasa.errors import ParameterError

__all__ = ["Model", "from_dict", "kinds", "load", "to_toml"]

M = TypeVar("M", bound="Model")

_KINDS: dict[str, type] = {}


class Model:
    """Mixin of the parameter dataclasses: repr, ``_repr_html_``, ``to_dict``/``from_dict``,
    ``save``/``load`` (TOML)."""

    kind: ClassVar[str]
    _units: ClassVar[dict[str, str]] = {}

    def __init_subclass__(cls, **kwargs: Any) -> None:
        super().__init_subclass__(**kwargs)
        _KINDS[cls.kind] = cls

    def __repr__(self) -> str:
        return params_repr(self, self._units)

    def _repr_html_(self) -> str:
        return params_html(self, self._units)

    def to_dict(self) -> dict[str, Any]:
        """The parameters as plain Python values, with a ``kind`` key (exact: floats are the
        same doubles; ``None`` fields are left out)."""
        out: dict[str, Any] = {"kind": self.kind}
        for f in dataclasses.fields(self):  # type: ignore[arg-type]
            v = _plain(getattr(self, f.name))
            if v is not None:
                out[f.name] = v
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
        """Write :meth:`to_dict` as a TOML file (suffix ``.toml``); returns the path."""
        p = Path(os.fspath(path))
        if p.suffix.lower() != ".toml":
            raise ParameterError(
                f"invalid path = {os.fspath(path)!r}: {self.kind}.save writes TOML (.toml)", "path"
            )
        from niasa._core import __version__

        p.write_text(f"# niasa {__version__}: {self.kind}\n" + to_toml(self.to_dict()), "utf-8")
        return p

    @classmethod
    def load(cls: type[M], path: str | os.PathLike[str]) -> M:
        """Read a file written by :meth:`save` (or by hand in the same layout)."""
        return cls.from_dict(load(path))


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


def from_dict(data: Any) -> Any:
    """The stage, friction model or controller a ``to_dict`` dict describes (by its ``kind``)."""
    if not isinstance(data, dict):
        raise ParameterError(f"invalid data: a dict with a 'kind' key, not {data!r}", "data")
    table = kinds()
    kind = data.get("kind")
    if kind not in table:
        raise ParameterError(
            f"invalid data: kind = {kind!r}; one of {', '.join(sorted(table))}", "data"
        )
    cls = table[kind]
    names = {f.name for f in dataclasses.fields(cls)}
    unknown = sorted(set(data) - names - {"kind"})
    if unknown:
        raise ParameterError(
            f"invalid data: unknown key(s) {unknown} for a {kind}; known: {sorted(names)}", "data"
        )
    args = {k: (from_dict(v) if isinstance(v, dict) else v) for k, v in data.items() if k != "kind"}
    for f in dataclasses.fields(cls):
        # A required field that may be None and is left out is None (a stage without a
        # [friction] table is friction-free).
        if f.name not in args and f.default is dataclasses.MISSING and "None" in str(f.type):
            args[f.name] = None
    try:
        return cls(**args)
    except TypeError as e:  # a missing required field
        raise ParameterError(f"invalid data for a {kind}: {e}", "data") from None


def load(path: str | os.PathLike[str]) -> Any:
    """The dict a TOML file holds (``ParameterError`` naming the file when it is unreadable)."""
    p = os.fspath(path)
    try:
        with open(p, "rb") as fh:
            return tomllib.load(fh)
    except (OSError, tomllib.TOMLDecodeError) as e:
        raise ParameterError(f"invalid path = {p!r}: {e}", "path") from None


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


def to_toml(data: dict[str, Any], prefix: str = "") -> str:
    """A TOML document of ``data`` (scalars and lists, nested dicts as tables)."""
    lines = [f"{k} = {_scalar(v)}" for k, v in data.items() if not isinstance(v, dict)]
    text = "\n".join(lines) + ("\n" if lines else "")
    for k, v in data.items():
        if isinstance(v, dict):
            name = f"{prefix}{k}"
            text += f"\n[{name}]\n" + to_toml(v, f"{name}.")
    return text
