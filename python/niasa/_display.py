"""How niasa objects show themselves: engineering notation with SI prefixes, short reprs, and
the compact HTML tables Jupyter renders (``_repr_html_``). Every repr and HTML view of the
package is built here, so that they read alike.

>>> eng(418e3, "N/m")
'418 kN/m'
>>> eng(61.03515625e-12, "m")
'61 pm'
"""

from __future__ import annotations

import dataclasses
import html
import math
from collections.abc import Iterable, Sequence
from typing import Any

__all__ = ["eng", "exact_repr", "html_table", "params_html", "params_repr"]

_PREFIXES = {
    -15: "f",
    -12: "p",
    -9: "n",
    -6: "µ",
    -3: "m",
    0: "",
    3: "k",
    6: "M",
    9: "G",
    12: "T",
}
# Units that take no prefix (a prefixed kilogram or a prefixed ratio reads wrong).
_PLAIN = {"", "-", "kg", "%", "deg", "dB", "samples", "counts"}


def eng(value: Any, unit: str = "", digits: int = 3) -> str:
    """``value`` in engineering notation with an SI prefix on ``unit``, ``digits`` significant.

    Units in which a prefix reads wrong (``kg``, ``-``, ``deg``, ``dB``, none) get plain
    ``%g`` formatting; ``None`` shows as ``None``; non-finite values as ``nan``/``inf``.
    """
    if value is None:
        return "None"
    if isinstance(value, bool):
        return str(value)
    try:
        x = float(value)
    except (TypeError, ValueError):
        return str(value)
    sep = " " if unit else ""
    if not math.isfinite(x) or x == 0.0 or unit in _PLAIN:
        text = f"{x:.{digits}g}"
        return f"{text}{sep}{unit if unit != '-' else ''}".rstrip()
    exp = int(math.floor(math.log10(abs(x)) / 3.0) * 3)
    exp = max(min(exp, 12), -15)
    mant = x / 10.0**exp
    if abs(float(f"{mant:.{digits}g}")) >= 1000.0 and exp < 12:  # 999.96 rounds up to 1000
        exp += 3
        mant = x / 10.0**exp
    return f"{mant:.{digits}g}{sep}{_PREFIXES[exp]}{unit}"


def _value(value: Any, unit: str) -> str:
    if isinstance(value, str):
        return repr(value)
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        return repr(value)
    if isinstance(value, tuple | list):
        if len(value) > 4:
            return f"[{eng(value[0], unit)}, …, {eng(value[-1], unit)}] ({len(value)})"
        return "[" + ", ".join(eng(v, unit) for v in value) + "]"
    return eng(value, unit)


def params_repr(obj: Any, units: dict[str, str], *, limit: int = 6) -> str:
    """``Name(field=value unit, …)`` for a dataclass: at most ``limit`` fields, the rest ``…``.

    Fields equal to their default are left out (after the first three), so that the repr
    shows what was chosen.
    """
    shown = []
    for i, f in enumerate(dataclasses.fields(obj)):
        v = getattr(obj, f.name)
        if i >= 3 and f.default is not dataclasses.MISSING and v == f.default:
            continue
        shown.append(f"{f.name}={_value(v, units.get(f.name, ''))}")
    if len(shown) > limit:
        shown = [*shown[:limit], "…"]
    return f"{type(obj).__name__}({', '.join(shown)})"


def exact_repr(obj: Any) -> str:
    """The full dataclass repr, every field at full precision, recursively (what the default
    dataclass ``__repr__`` gives): the provenance a result's settings record."""
    if dataclasses.is_dataclass(obj) and not isinstance(obj, type):
        inner = ", ".join(
            f"{f.name}={exact_repr(getattr(obj, f.name))}"
            for f in dataclasses.fields(obj)
            if f.repr
        )
        return f"{type(obj).__name__}({inner})"
    return repr(obj)


_STYLE = (
    "border-collapse:collapse;font-size:0.9em;margin:0.2em 0;"
    "font-family:var(--jp-code-font-family, monospace)"
)
_CELL = "padding:0.1em 0.6em;text-align:left;border-bottom:1px solid #ddd"


def html_table(
    title: str,
    rows: Iterable[Sequence[Any]],
    columns: Sequence[str] | None = None,
    *,
    max_rows: int = 30,
) -> str:
    """A compact HTML table under a bold ``title``; cells are escaped; beyond ``max_rows``
    rows the rest is summarised in one line."""
    e = html.escape
    rows = [list(r) for r in rows]
    out = [f'<div class="niasa-repr"><strong>{e(title)}</strong>', f'<table style="{_STYLE}">']
    if columns:
        out.append(
            "<thead><tr>"
            + "".join(f'<th style="{_CELL}">{e(str(c))}</th>' for c in columns)
            + "</tr></thead>"
        )
    out.append("<tbody>")
    for r in rows[:max_rows]:
        out.append("<tr>" + "".join(f'<td style="{_CELL}">{e(str(c))}</td>' for c in r) + "</tr>")
    if len(rows) > max_rows:
        out.append(
            f'<tr><td style="{_CELL}" colspan="{len(rows[0])}">… {len(rows) - max_rows} more'
            " rows</td></tr>"
        )
    out.append("</tbody></table></div>")
    return "".join(out)


def params_html(obj: Any, units: dict[str, str], title: str | None = None) -> str:
    """An HTML table of a dataclass's fields: name, value in engineering notation, unit.
    A nested model (the base PID, a friction model) is shown as its short repr."""
    rows = []
    for f in dataclasses.fields(obj):
        v = getattr(obj, f.name)
        rows.append([f.name, _value(v, units.get(f.name, "")), units.get(f.name, "")])
    return html_table(title or type(obj).__name__, rows, ["parameter", "value", "SI unit"])
