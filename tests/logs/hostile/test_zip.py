"""Hostile zips (issue 12: D1 through an archive and the dashboard upload, D9 encrypted entries).

The zips are built with ``zipfile`` from a dataset bag: its metadata.yaml
rewritten to name a real .db3 outside the archive (absolute, or ``../``),
or an entry's encrypted flag set in both of its headers (found by structure:
the local header at the entry's offset, the central directory from the end
record). ``open_log`` runs in a bounded child; the upload goes through
``Workspace.add_upload``, which must refuse and store nothing.
"""

from __future__ import annotations

import io
import shutil
import struct
import zipfile
from pathlib import Path

import pytest

from tests.logs.hostile.bounded import open_bounded
from tests.logs.hostile.test_rosbag2 import DB3_BAG, HOSTILE, _bomb, opened_under, read_meta
from uuvlab.logs import open_log
from uuvlab.logs.errors import LogError, UnsafeArchiveError
from uuvlab.logs.safezip import extract_zip
from uuvlab.workspace import Workspace


def _meta_text(doc: object) -> str:
    from ruamel.yaml import YAML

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
        ws.add_upload("bomb.zip", _bag_zip(_bomb(), with_db3=True))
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
    if not path.exists():
        pytest.skip(f"{path} not found (../shared beside the clone)")
    out = open_bounded(path, timeout_s=60)
    assert out.log_error and "UnsafeArchiveError" in out.mro and "encrypted" in out.message
