"""Words for what windscout prints: the one rule for a count and its noun.

    from windscout.text import counted
    counted(1, "sortie")   # '1 sortie'
    counted(3, "sortie")   # '3 sorties'

Standard library only, so any module (the CLI's included, before a command is chosen) may
import it.
"""


def counted(n: int, noun: str) -> str:
    """'1 sortie', '3 sorties': a count with its noun (a regular plural: noun + 's')."""
    return f"{n} {noun}" + ("" if n == 1 else "s")


__all__ = ["counted"]
