"""matplotlib's pyplot on the file-only Agg backend: figures are written, never shown."""

from __future__ import annotations


def pyplot():
    """`matplotlib.pyplot`, with the Agg backend chosen first (no display needed)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt
