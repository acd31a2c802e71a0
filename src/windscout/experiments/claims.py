"""The paper's claims, as data (`windscout/data/paper_claims.csv`): one entry per claim the
paper makes in its section 4 (and the two it makes elsewhere that the reproduction checks),
each with its verbatim quote, the test its words make (its tolerance), where that threshold
comes from, the row whose verdict is the claim's (its headline), and what the paper leaves
unsaid that windscout chose (its note).

The analyses (`analyses/`, one module per experiment) fill each claim with rows
(`report.Claim`, made by `row`): the headline, and sub-rows that measure the same words
another way (another algorithm, wind, state or quantity). Every row names its claim
(`paper_claim`) and where its threshold comes from (`threshold_from`):

- ``paper``: the test is the paper's own words and number — a direction ("higher", "fewer",
  "slower", "faster": a difference above 0 or a ratio below 1) or a bound it states ("more
  than 2-fold": > 2; "any path ... ended": a share of 1);
- ``windscout``: the band or threshold is ours — every "≈ x" (within ×/÷ 1.5 of the paper's
  number), the 5 % optimality band, a share above one half for "SARSA visits", an episode
  count the paper does not give (1000), "at every wind".

A claim's verdict is its headline row's (`tally`); the other rows are the evidence beside it
(docs/results.md lists them claim by claim). Quotes are the paper's LaTeX source as printed
(`$...$` kept); a test checks each is a verbatim substring of the paper's text.
"""

from __future__ import annotations

import json
from collections.abc import Iterable
from dataclasses import dataclass
from pathlib import Path

from windscout.experiments.report import Claim, verdict_counts
from windscout.experiments.stats import DESIGN, VERDICTS, Test, approx, ge, gt, le, lt
from windscout.files import write_text

PAPER, WINDSCOUT = "paper", "windscout"
THRESHOLD_FROM = (PAPER, WINDSCOUT)
NOT_MEASURED = "not measured"  # a claim whose headline row the run did not produce


@dataclass(frozen=True)
class PaperClaim:
    """One claim of the paper: `quote` verbatim, `paper` its number or words in short, `test`
    the test those words make (the headline row's; sub-rows may state their own),
    `threshold_from` where the test's threshold comes from, `headline` the id of the row
    whose verdict is the claim's, `note` what the paper leaves unsaid and windscout chose."""

    id: str
    section: str
    quote: str
    paper: str
    test: Test
    threshold_from: str
    headline: str
    note: str = ""


CLAIMS_FILE = "paper_claims.csv"  # in windscout/data: one row per claim (its columns below)
TESTS = {"gt": gt, "lt": lt, "ge": ge, "le": le, "approx": approx}


def parse_test(text: str) -> Test:
    """A claim's test as the table writes it: "design", "gt 2", "le 5", "approx 29" (×/÷ 1.5)
    or "approx 1 1.05" (its own factor)."""
    kind, *numbers = text.split()
    if kind == "design" and not numbers:
        return DESIGN
    if kind not in TESTS or not 1 <= len(numbers) <= (2 if kind == "approx" else 1):
        raise ValueError(f"test {text!r}: give design, or gt/lt/ge/le and a number, or approx "
                         "and a number (and a factor)")
    return TESTS[kind](*map(float, numbers))


def load_claims(text: str | None = None) -> tuple[PaperClaim, ...]:
    """The claims table (`CLAIMS_FILE`, or its `text`): columns id, section, paper, test
    (`parse_test`), threshold_from, headline, quote, note."""
    import csv
    import io
    from importlib import resources

    if text is None:
        text = (resources.files("windscout") / "data" / CLAIMS_FILE).read_text(encoding="utf-8")
    rows = list(csv.DictReader(io.StringIO(text)))
    claims = tuple(PaperClaim(r["id"], r["section"], r["quote"], r["paper"],
                              parse_test(r["test"]), r["threshold_from"], r["headline"],
                              r["note"]) for r in rows)
    bad = [c.id for c in claims if c.threshold_from not in THRESHOLD_FROM]
    if bad or len({c.id for c in claims}) != len(claims):
        raise ValueError(f"{CLAIMS_FILE}: ids must be unique and threshold_from one of "
                         f"{', '.join(THRESHOLD_FROM)} (check {bad})")
    return claims


CLAIMS: tuple[PaperClaim, ...] = load_claims()
BY_ID: dict[str, PaperClaim] = {c.id: c for c in CLAIMS}


def row(claim: str, id: str, statement: str, estimate, *, test: Test | None = None,
        threshold_from: str | None = None, paper: str | None = None, **kw) -> Claim:
    """A row of `claim` (an id of `CLAIMS`): its section and, unless given, the claim's test,
    threshold source and paper figure. A row with its own test states where its threshold
    comes from; the headline row's note ends with the claim's (what the paper leaves
    unsaid)."""
    c = BY_ID[claim]
    if test is not None and threshold_from is None:
        raise ValueError(f"row {id}: a row with its own test says where its threshold comes "
                         "from (threshold_from)")
    if id == c.headline and c.note:  # where the paper is silent, the headline row says so
        kw["note"] = "; ".join(n for n in (kw.get("note", ""), c.note) if n)
    return Claim(id, kw.pop("section", c.section), statement, c.paper if paper is None else paper,
                 estimate, c.test if test is None else test, paper_claim=claim,
                 threshold_from=c.threshold_from if threshold_from is None else threshold_from,
                 **kw)


def check_rows(rows: Iterable[Claim]) -> None:
    """Every row names a claim of the table and a threshold source; a headline row tests
    what its claim's words test. ValueError naming the row otherwise."""
    for r in rows:
        c = BY_ID.get(r.paper_claim)
        if c is None:
            raise ValueError(f"row {r.id}: paper_claim {r.paper_claim!r} is not in the claims "
                             "table (experiments/claims.py)")
        if r.threshold_from not in THRESHOLD_FROM:
            raise ValueError(f"row {r.id}: threshold_from {r.threshold_from!r}: allowed "
                             f"{', '.join(THRESHOLD_FROM)}")
        if r.id == c.headline and not _same_test(r.test, c.test):
            raise ValueError(f"row {r.id} is the headline of {c.id} but tests "
                             f"{r.test.tolerance()}, not {c.test.tolerance()}")


def _same_test(a: Test, b: Test) -> bool:
    """Whether two tests are the same test (`design` has no value: NaN, equal to itself)."""
    return (a.kind, a.factor) == (b.kind, b.factor) and (
        a.value == b.value or (a.value != a.value and b.value != b.value))


@dataclass(frozen=True)
class Tallied:
    """A claim with its rows from one run: the verdict is the headline row's."""

    claim: PaperClaim
    headline: Claim | None
    rows: tuple[Claim, ...]

    @property
    def verdict(self) -> str:
        return NOT_MEASURED if self.headline is None else self.headline.verdict


def tally(rows: Iterable[Claim]) -> list[Tallied]:
    """Each claim of `CLAIMS` with its rows (in the order the analyses made them)."""
    rows = list(rows)
    check_rows(rows)
    out = []
    for c in CLAIMS:
        mine = tuple(r for r in rows if r.paper_claim == c.id)
        out.append(Tallied(c, next((r for r in mine if r.id == c.headline), None), mine))
    return out


def tally_counts(tallied: list[Tallied]) -> dict[str, int]:
    """How many claims got each verdict (zeros included; "not measured" only if any)."""
    counts = {v: sum(t.verdict == v for t in tallied) for v in VERDICTS}
    missing = sum(t.verdict == NOT_MEASURED for t in tallied)
    return counts | ({NOT_MEASURED: missing} if missing else {})


def tally_text(tallied: list[Tallied]) -> str:
    counts = tally_counts(tallied)
    return f"{len(tallied)} claims of the paper: " + ", ".join(
        f"{n} {v}" for v, n in counts.items())


# Each verdict as the README's sentence says it: (one claim, several claims).
VERDICT_WORDS = {"holds": ("holds", "hold"),
                 "contradicted": ("is contradicted", "are contradicted"),
                 "inconclusive": ("is inconclusive", "are inconclusive"),
                 "by design": ("holds by design", "hold by design")}


