"""The values a user gives that every part reads, as plain numbers: the paper's wind levels,
the range of a normalised wind level and of a seed. The command line states them in its
`--help` without loading the models (the standard library only, on purpose).
"""

PAPER_WIND_LEVELS = (-1.0, -0.5, 0.0, 0.5, 1.0)
MAX_WIND_LEVEL = 2.0  # |w/Wmax| allowed: the range the physics is tested on (docs/model.md §2)
SEED_LIMIT = 2**64  # seeds are 64-bit generator states: 0 <= seed < 2^64, never taken modulo
