"""Hostile zips (issue 12: D1 through an archive and the dashboard upload, D9 encrypted entries).

The zips are built with ``zipfile`` from a dataset bag: its metadata.yaml
rewritten to name a real .db3 outside the archive (absolute, or ``../``),
or an entry's encrypted flag set in both of its headers (found by structure:
the local header at the entry's offset, the central directory from the end
record). ``open_log`` runs in a bounded child; the upload goes through
``Workspace.add_upload``, which must refuse and store nothing.

Also here, shared with ``test_rosbag2``: the dataset bag, an alias bomb, the
audit-hook child that lists what an open touched outside the log, and the
run of the shared reproducers of the rosbag2 defects (R03-R08), bounded.
"""

from __future__ import annotations

import io
import json
import shutil
import struct
import subprocess
import sys
import zipfile
from pathlib import Path
from typing import Any

import pytest
from ruamel.yaml import YAML

from tests.logs.hostile.bounded import REPO, open_bounded
from tests.logs.paths import HOSTILE
from uuvlab.logs import open_log
from uuvlab.logs.errors import LogError, UnsafeArchiveError
from uuvlab.logs.safezip import extract_zip
from uuvlab.workspace import Workspace

DB3_BAG = REPO / "datasets" / "pool-campaign" / "07-dropout-burst"


def read_meta(bag: Path) -> dict[str, Any]:
    """The bag's metadata.yaml as Python objects."""
    return YAML(typ="safe", pure=True).load((bag / "metadata.yaml").read_text())


def bomb(levels: int = 8, fanout: int = 10) -> str:
    """A YAML alias bomb: ``levels`` anchors, each ``fanout`` aliases of the one before."""
    lines = ["a0: &a0 [" + ",".join(["x"] * fanout) + "]"]
    for k in range(1, levels):
        lines.append(f"a{k}: &a{k} [" + ",".join([f"*a{k - 1}"] * fanout) + "]")
    return "\n".join(lines) + f"\nrosbag2_bagfile_information:\n  relative_file_paths: *a{levels - 1}\n"


_AUDIT = r"""
import json, sys
seen = []
def hook(event, args):
    if event in ("open", "sqlite3.connect", "os.listdir", "os.scandir") and args and isinstance(args[0], (str, bytes)):
        seen.append(args[0].decode() if isinstance(args[0], bytes) else args[0])
sys.addaudithook(hook)
from uuvlab.logs import open_log
from uuvlab.logs.errors import LogError
try:
    open_log(sys.argv[1], cache=False)
    out = "ok"
except LogError as err:
    out = "LogError: " + str(err)
print(json.dumps({"out": out, "opened": [s for s in seen if sys.argv[2] in s]}))
"""


def opened_under(log: Path, outside: Path) -> tuple[str, list[str]]:
    """Open ``log`` in a child with an audit hook: its outcome and every path under ``outside`` it opened."""
    done = subprocess.run(
        [sys.executable, "-c", _AUDIT, str(log), str(outside)], capture_output=True, text=True, timeout=120, cwd=REPO
    )
    rec = json.loads(done.stdout.strip().splitlines()[-1])
    return rec["out"], rec["opened"]


def _meta_text(doc: object) -> str:
    buf = io.StringIO()
    YAML(typ="safe", pure=True).dump(doc, buf)
    return buf.getvalue()


def _bag_zip(metadata: str, *, with_db3: bool = False) -> bytes:
    """A zip of the dataset bag folder with ``metadata`` as its metadata.yaml."""
    buf = io.BytesIO()
    with zipfile.ZipFile(buf, "w", zipfile.ZIP_DEFLATED) as zf:
        zf.writestr("bag/metadata.yaml", metadata)
        if with_db3:
            zf.write(DB3_BAG / "07-dropout-burst.db3", "bag/07-dropout-burst.db3")
    return buf.getvalue()


@pytest.fixture
def secret(tmp_path: Path) -> Path:
    """A real .db3 outside any archive, in its own folder."""
    d = tmp_path / "secret"
    d.mkdir()
    shutil.copy(DB3_BAG / "07-dropout-burst.db3", d / "x.db3")
    return d


def _escaping(secret: Path, how: str) -> str:
    doc = read_meta(DB3_BAG)
    # from the extracted bag folder (…/x/bag) the ../ path climbs to the secret's folder whatever the temp root
    target = str(secret / "x.db3") if how == "absolute" else "../" * 40 + str(secret / "x.db3").lstrip("/")
    doc["rosbag2_bagfile_information"]["relative_file_paths"] = [target]
    return _meta_text(doc)


@pytest.mark.parametrize("how", ["absolute", "dotdot"])
def test_d1_zip_naming_a_file_outside_is_refused_and_nothing_outside_is_read(tmp_path, secret, how):
    z = tmp_path / "evil.zip"
    z.write_bytes(_bag_zip(_escaping(secret, how)))
    out = open_bounded(z)
    assert out.log_error and "UnsafeArchiveError" in out.mro, (out.error, out.message, out.traceback[-800:])
    assert "relative_file_paths[0]" in out.message and "\n" not in out.message
    result, opened = opened_under(z, secret)
    assert result.startswith("LogError") and opened == []


@pytest.mark.parametrize("how", ["absolute", "dotdot"])
def test_d1_escaping_zip_uploaded_to_the_dashboard_is_refused_and_not_stored(tmp_path, secret, how):
    ws = Workspace(tmp_path / "ws")
    with pytest.raises(UnsafeArchiveError, match=r"relative_file_paths\[0\]"):
        ws.add_upload("evil.zip", _bag_zip(_escaping(secret, how), with_db3=True))
    assert ws.entries() == [] and list((tmp_path / "ws" / "logs").iterdir()) == []


def test_upload_with_an_alias_bomb_metadata_is_refused(tmp_path):
    ws = Workspace(tmp_path / "ws")
    with pytest.raises(UnsafeArchiveError, match="YAML anchor"):
        ws.add_upload("bomb.zip", _bag_zip(bomb(), with_db3=True))
    assert ws.entries() == []


def test_valid_bag_zip_still_uploads_and_reads(tmp_path):
    ws = Workspace(tmp_path / "ws")
    e = ws.add_upload("ok.zip", _bag_zip((DB3_BAG / "metadata.yaml").read_text(), with_db3=True))
    assert open_log(e.path, cache=False).meta.message_count == open_log(DB3_BAG, cache=False).meta.message_count


# --- D9: an entry with the encrypted flag ------------------------------------------------------------------


def _encrypted_flag(data: bytes) -> bytes:
    """``data`` (a zip) with general-purpose flag bit 0 (encrypted) set on every entry, both headers."""
    buf = bytearray(data)
    with zipfile.ZipFile(io.BytesIO(data)) as zf:
        for info in zf.infolist():
            off = info.header_offset
            assert buf[off : off + 4] == b"PK\x03\x04"
            buf[off + 6] |= 0x01
    eocd = buf.rfind(b"PK\x05\x06")
    (count,) = struct.unpack_from("<H", buf, eocd + 10)
    (pos,) = struct.unpack_from("<I", buf, eocd + 16)
    for _ in range(count):
        assert buf[pos : pos + 4] == b"PK\x01\x02"
        buf[pos + 8] |= 0x01
        n, m, k = struct.unpack_from("<HHH", buf, pos + 28)
        pos += 46 + n + m + k
    return bytes(buf)


def test_d9_encrypted_entry_is_refused_everywhere(tmp_path):
    data = _encrypted_flag(_bag_zip((DB3_BAG / "metadata.yaml").read_text(), with_db3=True))
    z = tmp_path / "enc.zip"
    z.write_bytes(data)
    with pytest.raises(UnsafeArchiveError, match="encrypted") as exc:
        extract_zip(z, tmp_path / "out")
    assert "\n" not in str(exc.value) and not (tmp_path / "out").exists()
    out = open_bounded(z)
    assert out.log_error and "encrypted" in out.message
    ws = Workspace(tmp_path / "ws")
    with pytest.raises(UnsafeArchiveError, match="encrypted"):
        ws.add_upload("enc.zip", data)
    assert ws.entries() == []


def test_d9_damaged_deflate_data_is_a_log_error(tmp_path):
    data = bytearray(_bag_zip((DB3_BAG / "metadata.yaml").read_text(), with_db3=True))
    with zipfile.ZipFile(io.BytesIO(bytes(data))) as zf:
        info = zf.getinfo("bag/07-dropout-burst.db3")
    n, m = struct.unpack_from("<HH", data, info.header_offset + 26)
    start = info.header_offset + 30 + n + m
    data[start + 100 : start + 160] = b"\xff" * 60  # inside the deflate stream
    z = tmp_path / "bad.zip"
    z.write_bytes(bytes(data))
    with pytest.raises(LogError):
        extract_zip(z, tmp_path / "out")


def test_shared_reproducer_r12_encrypted_flag():
    path = HOSTILE / "R12-zip-encrypted-flag" / "encrypted-flag.zip"
    out = open_bounded(path, timeout_s=60)
    assert out.log_error and "UnsafeArchiveError" in out.mro and "encrypted" in out.message


# --- the shared reproducers, bounded ------------------------------------------------------------------------

REPRODUCERS = {
    "R03-ros2-mcap-flip-56159": ("ok", "unknown-connection"),
    "R04a-meta-count-string": ("LogFormatError", "message_count is 'many'"),
    "R04b-meta-relpaths-int": ("LogFormatError", "relative_file_paths is 5"),
    "R04c-meta-topics-list-of-null": ("LogFormatError", "topics_with_message_count[0] is null"),
    "R05-meta-deep-nesting": ("LogFormatError", "nested deeper than"),
    "R06-meta-anchor-bomb/ros2-db3": ("LogFormatError", "YAML anchor"),
    "R07-db3-flip-3043-20-to-df.db3": ("ok", "salvaged"),
    "R08a-db3-data-integer/bag.db3": ("ok", "damaged-rows"),
    "R08b-db3-timestamp-text/bag.db3": ("ok", "damaged-rows"),
    "R08c-db3-data-null/bag.db3": ("ok", "damaged-rows"),
    "R08d-db3-topic-name-null/bag.db3": ("ok", "damaged-topic"),
}


@pytest.mark.parametrize("entry", sorted(REPRODUCERS))
def test_shared_reproducers_of_the_rosbag2_defects(entry):
    path = HOSTILE / entry
    want, needle = REPRODUCERS[entry]
    out = open_bounded(path, timeout_s=60)
    assert out.maxrss_mb < 600
    if want == "ok":
        assert out.outcome == "ok", (out.error, out.message, out.traceback[-800:])
        assert needle in out.codes() and sum(out.rows.values()) > 0
    else:
        assert out.log_error and want in out.mro, (out.error, out.message, out.traceback[-800:])
        assert needle in out.message and "\n" not in out.message
