"""The report's manifest: what was reported, with what, and the command that makes it again.

Anonymised (``anonymise=True``) it holds no file path, no absolute time and no
wall-clock start: names, digests, durations, settings and configs only.
"""

from __future__ import annotations

import shlex
from collections.abc import Sequence
from datetime import UTC, datetime
from typing import TYPE_CHECKING, Any

from uuvlab.onboard.version import __version__

if TYPE_CHECKING:
    from .content import RunContent


def run_manifest(run: RunContent, role: str, anonymise: bool) -> dict[str, Any]:
    """One run's entry: its identity (name, sha256, format, duration), the settings it was
    scored with, the config its replay used and the verdict; with paths and absolute
    times unless ``anonymise``."""
    m, f, s = run.log.meta, run.score.figures, run.settings
    entry: dict[str, Any] = {
        "role": role,
        "name": run.name,
        "sha256": m.sha256,
        "format": m.format,
        "duration_s": m.duration_s,
        "messages": m.message_count,
        "thrust_unit": m.thrust_unit,  # what the thrusters' numbers are: N, normalised, pwm_us, unknown
        "recorded_software_version": run.log.software_version,
        "target": run.log.target_origin,  # "log", or "given: ..." for a log that records none
        "window": {
            "rule": s.window.to_dict(),
            "describe": s.window.describe(),
            "start_s": f["window_start_s"],
            "end_s": f["window_end_s"],
        },
        "thresholds": s.thresholds.to_dict(),
        "settings": s.to_dict(),
        "config_source": "recorded (not replayed)" if run.replay is None else run.replay.config_source,
        "config": run.config,
        "replay_verdict": run.verdict,
        "replay_problem": run.replay_problem,
        "passed": bool(f["passed"]),
    }
    if not anonymise:
        entry["path"] = str(m.path)
        entry["start_ns"] = m.start_ns
        entry["end_ns"] = m.end_ns
        entry["start_utc"] = wall_clock(m.start_ns)
    return entry


def wall_clock(stamp_ns: int) -> str:
    """A stamp (ns since the Unix epoch) as ISO 8601 UTC, to the millisecond."""
    return datetime.fromtimestamp(stamp_ns / 1e9, tz=UTC).isoformat(timespec="milliseconds")


def default_command(
    main: str, compare: Sequence[str], html_out: str, pdf_out: str | None = None, anonymise: bool = False
) -> str:
    """The ``uuvlab report`` command line that makes this report (shell-quoted)."""
    argv = ["uuvlab", "report", main]
    for other in compare:
        argv += ["--compare", other]
    argv += ["--html", html_out]
    if pdf_out:
        argv += ["--pdf", pdf_out]
    if anonymise:
        argv.append("--anonymise")
    return shlex.join(argv)


def manifest(runs: Sequence[RunContent], command: str, anonymise: bool) -> dict[str, Any]:
    """The whole manifest: uuvlab's version, the command, and one entry per run (the
    reported run first, then the compared ones)."""
    return {
        "uuvlab_version": __version__,
        "command": command,
        "anonymised": anonymise,
        "runs": [run_manifest(r, "reported" if i == 0 else "compared", anonymise) for i, r in enumerate(runs)],
    }
