"""The statistics of the reproduction report: one place for intervals and verdicts.

Intervals are 95 % percentile bootstraps over the independent units of an experiment — its
seeds, each of which (with `layout_seed_from_seed`) is also its own goal layout; where a unit
holds several values (a seed flown at several winds or layouts) the units are resampled whole
(`cluster`). Where two planners share their units (the same seeds, the same layouts) they
are resampled together (`paired_difference`, `ratio_of_means`, `spread_difference`), so
the interval is the one of the comparison, not of two independent means. The bootstrap
generator has a fixed seed (`BOOT_SEED`), so a report computed twice from the same cells is
the same report.

Intervals are clipped to the possible range of the quantity (`bounds`) and are not shown
below `MIN_UNITS` units: a 2-seed interval says nothing and is printed as the mean alone, and
its verdict is `inconclusive`.

A claim's test (`Test`) is one of: `gt`/`lt` (strictly above / below a threshold), `ge`/`le`
(at least / at most), `approx` (within ×/÷ `factor` of a value, 1.5 unless the paper's words
say otherwise) and `design` (the model enforces it; nothing to test). `Test.verdict` is the
one verdict function:

- ``holds``: the whole interval lies on the claim's side;
- ``contradicted``: the whole interval lies on the other side;
- ``inconclusive``: the interval crosses the claim's boundary (or there is no interval);
- ``by design``: the model enforces the claim.

Censored durations ("episodes to converge" of runs that never converge) are summarised by
`censored_summary` as "≥ N, k of n never converged" and are never made into a ratio.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

BOOT_SEED = 20_201_216  # fixed: the same cells give the same intervals
N_BOOT = 2000
MIN_UNITS = 3  # no interval is shown (and no verdict but inconclusive) below this
LEVEL = 0.95
DEFAULT_FACTOR = 1.5  # "≈ x" = within x/1.5 ... x·1.5 unless the paper says otherwise

HOLDS, CONTRADICTED, INCONCLUSIVE, BY_DESIGN = "holds", "contradicted", "inconclusive", \
    "by design"
VERDICTS = (HOLDS, CONTRADICTED, INCONCLUSIVE, BY_DESIGN)


@dataclass(frozen=True)
class Interval:
    """A statistic (`value`) with its 95 % bootstrap interval [`low`, `high`] over `n` units.

    `low`/`high` are NaN where no interval is shown (fewer than `MIN_UNITS` units, or no
    data); `exact` marks a value with no sampling error (a deterministic plan, a table)."""

    value: float
    low: float
    high: float
    n: int
    exact: bool = False

    @property
    def shown(self) -> bool:
        """Whether the interval is shown (and can decide a verdict)."""
        return self.exact or (self.n >= MIN_UNITS and np.isfinite(self.low)
                              and np.isfinite(self.high))

    @property
    def mean(self) -> float:  # the name the figures use
        return self.value

    @classmethod
    def point(cls, value: float) -> Interval:
        """A value without sampling error (a deterministic plan or table)."""
        return cls(float(value), float(value), float(value), 1, exact=True)

    def text(self, digits: int = 1, unit: str = "") -> str:
        """'12.3 [10.1, 14.0] (n=5)', '12.3 (n=2, too few for an interval)', 'n/a'."""
        u = f" {unit}" if unit else ""
        if self.n == 0 or not np.isfinite(self.value):
            return "n/a"
        v = f"{self.value:.{digits}f}{u}"
        if self.exact:
            return v
        if not self.shown:
            return f"{v} (n={self.n}, too few for an interval)"
        return f"{v} [{self.low:.{digits}f}, {self.high:.{digits}f}] (n={self.n})"


def _clean(values) -> np.ndarray:
    return np.asarray([float(x) for x in values if x is not None and np.isfinite(float(x))],
                      float)


def _clip(low: float, high: float, bounds: tuple[float, float] | None) -> tuple[float, float]:
    if bounds is None:
        return low, high
    lo, hi = bounds
    return float(np.clip(low, lo, hi)), float(np.clip(high, lo, hi))


def _percentiles(stats: np.ndarray) -> tuple[float, float]:
    stats = stats[np.isfinite(stats)]
    if not len(stats):
        return math.nan, math.nan
    a = (1 - LEVEL) / 2 * 100
    return float(np.percentile(stats, a)), float(np.percentile(stats, 100 - a))


def _rng() -> np.random.Generator:
    return np.random.default_rng(BOOT_SEED)


def bootstrap_mean(values, *, bounds: tuple[float, float] | None = None,
                   cluster: Sequence | None = None) -> Interval:
    """The mean of `values` with its percentile-bootstrap interval.

    `cluster` (same length as `values`) names each value's unit (e.g. its seed): units are
    resampled whole, so several values of one seed count as one unit. `bounds` is the
    possible range (e.g. (0, 1) for a share); the interval is clipped to it."""
    raw = list(values)
    keys = list(cluster) if cluster is not None else list(range(len(raw)))
    if len(keys) != len(raw):
        raise ValueError("cluster must name one unit per value")
    pairs = [(k, float(v)) for k, v in zip(keys, raw)
             if v is not None and np.isfinite(float(v))]
    if not pairs:
        return Interval(math.nan, math.nan, math.nan, 0)
    units: dict = {}
    for k, v in pairs:
        units.setdefault(k, []).append(v)
    sums = np.array([sum(u) for u in units.values()])
    counts = np.array([len(u) for u in units.values()], float)
    value = float(sums.sum() / counts.sum())
    n = len(units)
    if n < MIN_UNITS:
        return Interval(value, math.nan, math.nan, n)
    idx = _rng().integers(0, n, size=(N_BOOT, n))
    stats = sums[idx].sum(axis=1) / counts[idx].sum(axis=1)
    low, high = _clip(*_percentiles(stats), bounds)
    return Interval(value, low, high, n)


def _paired(a, b) -> tuple[np.ndarray, np.ndarray]:
    a, b = np.asarray(a, float), np.asarray(b, float)
    if a.shape != b.shape:
        raise ValueError(f"paired samples need the same units: {a.shape} vs {b.shape}")
    ok = np.isfinite(a) & np.isfinite(b)
    return a[ok], b[ok]


def paired_difference(a, b, *, bounds: tuple[float, float] | None = None) -> Interval:
    """mean(a − b) over units where both are known, resampling the units together."""
    a, b = _paired(a, b)
    return bootstrap_mean(a - b, bounds=bounds)


def ratio_of_means(a, b, *, bounds: tuple[float, float] | None = (0.0, math.inf)) -> Interval:
    """mean(a) / mean(b), paired: each bootstrap sample resamples the shared units once and
    takes the ratio of the two means (never a mean of per-unit ratios)."""
    a, b = _paired(a, b)
    n = len(a)
    if n == 0 or b.mean() == 0:
        return Interval(math.nan, math.nan, math.nan, n)
    value = float(a.mean() / b.mean())
    if n < MIN_UNITS:
        return Interval(value, math.nan, math.nan, n)
    idx = _rng().integers(0, n, size=(N_BOOT, n))
    den = b[idx].mean(axis=1)
    with np.errstate(divide="ignore", invalid="ignore"):
        stats = np.where(den > 0, a[idx].mean(axis=1) / den, np.nan)
    low, high = _clip(*_percentiles(stats), bounds)
    return Interval(value, low, high, n)


def spread_difference(a, b) -> Interval:
    """sd(a) − sd(b), the sample standard deviations (ddof 1) of two quantities measured on
    the same units (e.g. one flight time per layout at two winds), over the units where both
    are known, resampling the units together."""
    a, b = _paired(a, b)
    n = len(a)
    if n < 2:
        return Interval(math.nan, math.nan, math.nan, n)
    value = float(a.std(ddof=1) - b.std(ddof=1))
    if n < MIN_UNITS:
        return Interval(value, math.nan, math.nan, n)
    idx = _rng().integers(0, n, size=(N_BOOT, n))
    stats = a[idx].std(axis=1, ddof=1) - b[idx].std(axis=1, ddof=1)
    low, high = _percentiles(stats)
    return Interval(value, low, high, n)


@dataclass(frozen=True)
class Test:
    """What a claim says about its number (see the module docstring)."""

    kind: str  # gt, lt, ge, le, approx, design
    value: float = math.nan
    factor: float = DEFAULT_FACTOR

    def __post_init__(self) -> None:
        if self.kind not in ("gt", "lt", "ge", "le", "approx", "design"):
            raise ValueError(f"unknown test {self.kind!r}")
        if self.kind == "approx" and (self.factor <= 1 or self.value == 0):
            raise ValueError("approx needs a non-zero value and a factor > 1")

    @property
    def region(self) -> tuple[float, float]:
        """The claim's side as a closed or open range [low, high]."""
        if self.kind == "approx":
            a, b = self.value / self.factor, self.value * self.factor
            return (min(a, b), max(a, b))
        return {"gt": (self.value, math.inf), "ge": (self.value, math.inf),
                "lt": (-math.inf, self.value), "le": (-math.inf, self.value),
                "design": (-math.inf, math.inf)}[self.kind]

    def tolerance(self, digits: int = 2) -> str:
        """The test in words, as each row states it."""
        v = f"{self.value:.{digits}g}"
        if self.kind == "approx":
            lo, hi = self.region
            return f"≈ {v}: within ×/÷ {self.factor:g}, [{lo:.{digits}g}, {hi:.{digits}g}]"
        return {"gt": f"> {v}", "lt": f"< {v}", "ge": f"≥ {v}", "le": f"≤ {v}",
                "design": "enforced by the model"}[self.kind]

    def verdict(self, iv: Interval) -> str:
        """holds / contradicted / inconclusive / by design, from the interval alone."""
        if self.kind == "design":
            return BY_DESIGN
        if not iv.shown:
            return INCONCLUSIVE
        lo, hi, t = iv.low, iv.high, self.value
        if self.kind == "gt":
            return HOLDS if lo > t else CONTRADICTED if hi <= t else INCONCLUSIVE
        if self.kind == "ge":
            return HOLDS if lo >= t else CONTRADICTED if hi < t else INCONCLUSIVE
        if self.kind == "lt":
            return HOLDS if hi < t else CONTRADICTED if lo >= t else INCONCLUSIVE
        if self.kind == "le":
            return HOLDS if hi <= t else CONTRADICTED if lo > t else INCONCLUSIVE
        a, b = self.region
        if a <= lo and hi <= b:
            return HOLDS
        if hi < a or lo > b:
            return CONTRADICTED
        return INCONCLUSIVE


