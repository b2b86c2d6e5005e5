"""uuvlab.metrics stays free of dashboard and plotting libraries, and its CLI registrar stays light (no pandas before a verb runs)."""

from __future__ import annotations

import subprocess
import sys

CHECK = """
import sys
import uuvlab.campaign.cli
light = sorted(m for m in ("pandas", "numpy", "duckdb", "distributed") if m in sys.modules)
import uuvlab.metrics.score, uuvlab.campaign.runner, uuvlab.campaign.store, uuvlab.campaign.report
import uuvlab.campaign.compare, uuvlab.campaign.cli
heavy = sorted(m for m in sys.modules if m.split(".")[0] in ("streamlit", "plotly", "matplotlib"))
print(light, heavy)
"""


def test_no_streamlit_or_plotting_and_a_light_cli():
    out = subprocess.run([sys.executable, "-c", CHECK], capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip() == "[] []"
