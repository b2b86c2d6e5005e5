"""Write scripts/uv-bootstrap.txt: the pip requirement (with every hash) of the uv that uv.lock holds.

`make setup` installs uv with pip from that file (`--require-hashes`) and then lets uv install
exactly the lock; `make lock` rewrites the file after refreshing the lock, and
tests/test_lock.py fails when the two disagree.
"""

from __future__ import annotations

import sys
import tomllib
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
LOCK = REPO / "uv.lock"
BOOTSTRAP = REPO / "scripts" / "uv-bootstrap.txt"


def bootstrap_text(lock_path: Path = LOCK) -> str:
    """The requirements text pinning uv to the lock's version, with the hash of each of its files."""
    lock = tomllib.loads(lock_path.read_text(encoding="utf-8"))
    (uv,) = [p for p in lock["package"] if p["name"] == "uv"]
    files = [uv["sdist"], *uv.get("wheels", [])]
    hashes = sorted(f["hash"] for f in files)
    lines = [f"uv=={uv['version']} \\"] + [f"    --hash={h} \\" for h in hashes[:-1]] + [f"    --hash={hashes[-1]}"]
    header = "# Generated from uv.lock by scripts/uv_bootstrap.py (make lock): the uv that installs the lock.\n"
    return header + "\n".join(lines) + "\n"


def main() -> int:
    """Rewrite the bootstrap file from the lock."""
    BOOTSTRAP.write_text(bootstrap_text(), encoding="utf-8")
    return 0


if __name__ == "__main__":
    sys.exit(main())