def tally_words(tallied: list[Tallied]) -> str:
    """The tally as a sentence: "Of the paper's 35 claims, 13 hold, 9 are contradicted, 11
    are inconclusive and 2 hold by design" (the verdicts in `VERDICTS` order)."""
    parts = []
    for verdict, n in tally_counts(tallied).items():
        one, many = VERDICT_WORDS.get(verdict, (f"is {verdict}", f"are {verdict}"))
        parts.append(f"{n} {one if n == 1 else many}")
    listed = parts[0] if len(parts) == 1 else ", ".join(parts[:-1]) + " and " + parts[-1]
    return f"Of the paper's {len(tallied)} claims, {listed}"


def tally_table(tallied: list[Tallied]) -> list[str]:
    """The Markdown table of the claims: the quote, the headline row and its verdict."""
    lines = ["| claim | § | the paper says | paper | headline row: ours | test (from) | "
             "verdict |", "|---|---|---|---|---|---|---|"]
    for t in tallied:
        c, h = t.claim, t.headline
        ours = "not measured in this run" if h is None else f"{h.id}: {h.ours}"
        lines.append(f"| {c.id} | {c.section} | “{_cell(c.quote)}” | {c.paper} | "
                     f"{_cell(ours)} | {c.test.tolerance()} ({c.threshold_from}) | "
                     f"**{t.verdict}** |")
    return lines


def _cell(text: str) -> str:
    """Text for a Markdown table cell (a pipe would split it)."""
    return text.replace("|", "\\|")


def rows_table(rows: Iterable[Claim]) -> list[str]:
    """The Markdown table of rows: each with its claim, threshold source and context."""
    lines = ["| row | claim | statement | paper | ours (95 % bootstrap CI) | test (from) | "
             "verdict | context | note |", "|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        context = "; ".join(f"{k}: {v}" for k, v in r.context.items())
        lines.append(f"| {r.id} | {r.paper_claim} | {_cell(r.statement)} | {r.paper} | "
                     f"{_cell(r.ours)} | {r.test.tolerance()} ({r.threshold_from}) | "
                     f"**{r.verdict}** | {_cell(context)} | {_cell(r.note)} |")
    return lines


def write_claims_json(path: str | Path, claims: list[Claim], meta: dict) -> Path:
    """The rows and the paper's claims they fill (`claims.tally`) as JSON (`reproduce --json
    FILE`), written atomically."""
    tallied = tally(claims)
    paper = [{"id": t.claim.id, "section": t.claim.section, "quote": t.claim.quote,
              "paper": t.claim.paper, "tolerance": t.claim.test.tolerance(),
              "threshold_from": t.claim.threshold_from, "headline": t.claim.headline,
              "verdict": t.verdict, "rows": [r.id for r in t.rows]} for t in tallied]
    doc = {**meta, "paper_claims_counts": tally_counts(tallied), "paper_claims": paper,
           "counts": verdict_counts(claims), "claims": [c.row() for c in claims]}
    return write_text(Path(path), json.dumps(doc, indent=1, ensure_ascii=False) + "\n")


def report_parts(rows: list[Claim], notes: list[str] | None = None
                 ) -> tuple[list[str], list[str]]:
    """The report's claims part (the tally, its table and `notes`) and rows part (every
    row), as Markdown lines (`report.write_report`)."""
    tallied = tally(rows)
    return ([tally_text(tallied) + " (a claim's verdict is its headline row's).", "",
             *tally_table(tallied), "", *(notes or [])], rows_table(rows))


def results_markdown(tallied: list[Tallied], header: list[str]) -> str:
    """docs/results.md: the tally, then each claim with its quote and its rows."""
    lines = ["# Results: the paper's claims, claim by claim", "",
             "<!-- generated by `windscout reproduce --readme README.md` from the results "
             "store; do not edit -->", "", *header, "", tally_text(tallied) + ".", "",
             *tally_table(tallied)]
    for t in tallied:
        c = t.claim
        lines += ["", f"## {c.id} (§{c.section}): {t.verdict}", "", f"> {c.quote}", "",
                  f"Test: {c.test.tolerance()} (threshold from {c.threshold_from}); headline "
                  f"row {c.headline}." + (f" Note: {c.note}." if c.note else ""), ""]
        lines += rows_table(t.rows) if t.rows else ["No row in this run."]
    return "\n".join(lines) + "\n"
