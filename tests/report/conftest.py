"""Reports of real dataset logs, made once per session through the ``uuvlab report`` command line."""

from __future__ import annotations

import base64
import gzip
import json
import re
import shutil
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

import pytest

from uuvlab.cli import main
from uuvlab.report.page import BUNDLE_ID, MANIFEST_ID

REPO = Path(__file__).resolve().parents[2]
DATASETS = REPO / "datasets"
CASE1 = DATASETS / "paper" / "case-1.bag"
CASE2 = DATASETS / "paper" / "case-2.mcap"


@dataclass(frozen=True)
class Made:
    """A report made by the CLI: its file, its text and the log it is about."""

    html_path: Path
    log: Path
    text: str

    @property
    def outside_bundle(self) -> str:
        """The page with Plotly's (compressed) bundle cut out."""
        head, _, rest = self.text.partition(f'id="{BUNDLE_ID}"')
        return head + rest.split("</script>", 1)[1]

    @property
    def bundle_js(self) -> str:
        """The embedded Plotly bundle, inflated."""
        m = re.search(rf'id="{BUNDLE_ID}">([^<]*)</script>', self.text)
        assert m is not None
        return gzip.decompress(base64.b64decode(m.group(1))).decode()

    @property
    def manifest(self) -> dict:
        """The manifest as the page embeds it."""
        m = re.search(rf'id="{MANIFEST_ID}">(.*?)</script>', self.text, re.S)
        assert m is not None
        return json.loads(m.group(1).replace("<\\/", "</"))


@pytest.fixture(scope="session")
def work(tmp_path_factory: pytest.TempPathFactory) -> Iterator[Path]:
    """A folder with copies of two dataset logs (its path is this run's own), the cache private."""
    root = tmp_path_factory.mktemp("report-work")
    with pytest.MonkeyPatch.context() as mp:
        mp.setenv("UUVLAB_CACHE_DIR", str(root / "cache"))
        (root / "logs").mkdir()
        for src in (CASE1, CASE2):
            shutil.copy2(src, root / "logs" / src.name)
        yield root


def make(work: Path, out_name: str, *extra: str) -> Made:
    """Run ``uuvlab report logs/case-1.bag --html OUT EXTRA...`` and read what it wrote."""
    log = work / "logs" / CASE1.name
    out = work / out_name
    assert main(["report", str(log), "--html", str(out), *extra]) == 0
    return Made(out, log, out.read_text(encoding="utf-8"))


@pytest.fixture(scope="session")
def plain(work: Path) -> Made:
    """case-1's report with case-2 compared, and its PDF."""
    return make(work, "plain.html", "--compare", str(work / "logs" / CASE2.name), "--pdf", str(work / "plain.pdf"))


@pytest.fixture(scope="session")
def anonymous(work: Path) -> Made:
    """case-1's report, anonymised."""
    return make(work, "anonymous.html", "--anonymise")
