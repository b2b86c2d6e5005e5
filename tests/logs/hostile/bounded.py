"""Run a hostile input in a child process under hard limits, and report what happened.

The child sets ``RLIMIT_AS`` (address space, default 2 GiB) before importing uuvlab,
opens the input with ``open_log`` (or runs the CLI), and prints one JSON line: the
outcome, the exception class and its MRO names, the message, rows per table, the
issues and the peak RSS. A hang is cut by the timeout and reported as such. The
parent asserts on that record, so a test never allocates or hangs itself.
"""

from __future__ import annotations

import json
import subprocess
import sys
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

REPO = Path(__file__).resolve().parents[3]
TWO_GIB = 2 << 30

_OPEN = r"""
import json, resource, sys, traceback
resource.setrlimit(resource.RLIMIT_AS, ({limit}, {limit}))
out = {{"outcome": "ok"}}
try:
    from uuvlab.logs import open_log
    log = open_log(sys.argv[1], cache={cache})
    out["rows"] = {{name: len(t) for name, t in log.tables.items()}}
    out["issues"] = [[i.code, i.message, i.topic] for i in log.issues]
    out["message_count"] = log.meta.message_count
except BaseException as err:  # the record says what it was; the parent decides
    out.update(outcome="error", error=type(err).__name__, mro=[c.__name__ for c in type(err).__mro__],
               message=str(err), traceback=traceback.format_exc())
# VmHWM is this process's own peak; ru_maxrss can carry the parent's peak over the fork.
hwm = [ln for ln in open("/proc/self/status") if ln.startswith("VmHWM:")]
out["maxrss_mb"] = int(hwm[0].split()[1]) / 1024 if hwm else resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
print(json.dumps(out))
"""


@dataclass
class Outcome:
    """What opening one input did in the bounded child."""

    outcome: str  # ok | error | hang | crash
    error: str | None = None
    mro: list[str] = field(default_factory=list)
    message: str = ""
    rows: dict[str, int] = field(default_factory=dict)
    issues: list[list[Any]] = field(default_factory=list)
    message_count: int = 0
    maxrss_mb: float = 0.0
    traceback: str = ""

    @property
    def log_error(self) -> bool:
        """The open failed with a ``LogError`` (the one error type of the log layer)."""
        return self.outcome == "error" and "LogError" in self.mro

    def codes(self) -> list[str]:
        """The codes of the log's issues."""
        return [i[0] for i in self.issues]


def open_bounded(path: Path, *, limit_bytes: int = TWO_GIB, timeout_s: float = 120.0, cache: bool = False) -> Outcome:
    """``open_log(path)`` in a child under ``RLIMIT_AS = limit_bytes`` and a wall-clock timeout."""
    code = _OPEN.format(limit=int(limit_bytes), cache=bool(cache))
    try:
        done = subprocess.run(
            [sys.executable, "-c", code, str(path)], capture_output=True, text=True, timeout=timeout_s, cwd=REPO
        )
    except subprocess.TimeoutExpired:
        return Outcome("hang", message=f"no answer within {timeout_s} s")
    lines = [ln for ln in done.stdout.splitlines() if ln.startswith("{")]
    if not lines:
        return Outcome("crash", message=f"exit {done.returncode}: {done.stderr[-2000:]}")
    return Outcome(**json.loads(lines[-1]))


def cli_bounded(
    argv: list[str], *, limit_bytes: int = TWO_GIB, timeout_s: float = 120.0
) -> subprocess.CompletedProcess[str]:
    """``uuvlab ARGV`` in a child under ``RLIMIT_AS`` and a timeout (TimeoutExpired propagates: a hang fails)."""
    code = (
        "import resource, sys; "
        f"resource.setrlimit(resource.RLIMIT_AS, ({int(limit_bytes)}, {int(limit_bytes)})); "
        "from uuvlab.cli import main; sys.exit(main(sys.argv[1:]))"
    )
    return subprocess.run(
        [sys.executable, "-c", code, *argv], capture_output=True, text=True, timeout=timeout_s, cwd=REPO
    )
