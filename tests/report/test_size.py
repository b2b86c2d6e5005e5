"""The report of a one-hour log stays under 5 MB: the plots are downsampled as on the Mission page.

The log is made here by the simulator (an hour of ``pool-case-1`` as MCAP, about
465,000 messages; ~20 s of CPU), so the figure is measured on a real hour, not
extrapolated from a minute.
"""

from __future__ import annotations

import pytest

from uuvlab.logs.writers import write_log
from uuvlab.report.build import build_report
from uuvlab.report.page import BUNDLE_ID
from uuvlab.sim.runner import simulate
from uuvlab.sim.scenarios import get_scenario

LIMIT_BYTES = 5_000_000


@pytest.fixture(scope="module")
def hour_log(tmp_path_factory):
    path = tmp_path_factory.mktemp("hour") / "pool-case-1-1h.mcap"
    with pytest.MonkeyPatch.context() as mp:
        mp.setenv("UUVLAB_CACHE_DIR", str(path.parent / "cache"))
        write_log(simulate(get_scenario("pool-case-1"), duration_s=3600.0).records, path, "mcap")
        yield path


@pytest.mark.slow
def test_one_hour_report_under_5_mb(hour_log) -> None:
    report = build_report(hour_log)
    size = len(report.html.encode())
    assert report.manifest["runs"][0]["duration_s"] > 3599
    assert size < LIMIT_BYTES, f"{size / 1e6:.2f} MB"
    # the bound holds because each trace is cut to the point budget (2000), not by luck of the log
    figures_part = report.html.split(f'id="{BUNDLE_ID}"', 1)[0]
    assert len(figures_part.encode()) < 1_000_000
    assert report.figures == 5
