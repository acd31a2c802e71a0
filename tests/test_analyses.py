"""The analyses package's shape (issue 25): a registry by name that the specs read without
importing the analyses, one module per experiment, matplotlib loaded only to draw."""

from __future__ import annotations

import json
import subprocess
import sys
from importlib import resources

from windscout.experiments.analyses import ANALYSES, resolve
from windscout.experiments.spec import load_experiment, shipped_experiments

MAX_LINES = 700


def test_every_shipped_experiment_names_an_analysis_the_registry_resolves():
    for name in shipped_experiments():
        analysis = load_experiment(name).analysis
        assert analysis in ANALYSES
        assert callable(resolve(analysis))
    assert resolve("none") is None


def test_reading_a_spec_imports_no_analysis_nor_pyplot():
    """A spec validates its analysis against the registry of names alone; importing an
    analysis module does not load pyplot either (it loads where a figure is drawn)."""
    code = (
        "import json, sys\n"
        "from windscout.experiments.spec import load_experiment\n"
        "load_experiment('planar')\n"
        "spec = sorted(m for m in sys.modules if m.startswith('windscout.experiments.analyses.'))\n"
        "from windscout.experiments.analyses import ANALYSES, resolve\n"
        "for name in ANALYSES: resolve(name)\n"
        "import windscout.experiments.analyses.drag, windscout.experiments.analyses.sections\n"
        "print(json.dumps([spec, 'matplotlib.pyplot' in sys.modules]))\n")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True).stdout
    spec_imported, pyplot_loaded = json.loads(out.splitlines()[-1])
    assert spec_imported == [] and not pyplot_loaded


def test_no_experiments_module_is_over_the_line_limit():
    files = [f for package in ("windscout.experiments", "windscout.experiments.analyses")
             for f in resources.files(package).iterdir() if f.name.endswith(".py")]
    assert len(files) > 10
    long = {f.name: n for f in files if (n := len(f.read_text().splitlines())) > MAX_LINES}
    assert not long
