"""Where the shared public logs live (beside the repository clone), for the ingestion tests."""

from __future__ import annotations

from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]
PUBLIC = (REPO / ".." / "shared" / "data" / "public-logs").resolve()
DATA = REPO / "tests" / "data"


def public(rel: str) -> Path:
    """A path under the shared public logs; the test is skipped when they are absent."""
    if not PUBLIC.is_dir():
        pytest.skip(f"shared public logs not found at {PUBLIC} (../shared beside the clone)")
    p = PUBLIC / rel
    if not p.exists():
        pytest.skip(f"{rel} not in the shared public logs")
    return p
