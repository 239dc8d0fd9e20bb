"""The reproduction report: sections of text, figures, tables and paper-vs-simulation rows,
written as ``report.md``, a self-contained ``report.html``, PNG figures and ``results.json``."""

from __future__ import annotations

import base64
import html
import json
import math
import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from niasa._files import atomic_write
from niasa.reproduce.paper import PAPER

__all__ = ["Comparison", "Figure", "Report", "Section", "Table"]


@dataclass
class Comparison:
    """One headline number: the paper's (by key in :data:`~niasa.reproduce.paper.PAPER`) beside
    the simulation's, in the paper's unit; ``scale`` converts the simulated SI value to it."""

    quantity: str
    key: str | None
    simulation: float
    scale: float = 1.0
    note: str = ""
    headline: bool = False
    tolerance: float | None = None
    """The settling tolerance [m] the number belongs to, where it belongs to one."""
    reading: str = ""
    """A unit to read the paper's number in instead of the one it states (e.g. "rad/s" for a
    number the paper labels Hz); ``scale`` then converts the simulated value to it."""

    @property
    def paper(self) -> float | None:
        return None if self.key is None else PAPER[self.key].value

    @property
    def unit(self) -> str:
        if self.reading:
            return self.reading
        return "" if self.key is None else PAPER[self.key].unit

    @property
    def value(self) -> float:
        """The simulated value in the paper's unit."""
        return float(self.simulation) * self.scale

    @property
    def difference(self) -> float | None:
        if self.paper is None or not math.isfinite(self.value):
            return None
        return self.value - self.paper

    @property
    def relative(self) -> float | None:
        d = self.difference
        if d is None or self.paper is None or self.paper == 0:
            return None
        return 100.0 * d / abs(self.paper)

    @property
    def difference_unit(self) -> str:
        """The difference's unit: percentage points for a quantity that is a percentage."""
        return "pp" if self.unit.startswith("%") else self.unit

    def row(self) -> list[str]:
        rel = self.relative
        diff = self.difference
        unit = f" {self.difference_unit}" if self.difference_unit else ""
        return [
            self.quantity,
            "—" if self.paper is None else f"{self.paper:g} {self.unit}",
            _fmt(self.value) + (f" {self.unit}" if self.unit else ""),
            "—"
            if diff is None
            else f"{diff:+.3g}{unit}"
            + (f" ({rel:+.0f} %)" if rel is not None and unit != " pp" else ""),
            self.note,
        ]

    def to_json(self) -> dict[str, Any]:
        return {
            "quantity": self.quantity,
            "key": self.key,
            "paper": self.paper,
            "unit": self.unit,
            "simulation": self.value,
            "difference": self.difference,
            "relative_percent": self.relative,
            "note": self.note,
        }


@dataclass
class Table:
    """A plain table: ``columns`` and rows of already formatted cells."""

    title: str
    columns: list[str]
    rows: list[list[str]]


@dataclass
class Figure:
    """A saved figure: file name in the output directory, its caption, and the file the HTML
    report embeds (PNG or SVG; the figure itself by default)."""

    file: str
    caption: str
    embed: str = ""

    @property
    def embedded(self) -> str:
        return self.embed or self.file


@dataclass
class Section:
    """One experiment of the report."""

    title: str
    text: list[str] = field(default_factory=list)
    figures: list[Figure] = field(default_factory=list)
    tables: list[Table] = field(default_factory=list)
    comparisons: list[Comparison] = field(default_factory=list)
    results: dict[str, Any] = field(default_factory=dict)
    seconds: float = 0.0
    number: int = 0
    """Its place in :data:`niasa.reproduce.EXPERIMENTS` (from 1), set by the run: no section
    numbers itself."""


def _fmt(x: float) -> str:
    if x is None or (isinstance(x, float) and not math.isfinite(x)):
        return "n/a"
    return f"{x:.4g}"


_COMPARISON_COLUMNS = ["quantity", "paper", "this simulation", "difference", "note"]


