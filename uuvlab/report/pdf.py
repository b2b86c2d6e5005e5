"""The report's PDF: the same HTML page printed by headless Chromium (``--print-to-pdf``).

Chromium runs the page's loader (inflate Plotly, draw every figure) under a
virtual-time budget: the clock the page sees advances only when nothing else is
pending, so the print starts once the figures are drawn, however slow the machine.
The PDF goes to a temporary name beside the output and is moved in place only
when Chromium made a whole one (``%PDF`` ... ``%%EOF``).
"""

from __future__ import annotations

import contextlib
import os
import shutil
import subprocess
import tempfile
from pathlib import Path

from uuvlab.atomic import partial_beside

from .errors import ReportError

#: Chromium's flags for a quiet headless print without network or first-run UI.
PRINT_FLAGS = (
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--disable-dev-shm-usage",
    "--no-pdf-header-footer",
    "--virtual-time-budget=60000",
)
TIMEOUT_S = 180.0


def chromium_path() -> str | None:
    """Chromium's executable (``chromium``, else ``chromium-browser`` or ``google-chrome``), or None."""
    for name in ("chromium", "chromium-browser", "google-chrome"):
        found = shutil.which(name)
        if found:
            return found
    return None


def print_pdf(html_path: Path, pdf_path: Path) -> Path:
    """Print the report at ``html_path`` to ``pdf_path`` (whole or not at all)."""
    exe = chromium_path()
    if exe is None:
        raise ReportError(pdf_path, "cannot be printed: no Chromium found (install the chromium package)")
    fd, tmp = partial_beside(pdf_path)
    os.close(fd)
    try:
        with tempfile.TemporaryDirectory(prefix="uuvlab-pdf-") as profile:
            argv = [exe, *PRINT_FLAGS, f"--user-data-dir={profile}", f"--print-to-pdf={tmp}"]
            done = subprocess.run(
                [*argv, html_path.resolve().as_uri()], capture_output=True, timeout=TIMEOUT_S, check=False
            )
        data = Path(tmp).read_bytes()
        if done.returncode != 0 or not data.startswith(b"%PDF") or b"%%EOF" not in data[-1024:]:
            tail = done.stderr.decode(errors="replace").strip().splitlines()[-1:] or ["no PDF written"]
            raise ReportError(pdf_path, f"Chromium could not print the report (exit {done.returncode}: {tail[0]})")
        os.replace(tmp, pdf_path)
    except subprocess.TimeoutExpired as err:
        raise ReportError(pdf_path, f"Chromium did not print the report within {TIMEOUT_S:g} s") from err
    except OSError as err:
        raise ReportError(pdf_path, f"cannot be written: {err.strerror or err}") from err
    finally:
        with contextlib.suppress(OSError):
            os.unlink(tmp)
    return pdf_path
