"""Hand-made ``runs`` rows for the store, report and compare tests (no log is scored)."""

from __future__ import annotations

from datetime import datetime, timedelta
from typing import Any

T0 = datetime(2026, 1, 5, 9, 0, 0)


def run_row(run_key: str, campaign: str = "A", *, minute: int = 0, **values: Any) -> dict[str, Any]:
    """A ``runs`` row keyed by campaign and run key; ``values`` set figures and columns."""
    row: dict[str, Any] = {
        "campaign": campaign,
        "sha256": f"sha-{run_key}",
        "config_hash": "cfg1",
        "code_version": "0.0.test",
        "run_key": run_key,
        "path": f"/logs/{run_key}",
        "status": "ok",
        "passed": True,
        "scored_at": T0 + timedelta(minutes=minute),
    }
    row.update(values)
    return row