@dataclass(repr=False)
class Report:
    """The whole report."""

    title: str
    intro: list[str]
    settings: dict[str, Any]
    sections: list[Section] = field(default_factory=list)

    def __repr__(self) -> str:
        n = sum(len(s.comparisons) for s in self.sections)
        figures = sum(len(s.figures) for s in self.sections)
        return (
            f"Report({self.title!r}: {len(self.sections)} sections, {n} comparisons with the "
            f"paper, {figures} figures, mode={self.settings.get('mode', '')!r})"
        )

    def _repr_html_(self) -> str:
        from niasa._display import html_table

        parts = [
            html_table(self.title, self.settings_rows(), ["setting", "value"]),
            html_table(
                "Headline numbers",
                self.headlines(),
                ["section", *_COMPARISON_COLUMNS],
                max_rows=40,
            ),
            html_table(
                "Sections",
                [
                    [s.number, s.title, len(s.comparisons), len(s.figures), f"{s.seconds:.1f} s"]
                    for s in self.sections
                ],
                ["§", "title", "comparisons", "figures", "run time"],
            ),
        ]
        return "".join(parts)

    def write(self, out: Path) -> dict[str, Path]:
        """Writes report.md, report.html and results.json into ``out``; returns their paths."""
        out.mkdir(parents=True, exist_ok=True)
        paths = {
            "md": out / "report.md",
            "html": out / "report.html",
            "json": out / "results.json",
        }
        texts = {
            "md": self.markdown(),
            "html": self.html(out),
            "json": json.dumps(
                _finite(self.to_json()), indent=1, default=_json_default, allow_nan=False
            ),
        }
        for key, text in texts.items():
            with atomic_write(paths[key]) as fh:
                fh.write(text)
        return paths

    def to_json(self) -> dict[str, Any]:
        return {
            "title": self.title,
            "settings": self.settings,
            "sections": [
                {
                    "number": s.number,
                    "title": s.title,
                    "seconds": s.seconds,
                    "comparisons": [c.to_json() for c in s.comparisons],
                    "tables": [
                        {"title": t.title, "columns": t.columns, "rows": t.rows} for t in s.tables
                    ],
                    "results": s.results,
                    "figures": [f.file for f in s.figures],
                }
                for s in self.sections
            ],
        }

    # -- markdown ------------------------------------------------------------------------

    def headlines(self) -> list[list[str]]:
        """Rows of the summary table: every comparison marked ``headline``, with its section."""
        return [
            [f"{s.number}", *c.row()] for s in self.sections for c in s.comparisons if c.headline
        ]

    def settings_rows(self) -> list[list[str]]:
        """The settings block: how the report was made."""
        st = self.settings
        counts = st.get("counts", {})
        rows = [
            ["run", str(st.get("mode", ""))],
            ["counts", ", ".join(f"{k.replace('_', ' ')} {v}" for k, v in counts.items())],
            ["seed", str(st.get("seed", ""))],
            ["niasa", str(st.get("niasa_version", ""))],
            ["git revision", str(st.get("git_revision") or "not a git checkout")],
            ["date", str(st.get("date", ""))],
            ["wall time", f"{st['seconds']:.0f} s" if "seconds" in st else "running"],
            ["worker threads", str(st.get("jobs", ""))],
            ["figures", str(st.get("figures", ""))],
            ["python", str(st.get("python", ""))],
        ]
        return rows

    def markdown(self) -> str:
        lines = [f"# {self.title}", ""]
        lines += ["## How this report was made", ""]
        lines += [*_md_table(["setting", "value"], self.settings_rows()), ""]
        for p in self.intro:
            lines += [p, ""]
        if self.headlines():
            lines += ["## Headline numbers", ""]
            lines += [*_md_table(["section", *_COMPARISON_COLUMNS], self.headlines()), ""]
        for s in self.sections:
            lines += [f"## {s.number}. {s.title}", ""]
            for p in s.text:
                lines += [p, ""]
            if s.comparisons:
                lines += [*_md_table(_COMPARISON_COLUMNS, [c.row() for c in s.comparisons]), ""]
            for t in s.tables:
                lines += [f"**{t.title}**", "", *_md_table(t.columns, t.rows), ""]
            for f in s.figures:
                lines += [f"![{f.caption}]({f.file})", "", f"*{f.caption}*", ""]
            lines += [f"<sub>section run time {s.seconds:.1f} s</sub>", ""]
        return "\n".join(lines)

    # -- html ----------------------------------------------------------------------------

    def html(self, out: Path) -> str:
        e = html.escape
        parts = [
            "<!DOCTYPE html>",
            '<html lang="en"><head><meta charset="utf-8">',
            f"<title>{e(self.title)}</title>",
            "<style>body{font-family:sans-serif;max-width:1000px;margin:2em auto;line-height:1.45}"
            "table{border-collapse:collapse;margin:1em 0}td,th{border:1px solid #bbb;"
            "padding:3px 8px;text-align:left}th{background:#eee}img{max-width:100%}"
            "figure{margin:1em 0}figcaption{font-style:italic}</style>",
            "</head><body>",
            f"<h1>{e(self.title)}</h1>",
            "<h2>How this report was made</h2>",
            _html_table(["setting", "value"], self.settings_rows()),
        ]
        parts += [f"<p>{_inline(p)}</p>" for p in self.intro]
        if self.headlines():
            parts.append("<h2>Headline numbers</h2>")
            parts.append(_html_table(["section", *_COMPARISON_COLUMNS], self.headlines()))
        parts.append("<ul>")
        parts += [
            f'<li><a href="#s{s.number}">{s.number}. {e(s.title)}</a></li>' for s in self.sections
        ]
        parts.append("</ul>")
        for s in self.sections:
            parts.append(f'<h2 id="s{s.number}">{s.number}. {e(s.title)}</h2>')
            parts += [f"<p>{_inline(p)}</p>" for p in s.text]
            if s.comparisons:
                parts.append(_html_table(_COMPARISON_COLUMNS, [c.row() for c in s.comparisons]))
            for t in s.tables:
                parts.append(f"<p><b>{e(t.title)}</b></p>" + _html_table(t.columns, t.rows))
            for f in s.figures:
                data = base64.b64encode((out / f.embedded).read_bytes()).decode()
                mime = "image/svg+xml" if f.embedded.endswith(".svg") else "image/png"
                parts.append(
                    f'<figure><img alt="{e(f.caption)}" src="data:{mime};base64,{data}">'
                    f"<figcaption>{e(f.caption)}</figcaption></figure>"
                )
            parts.append(f"<p><small>section run time {s.seconds:.1f} s</small></p>")
        # Lets a headless browser report how many figures actually decoded.
        parts.append(
            "<script>window.addEventListener('load',function(){var im=document.images,n=0;"
            "for(var i=0;i<im.length;i++){if(im[i].complete&&im[i].naturalWidth>0)n++;}"
            "document.body.setAttribute('data-images-total',im.length);"
            "document.body.setAttribute('data-images-loaded',n);});</script>"
        )
        parts.append("</body></html>")
        return "\n".join(parts)


