from __future__ import annotations

import os

# The CLI console takes its width when windscout.cli.common is first imported: fix it for
# every test process (pytest-xdist workers import in their own order), so tables are whole.
os.environ.setdefault("COLUMNS", "160")

from hypothesis import settings

settings.register_profile("ci", max_examples=50, deadline=None)
settings.register_profile("dev", max_examples=25, deadline=None)
settings.load_profile("ci" if os.environ.get("CI") else "dev")
