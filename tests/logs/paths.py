"""Where the third-party logs the tests read live: in the repository, under ``tests/data/``.

``public-logs/`` is a verbatim copy of the workspace's shared public logs (ArduSub's two files
aside: they are ``tests/data/ardusub/``), each folder's README giving every file's origin,
commit, sha256 and licence; ``hostile/`` holds the damaged-input reproducers (its README maps
them to defects). A clone therefore tests exactly what CI tests: nothing is skipped for data.
"""

from __future__ import annotations

from pathlib import Path

REPO = Path(__file__).resolve().parents[2]
DATA = REPO / "tests" / "data"
PUBLIC = DATA / "public-logs"
HOSTILE = DATA / "hostile"


def public(rel: str) -> Path:
    """A path under the public logs; a missing one is a failure of the checkout, never a skip."""
    p = PUBLIC / rel
    if not p.exists():
        raise FileNotFoundError(f"{p}: not in tests/data/public-logs (see its README for the provenance)")
    return p


def hostile(rel: str) -> Path:
    """A path under the hostile reproducers; missing is a failure, as for :func:`public`."""
    p = HOSTILE / rel
    if not p.exists():
        raise FileNotFoundError(f"{p}: not in tests/data/hostile (see its README)")
    return p