def _inline(text: str) -> str:
    """Escapes text and renders the markdown it uses: ``code`` spans and *emphasis*."""
    pieces = html.escape(text).split("`")
    return "".join(
        f"<code>{p}</code>"
        if k % 2
        else re.sub(
            r"\*([^*\s][^*]*)\*",
            r"<em>\1</em>",
            re.sub(r"\*\*([^*]+)\*\*", r"<strong>\1</strong>", p),
        )
        for k, p in enumerate(pieces)
    )


def _md_table(columns: list[str], rows: list[list[str]]) -> list[str]:
    def clean(c: str) -> str:
        return str(c).replace("|", "\\|")

    head = "| " + " | ".join(columns) + " |"
    rule = "|" + "|".join("---" for _ in columns) + "|"
    return [head, rule] + ["| " + " | ".join(clean(c) for c in r) + " |" for r in rows]


def _html_table(columns: list[str], rows: list[list[str]]) -> str:
    e = html.escape
    head = "".join(f"<th>{e(c)}</th>" for c in columns)
    body = "".join("<tr>" + "".join(f"<td>{e(str(c))}</td>" for c in r) + "</tr>" for r in rows)
    return f"<table><tr>{head}</tr>{body}</table>"


def _finite(o: Any) -> Any:
    """The structure with NaN and infinities replaced by None (strict JSON)."""
    import numpy as np

    if isinstance(o, dict):
        return {str(k): _finite(v) for k, v in o.items()}
    if isinstance(o, list | tuple):
        return [_finite(v) for v in o]
    if isinstance(o, np.ndarray):
        return _finite(o.tolist())
    if isinstance(o, float | np.floating):
        return float(o) if math.isfinite(o) else None
    if isinstance(o, np.integer):
        return int(o)
    return o


def _json_default(o: Any) -> Any:
    import numpy as np

    if isinstance(o, np.generic):
        return o.item()
    if isinstance(o, np.ndarray):
        return o.tolist()
    if isinstance(o, Path):
        return str(o)
    raise TypeError(f"not JSON serialisable: {type(o).__name__}")