def gt(v: float) -> Test:
    return Test("gt", float(v))


def lt(v: float) -> Test:
    return Test("lt", float(v))


def ge(v: float) -> Test:
    return Test("ge", float(v))


def le(v: float) -> Test:
    return Test("le", float(v))


def approx(v: float, factor: float = DEFAULT_FACTOR) -> Test:
    return Test("approx", float(v), float(factor))


DESIGN = Test("design")


@dataclass(frozen=True)
class Censored:
    """Durations some of which never happened within the run: `values` (observed ones),
    `k` runs censored at `limit`, of `n` runs."""

    values: tuple[float, ...]
    k: int
    n: int
    limit: float

    @property
    def interval(self) -> Interval:
        """The interval of the observed values; only meaningful where k = 0."""
        return bootstrap_mean(self.values, bounds=(0.0, self.limit))

    def text(self, digits: int = 0) -> str:
        if self.n == 0:
            return "n/a"
        if self.k == 0:
            return self.interval.text(digits)
        if self.k == self.n:
            return f"≥ {self.limit:.{digits}f}, {self.k} of {self.n} never converged"
        # a mean with censored runs in it would be a lower bound only: give the bound
        low = (sum(self.values) + self.k * self.limit) / self.n
        return f"≥ {low:.{digits}f} (mean), {self.k} of {self.n} never converged"


def censored_summary(durations, censored, limit: float) -> Censored:
    """Durations with a flag per run saying it never reached the criterion (censored at
    `limit`, the run's length)."""
    durations, censored = list(durations), [bool(c) for c in censored]
    if len(durations) != len(censored):
        raise ValueError("one censoring flag per duration")
    observed = tuple(float(d) for d, c in zip(durations, censored) if not c)
    return Censored(observed, sum(censored), len(durations), float(limit))
