"""The learning curve of a training run: return, objects found and ε per episode."""

from __future__ import annotations

from pathlib import Path

import pandas as pd

from windscout.files import write_figure


def write_learning_curve(path: str | Path, records: pd.DataFrame, title: str = "") -> Path:
    """Return per episode (and its moving average), objects found and ε; the start of
    phase 2 marked. `records` are a run's episode records (`episodes.parquet`)."""
    from matplotlib.figure import Figure  # not pyplot: a file, never a window (0.3 s less)

    fig = Figure(figsize=(8, 5.5), layout="constrained")
    ax_r, ax_d = fig.subplots(2, 1, sharex=True)
    n = len(records)
    if n:
        ep = records["episode"].to_numpy()
        ret = records["return"].to_numpy(float)
        window = max(1, n // 50)
        smooth = pd.Series(ret).rolling(window, min_periods=1).mean().to_numpy()
        ax_r.plot(ep, ret, color="0.75", lw=0.6, label="return")
        ax_r.plot(ep, smooth, color="C0", lw=1.6, label=f"mean of {window}")
        det = pd.Series(records["detected"].to_numpy(float)).rolling(
            window, min_periods=1).mean()
        ax_d.plot(ep, det, color="C2", lw=1.4, label="objects found")
        if "goals" in records:
            ax_d.axhline(float(records["goals"].max()), color="C2", ls=":", lw=1,
                         label="goals")
        ax_e = ax_d.twinx()
        ax_e.plot(ep, records["epsilon"].to_numpy(float), color="C3", lw=1, label="ε")
        ax_e.set_ylabel("ε", color="C3")
        ax_e.set_ylim(0, 1.05)
        if "phase" in records and (records["phase"] == 2).any() and (records["phase"] == 1).any():
            first2 = int(records.loc[records["phase"] == 2, "episode"].iloc[0])
            for ax in (ax_r, ax_d):
                ax.axvline(first2, color="0.4", ls="--", lw=1)
            ax_r.text(first2, ax_r.get_ylim()[1], " phase 2", va="top", fontsize=8)
        ax_r.legend(loc="lower right", fontsize=8)
        ax_d.legend(loc="upper left", fontsize=8)
    ax_r.set_ylabel("return")
    ax_d.set_ylabel("objects found")
    ax_d.set_xlabel("episode")
    ax_r.set_title(title or "learning curve")
    return write_figure(path, fig, dpi=110)
