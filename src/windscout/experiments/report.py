"""The reproduction report: for each claim of the paper, the paper's number, ours with a 95 %
bootstrap interval (`stats`), the test the paper's words make and the verdict computed from
them; Markdown with the figures, and a
self-contained HTML copy (figures inlined)."""

from __future__ import annotations

import base64
import html
import re
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from windscout.experiments.stats import (
    BY_DESIGN,
    INCONCLUSIVE,
    VERDICTS,
    Censored,
    Interval,
    Test,
)
from windscout.files import write_text


@dataclass
class Claim:
    """One row of the claim table: the paper's words and number, ours (`estimate`, a 95 %
    bootstrap interval, `stats`), the test the paper's words make (`test`, with its stated
    tolerance) and the verdict computed from the two — never written by hand.

    `detail` adds context to our number (the two means of a ratio, the ceiling); `note` says
    why a verdict may differ from the paper's; `censored` (a `stats.Censored`) replaces the
    interval for durations some runs never reached: such a row is inconclusive (a mean with
    censored runs in it has no upper bound, and the row's test is often of another quantity
    built from the durations: a ratio, a difference).

    `paper_claim` names the claim of the paper the row measures (an id of
    `claims.CLAIMS`; rows are made by `claims.row`), `threshold_from` whether the test's
    threshold is the paper's or windscout's; `context` gives the same statistic under the
    alternatives beside the row (the other sweep axes, a departure from the paper's setup),
    as text; `fields` adds named values to the row's JSON."""

    id: str
    section: str
    statement: str
    paper: str
    estimate: Interval | None
    test: Test
    unit: str = ""
    detail: str = ""
    note: str = ""
    digits: int = 1
    censored: Censored | None = None
    paper_claim: str = ""
    threshold_from: str = ""
    context: dict[str, str] = field(default_factory=dict)
    fields: dict[str, object] = field(default_factory=dict)

    @property
    def verdict(self) -> str:
        if self.test.kind == "design":
            return BY_DESIGN
        if self.censored is not None and self.censored.k:
            return INCONCLUSIVE
        if self.estimate is None:
            return INCONCLUSIVE
        return self.test.verdict(self.estimate)

    @property
    def ours(self) -> str:
        if self.censored is not None and self.censored.k:
            text = self.censored.text(self.digits)
        elif self.estimate is None:
            text = "n/a"
        else:
            text = self.estimate.text(self.digits, self.unit)
        return text + (f"; {self.detail}" if self.detail else "")

    def row(self) -> dict:
        """The row of `reproduce --json`."""
        est = self.estimate
        shown = est is not None and est.shown and not (self.censored and self.censored.k)

        def num(x):
            return None if x is None or not np.isfinite(x) else float(x)

        return {"id": self.id, "section": self.section, "paper_claim": self.paper_claim,
                "claim": self.statement, "paper": self.paper, "ours": self.ours,
                "value": num(est.value) if est is not None else None,
                "ci_low": num(est.low) if shown else None,
                "ci_high": num(est.high) if shown else None,
                "n": est.n if est is not None else 0, "unit": self.unit,
                "tolerance": self.test.tolerance(), "threshold_from": self.threshold_from,
                "verdict": self.verdict, "context": dict(self.context), "note": self.note,
                **self.fields}

    def with_estimate(self, estimate: Interval | None) -> Claim:
        """The same row with another estimate (what-if: another number of units)."""
        from dataclasses import replace

        return replace(self, estimate=estimate, censored=None)


@dataclass
class Section:
    title: str
    text: str = ""
    figures: list[Path] = field(default_factory=list)
    claims: list[Claim] = field(default_factory=list)
    tables: list[str] = field(default_factory=list)  # Markdown tables
    captions: dict[str, str] = field(default_factory=dict)  # figure stem: caption


QUICK_WARNING = ("**Quick run (3 seeds, fewer episodes): its verdicts are indicative only; "
                 "the full run (`windscout reproduce`) decides.**")


def verdict_counts(claims: list[Claim]) -> dict[str, int]:
    """How many rows got each verdict (every verdict named, zeros included)."""
    return {v: sum(c.verdict == v for c in claims) for v in VERDICTS}


def counts_text(claims: list[Claim]) -> str:
    counts = verdict_counts(claims)
    return (f"{len(claims)} rows: " + ", ".join(f"{counts[v]} {v}" for v in VERDICTS))


def write_report(out: str | Path, sections: list[Section], header: str,
                 quick: bool = False, claims_part: list[str] | None = None,
                 rows_part: list[str] | None = None) -> tuple[Path, Path]:
    """Write report.md and report.html into `out`; return their paths: `claims_part` (the
    paper's claims, Markdown lines: `claims.report_parts`), then `rows_part` (every row),
    then the sections. A quick report says on every section that its verdicts are
    indicative only."""
    out = Path(out)
    claims = [c for s in sections for c in s.claims]
    warn = [QUICK_WARNING, ""] if quick else []
    lines = ["# windscout reproduction report", "", *warn, header, "", "## Claims", "",
             *warn, *(claims_part or []), "## Rows", "", *warn, counts_text(claims) + ".",
             "", *(rows_part or [])]
    for s in sections:
        lines += ["", f"## {s.title}", "", *warn]
        if s.text:
            lines += [s.text, ""]
        for table in s.tables:
            lines += [table, ""]
        for fig in s.figures:
            if fig.suffix == ".svg":  # the SVG copy lies beside the PNG
                continue
            lines += [f"![{fig.stem}]({fig.relative_to(out).as_posix()})", ""]
            if fig.stem in s.captions:
                lines += [f"*{s.captions[fig.stem]}*", ""]
    md = "\n".join(lines) + "\n"
    md_path = write_text(out / "report.md", md)
    html_path = write_text(out / "report.html", _html(md, out))
    return md_path, html_path


def _inline(text: str) -> str:
    """Escaped text with the report's inline Markdown: **bold** and *italic*."""
    out = re.sub(r"\*\*(.+?)\*\*", r"<b>\1</b>", html.escape(text))
    return re.sub(r"(?<![\w*])\*(?!\s)(.+?)(?<!\s)\*(?![\w*])", r"<i>\1</i>", out)


def _html(md: str, root: Path) -> str:
    """A small Markdown-to-HTML for the report's own constructs, figures inlined."""
    body: list[str] = []
    in_table = False
    for line in md.splitlines():
        if line.startswith("|"):
            cells = [_inline(c.strip()) for c in line.strip("|").split("|")]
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
            body.append(f"<p>{_inline(line)}</p>")
    if in_table:
        body.append("</table>")
    style = ("body{font-family:system-ui,sans-serif;max-width:1100px;margin:2em auto;"
             "line-height:1.45}table{border-collapse:collapse;margin:1em 0}td,th{border:1px "
             "solid #ccc;padding:4px 8px;font-size:90%}th{background:#f3f3f3}img{max-width:100%}")
    return (f"<!doctype html><html><head><meta charset='utf-8'><title>windscout report</title>"
            f"<style>{style}</style></head><body>\n" + "\n".join(body) + "\n</body></html>\n")
