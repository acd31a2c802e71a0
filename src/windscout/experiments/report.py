"""The reproduction report: for each claim of the paper, the paper's number, ours with a 95 %
confidence interval over seeds, and whether it holds; Markdown with the figures, and a
self-contained HTML copy (figures inlined)."""

from __future__ import annotations

import base64
import html
import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from scipy import stats

from windscout.files import write_text


@dataclass(frozen=True)
class Estimate:
    """A mean over seeds with its 95 % confidence interval (Student t)."""

    mean: float
    low: float
    high: float
    n: int

    @classmethod
    def of(cls, values) -> Estimate:
        v = np.asarray([x for x in values if x is not None and np.isfinite(x)], float)
        if len(v) == 0:
            return cls(math.nan, math.nan, math.nan, 0)
        mean = float(v.mean())
        if len(v) < 2 or np.all(v == v[0]):
            return cls(mean, mean, mean, len(v))
        half = float(stats.t.ppf(0.975, len(v) - 1) * v.std(ddof=1) / math.sqrt(len(v)))
        return cls(mean, mean - half, mean + half, len(v))

    def text(self, digits: int = 2) -> str:
        if self.n == 0:
            return "n/a"
        if self.low == self.high:
            return f"{self.mean:.{digits}f} (n={self.n})"
        d = digits
        return f"{self.mean:.{d}f} [{self.low:.{d}f}, {self.high:.{d}f}] (n={self.n})"


@dataclass
class Claim:
    section: str
    statement: str
    paper: str
    ours: str
    holds: bool | None
    why: str = ""


@dataclass
class Section:
    title: str
    text: str = ""
    figures: list[Path] = field(default_factory=list)
    claims: list[Claim] = field(default_factory=list)
    tables: list[str] = field(default_factory=list)  # Markdown tables


def _verdict(holds: bool | None) -> str:
    return {True: "holds", False: "does not hold", None: "—"}[holds]


def write_report(out: str | Path, sections: list[Section], header: str) -> tuple[Path, Path]:
    """Write report.md and report.html into `out`; return their paths."""
    out = Path(out)
    claims = [c for s in sections for c in s.claims]
    lines = ["# windscout reproduction report", "", header, "", "## Claims", "",
             "| § | claim | paper | ours (95 % CI over seeds) | verdict |",
             "|---|---|---|---|---|"]
    for c in claims:
        verdict = _verdict(c.holds) + (f" — {c.why}" if c.why else "")
        lines.append(f"| {c.section} | {c.statement} | {c.paper} | {c.ours} | {verdict} |")
    for s in sections:
        lines += ["", f"## {s.title}", ""]
        if s.text:
            lines += [s.text, ""]
        for table in s.tables:
            lines += [table, ""]
        for fig in s.figures:
            if fig.suffix == ".svg":  # the SVG copy lies beside the PNG
                continue
            lines += [f"![{fig.stem}]({fig.relative_to(out).as_posix()})", ""]
    md = "\n".join(lines) + "\n"
    md_path = write_text(out / "report.md", md)
    html_path = write_text(out / "report.html", _html(md, out))
    return md_path, html_path


def _html(md: str, root: Path) -> str:
    """A small Markdown-to-HTML for the report's own constructs, figures inlined."""
    body: list[str] = []
    in_table = False
    for line in md.splitlines():
        if line.startswith("|"):
            cells = [html.escape(c.strip()) for c in line.strip("|").split("|")]
            if set("".join(cells)) <= set("-: "):
                continue
            tag = "th" if not in_table else "td"
            if not in_table:
                body.append("<table>")
                in_table = True
            body.append("<tr>" + "".join(f"<{tag}>{c}</{tag}>" for c in cells) + "</tr>")
            continue
        if in_table:
            body.append("</table>")
            in_table = False
        if line.startswith("!["):
            src = line[line.index("(") + 1:-1]
            data = base64.b64encode((root / src).read_bytes()).decode()
            kind = "gif" if src.endswith(".gif") else "png"
            body.append(f'<p><img alt="{html.escape(src)}" '
                        f'src="data:image/{kind};base64,{data}"></p>')
        elif line.startswith("## "):
            body.append(f"<h2>{html.escape(line[3:])}</h2>")
        elif line.startswith("# "):
            body.append(f"<h1>{html.escape(line[2:])}</h1>")
        elif line.strip():
            body.append(f"<p>{html.escape(line)}</p>")
    if in_table:
        body.append("</table>")
    style = ("body{font-family:system-ui,sans-serif;max-width:1100px;margin:2em auto;"
             "line-height:1.45}table{border-collapse:collapse;margin:1em 0}td,th{border:1px "
             "solid #ccc;padding:4px 8px;font-size:90%}th{background:#f3f3f3}img{max-width:100%}")
    return (f"<!doctype html><html><head><meta charset='utf-8'><title>windscout report</title>"
            f"<style>{style}</style></head><body>\n" + "\n".join(body) + "\n</body></html>\n")
