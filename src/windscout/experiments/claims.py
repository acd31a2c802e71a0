"""The paper's claims, as data: one entry per claim the paper makes in its section 4 (and the
two it makes elsewhere that the reproduction checks), each with its verbatim quote, the test
its words make (its tolerance), where that threshold comes from, and the row whose verdict
is the claim's (its headline).

The analyses (`paper.py`) fill each claim with rows (`report.Claim`, made by `row`): the
headline, and sub-rows that measure the same words another way (another algorithm, wind,
state or quantity). Every row names its claim (`paper_claim`) and where its threshold comes
from (`threshold_from`):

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

from collections.abc import Iterable
from dataclasses import dataclass

from windscout.experiments.report import Claim
from windscout.experiments.stats import DESIGN, VERDICTS, Test, approx, ge, gt, le, lt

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


CLAIMS: tuple[PaperClaim, ...] = (
    PaperClaim(
        "2:drag-angles", "2",
        "the drag coefficient of the drone in various wind vectors was calculated in 8 "
        "different $\\theta$s", "8 angles", DESIGN, PAPER, "2-drag-table"),
    PaperClaim(
        "4:upper-altitude-blind", "4",
        "The upper bound of the motion along $z$ axis is set high enough so that the vision "
        "module fails to detect some of the smaller objects.", "some missed", lt(1.0), PAPER,
        "4.3-upper-blind-3d"),
    # -- §4.1 planar path planning -----------------------------------------------------------
    PaperClaim(
        "4.1:sweep-29-steps", "4.1",
        "a small state-space with the size of 25, requires 29 steps for a complete coverage",
        "29", approx(29), WINDSCOUT, "4.1-sweep-moves",
        note="the paper does not say what it counts; a sweep through 25 cell centres from a "
             "corner is 24 moves"),
    PaperClaim(
        "4.1:sweep-first-ball", "4.1",
        "in a high wind scenario the Naive planner runs out of battery just after detecting "
        "the first ball", "1 ball", approx(1), WINDSCOUT, "4.1-sweep-first-ball"),
    PaperClaim(
        "4.1:sweep-reward-50", "4.1", "resulting a constant reward of -50", "−50",
        approx(-50), WINDSCOUT, "4.1-sweep-reward"),
    PaperClaim(
        "4.1:sweep-depletion", "4.1",
        "the presence of high wind can lead to complete power depletion during the mission, "
        "if the complete coverage path is taken", "depleted", gt(0.5), WINDSCOUT,
        "4.1-sweep-depleted",
        note="\"can lead\": tested as more than half of the sweeps at the highest wind"),
    PaperClaim(
        "4.1:ten-episodes", "4.1",
        "after 10 learning episodes, the RL planner is capable of finding all the balls and "
        "maximize its obtained reward", "≈ 10", approx(10), WINDSCOUT, "4.1-ten-episodes"),
    PaperClaim(
        "4.1:toward-optimality", "4.1",
        "the reward of detection increases the value of the state-action pairs leading to the "
        "goal object and the path convergence toward optimality", "optimal", le(5.0),
        WINDSCOUT, "4.1-optimal",
        note="the paper gives no optimality band: within 5 % of the certified optimum's "
             "energy is windscout's"),
    PaperClaim(
        "4.1:calm-extra-steps", "4.1",
        "the negative rewards of every step often do not force the agent to reduce its number "
        "of steps", "more steps than needed", gt(0), PAPER, "4.1-calm-steps"),
    PaperClaim(
        "4.1:lower-cr", "4.1", "which can be adjusted by reducing the $C_r$", "fewer steps",
        gt(0), PAPER, "4.1-lower-cr",
        note="the paper names no reduced value: C_r 50 → 25 is windscout's"),
    # -- §4.2 sparse goals -------------------------------------------------------------------
    PaperClaim(
        "4.2:goal1-one-battery", "4.2",
        "goal 1 could be reached with minimal cost via both RL algorithms in a single battery "
        "life", "both", ge(1.0), PAPER, "4.2-goal1-one-battery"),
    PaperClaim(
        "4.2:headwind-drain", "4.2",
        "the head-wind fields $(W_{max}/2,W_{max})$ could cause a fast drop in battery level "
        "due to the drag force", "fast drop", gt(1.0), PAPER, "4.2-headwind-drain"),
    PaperClaim(
        "4.2:wmax-needs-charger", "4.2",
        "When the wind reached to its maximum amount, any path that did not visit the charging "
        "spot ended with a termination due to the battery loss.", "all", ge(1.0), PAPER,
        "4.2-wmax-charger"),
    PaperClaim(
        "4.2:sarsa-charger", "4.2",
        "for $w_x=W_{max}/2$: SARSA generated the path to visit the charging spot",
        "SARSA yes", gt(0.5), WINDSCOUT, "4.2-sarsa-charger"),
    PaperClaim(
        "4.2:sarsa-lower-reward", "4.2",
        "SARSA generated the path to visit the charging spot resulting in lower rewards",
        "SARSA lower", gt(0), PAPER, "4.2-sarsa-lower-reward",
        note="the paper's rewards: the last 10 % of the training episodes that complete the "
             "task"),
    PaperClaim(
        "4.2:sarsa-lower-cost", "4.2",
        "lower overall cost, in comparison with the path of Q-learning", "SARSA lower",
        gt(0), PAPER, "4.2-sarsa-cheaper",
        note="the paper's cost: the energy of the last 10 % of the training episodes that "
             "complete the task"),
    PaperClaim(
        "4.2:q-no-charger", "4.2",
        "Q-learning found a path to reach the goal 2 without recharging", "Q no", lt(0.5),
        WINDSCOUT, "4.2-q-no-charger"),
    PaperClaim(
        "4.2:sarsa-conservative", "4.2", "often SARSA generated a more conservative path",
        "SARSA more conservative", gt(0), PAPER, "4.2-sarsa-conservative"),
    PaperClaim(
        "4.2:charger-moved-10x", "4.2",
        "moving the charging sport from where it is in Fig. \\ref{fig: baseline} to "
        "$(x_c,y_c)=(20,0)$ can increase the required number of episodes by a factor of 10 "
        "for reliable convergence", "≈ 10×", approx(10), WINDSCOUT, "4.2-charger-moved-q"),
    PaperClaim(
        "4.2:episodic-faster", "4.2",
        "the $\\epsilon_{episodic}$ (Eq. \\ref{eq: episodic}) was proven to improve the "
        "convergence rate of the RL agent", "episodic faster", gt(0), PAPER,
        "4.1-episodic-eps",
        note="measured on §4.1's grid, where both arms train as long at each wind"),
    # -- §4.3 altitude -----------------------------------------------------------------------
    PaperClaim(
        "4.3:battery-terminations", "4.3",
        "This exploration comes at the cost of a slower convergence, as the termination in "
        "many episodes will occur due to the depletion of the battery in the newly explored "
        "states.", "more battery ends", gt(0), PAPER, "4.3-battery-ends-3d",
        note="written in §4.2's text about §4.3's 3-D runs; tested as the share of 3-D "
             "training episodes that end on the battery, above the planar runs'"),
    PaperClaim(
        "4.3:five-steps", "4.3",
        "The 3D movement requires only 5 steps to detect all the objects", "5", approx(5),
        WINDSCOUT, "4.3-moves-3d"),
    PaperClaim(
        "4.3:seven-steps", "4.3", "the planar motion which requires 7 steps", "7",
        approx(7), WINDSCOUT, "4.3-moves-planar"),
    PaperClaim(
        "4.3:higher-reward", "4.3", "operating in 3D motion will result in higher rewards",
        "3-D > planar", gt(0), PAPER, "4.3-reward-3d"),
    PaperClaim(
        "4.3:more-objects", "4.3", "more detected objects per battery life", "3-D > planar",
        gt(0), PAPER, "4.3-objects-3d"),
    PaperClaim(
        "4.3:slower-convergence", "4.3", "but the algorithm convergence significantly slower",
        "3-D slower", gt(0), PAPER, "4.3-slower-3d"),
    # -- §4.4 energy-aware exploration ------------------------------------------------------
    PaperClaim(
        "4.4:sweep-takes-battery", "4.4",
        "The search domain size is adjusted so that a quadrotor can sweep the entire domain "
        "with $50\\%$ overlap in a common SOTA flight time of 20 minutes.",
        "one sweep = one battery", approx(1.0, 1.05), WINDSCOUT, "4.4-battery",
        note="the paper's own numbers (21 × 21 cells of 30 m at 22 m/s) make that sweep 10 "
             "minutes, so its \"20 minutes\" and \"the sweep takes the battery\" cannot both "
             "hold; the battery is one calm sweep (its design intent), the 20-minute battery "
             "a variant"),
    PaperClaim(
        "4.4:rapid-no-wind", "4.4",
        "when there is no wind, the optimal path is rapidly found by the RL agent",
        "RL faster", lt(1.0), PAPER, "4.4-time-10-q",
        note="read as the paper measured it: the 10th learning episode's own flight "
             "(unlimited battery) against the sweep's time to find all"),
    PaperClaim(
        "4.4:spread-grows", "4.4",
        "the deviation of the flight duration grows under higher wind intensities", "grows",
        gt(0), PAPER, "4.4-spread-q"),
    PaperClaim(
        "4.4:longer-in-wind", "4.4", "resulting in a longer flight time", "longer", gt(1.0),
        PAPER, "4.4-longer-q"),
    PaperClaim(
        "4.4:sweep-depletion", "4.4",
        "in cases with high intensities the complete coverage path often results in rapid "
        "depletion of the battery", "often", gt(0.5), WINDSCOUT, "4.4-sweep-depleted",
        note="\"often\": tested as more than half of the sweeps at w/Wmax 1"),
    PaperClaim(
        "4.4:two-fold", "4.4",
        "In an average wind field ($w/w_{max} =0.5$), the energy-aware RL planner demonstrates "
        "a more than 2-fold improvement in the object detection performance.", "> 2×",
        gt(2.0), PAPER, "4.4-objects-q-w0.5"),
    PaperClaim(
        "4.4:shorter-flight", "4.4",
        "detecting the desired objects may be achievable in extremely shorter flight duration",
        "RL faster", lt(1.0), WINDSCOUT, "4.4-time-1000-q",
        note="the paper names no episode count for a trained planner: 1000 is windscout's"),
    PaperClaim(
        "4.4:state-action-space", "4.4",
        "In scenario 4, the state-space alone consists of 2205 which constitutes to "
        "state-action space of 110250 when solved for 5 wind fields and 3D actions are "
        "allowed.", "110250", DESIGN, PAPER, "4.4-state-space",
        note="the paper's count holds no battery, which §3.1 lists in the state"),
    PaperClaim(
        "abstract:four-fold", "abstract",
        "In high wind intensities, the energy-aware algorithm could detect 4 times the amount "
        "of goal objects when compared to its complete coverage counterpart.", "≈ 4×",
        approx(4.0), WINDSCOUT, "4.4-objects-q-w1",
        note="stated in the abstract only; §4.4 gives no number at w/Wmax 1"),
)
BY_ID: dict[str, PaperClaim] = {c.id: c for c in CLAIMS}


def row(claim: str, id: str, statement: str, estimate, *, test: Test | None = None,
        threshold_from: str | None = None, paper: str | None = None, **kw) -> Claim:
    """A row of `claim` (an id of `CLAIMS`): its section and, unless given, the claim's test,
    threshold source and paper figure. A row with its own test states where its threshold
    comes from."""
    c = BY_ID[claim]
    if test is not None and threshold_from is None:
        raise ValueError(f"row {id}: a row with its own test says where its threshold comes "
                         "from (threshold_from)")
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
                  f"row {c.headline}." + (f" {c.note}." if c.note else ""), ""]
        lines += rows_table(t.rows) if t.rows else ["No row in this run."]
    return "\n".join(lines) + "\n"
