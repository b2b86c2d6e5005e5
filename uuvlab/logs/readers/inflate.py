"""Bounded decompression of log chunks (ROS 1 bz2/lz4 chunks, MCAP zstd/lz4 chunks).

A chunk's header declares how many bytes it holds uncompressed. That figure is
the hard limit: decompression never produces more than the declared size (and
never more than ``CHUNK_CAP``, 1 GiB, whatever the header says), and a chunk
that inflates to anything but its declared size is damage. Where the
compressed frame states its own content size, a disagreement with the
declared one is refused before anything is decompressed; where it does not,
the data is decompressed in pieces of ``STEP`` bytes and stopped one byte
past the limit, so a bomb costs the limit, not what it would inflate to.
"""

from __future__ import annotations

import bz2
from collections.abc import Callable

import lz4.frame
import zstandard

#: The most one chunk may hold uncompressed, whatever its header declares.
CHUNK_CAP = 1 << 30
#: Output piece size when a frame does not state its content size.
STEP = 1 << 22


class InflateError(ValueError):
    """A chunk whose compressed data does not inflate to its declared size (or declares too much)."""


def _mib(n: int) -> str:
    return f"{n / (1 << 20):.1f} MiB" if n < (1 << 30) else f"{n / (1 << 30):.1f} GiB"


def limit_for(declared: int | None) -> int:
    """The most a chunk declaring ``declared`` bytes may inflate to (None: not declared)."""
    if declared is None:
        return CHUNK_CAP
    if declared > CHUNK_CAP:
        raise InflateError(
            f"chunk declares {_mib(declared)} uncompressed, beyond the {_mib(CHUNK_CAP)} limit per chunk"
        )
    return declared


def inflate(kind: str, data: bytes, declared: int | None) -> bytes | bytearray:
    """``data`` decompressed with ``kind`` ("bz2", "lz4" frame, "zstd"), bounded by ``declared``.

    ``declared`` is the chunk header's uncompressed size (None: the format
    did not say; then only ``CHUNK_CAP`` bounds it). Raises ``InflateError``
    when the declared size is beyond the cap, when the data would inflate
    past it, (declared given) when it inflates to less, and for whatever the
    codecs raise on damaged data (``OSError``, ``RuntimeError``, ``EOFError``,
    ``zstandard.ZstdError``): one error for the readers to turn into salvage.
    """
    limit = limit_for(declared)
    fn = _CODECS.get(kind)
    if fn is None:
        raise InflateError(f"chunk compression {kind!r} is not supported")
    try:
        out = fn(data, limit, declared)
    except InflateError:
        raise
    except (OSError, RuntimeError, EOFError, ValueError, zstandard.ZstdError) as err:
        raise InflateError(f"{kind} data damaged: {err}") from err
    if len(out) > limit:
        raise InflateError(f"chunk inflates beyond the {_mib(limit)} its header declares")
    if declared is not None and len(out) != declared:
        raise InflateError(f"chunk inflates to {len(out)} bytes, its header declares {declared}")
    return out


def _bz2(data: bytes, limit: int, declared: int | None) -> bytes | bytearray:
    # BZ2Decompressor grows its output in blocks up to max_length: memory follows the output
    d = bz2.BZ2Decompressor()
    out = d.decompress(data, max_length=limit + 1)
    if len(out) <= limit and not d.eof:
        raise InflateError("compressed chunk data cut short")
    return out


def _lz4(data: bytes, limit: int, declared: int | None) -> bytes | bytearray:
    stated = lz4.frame.get_frame_info(data).get("content_size", 0)
    if stated:
        if stated > limit or (declared is not None and stated != declared):
            raise InflateError(f"lz4 frame holds {stated} bytes, its chunk header declares {declared}")
        plain: bytes = lz4.frame.decompress(data)
        return plain
    # grown in place: the peak is the output, not the output and its pieces
    d = lz4.frame.LZ4FrameDecompressor()
    out = bytearray(d.decompress(data, max_length=min(STEP, limit + 1)))
    while not d.eof and len(out) <= limit and not d.needs_input:
        out += d.decompress(b"", max_length=min(STEP, limit + 1 - len(out)))
    if len(out) <= limit and not d.eof:
        raise InflateError("compressed chunk data cut short")
    return out


def _zstd(data: bytes, limit: int, declared: int | None) -> bytes | bytearray:
    stated = zstandard.get_frame_parameters(data).content_size
    if stated != zstandard.CONTENTSIZE_UNKNOWN:
        if stated > limit or (declared is not None and stated != declared):
            raise InflateError(f"zstd frame holds {stated} bytes, its chunk header declares {declared}")
        plain: bytes = zstandard.ZstdDecompressor().decompress(data)
        return plain
    out = bytearray()
    with zstandard.ZstdDecompressor().stream_reader(data, read_across_frames=True) as reader:
        while len(out) <= limit:
            piece = reader.read(min(STEP, limit + 1 - len(out)))
            if not piece:
                break
            out += piece
    return out


_CODECS: dict[str, Callable[[bytes, int, int | None], bytes | bytearray]] = {"bz2": _bz2, "lz4": _lz4, "zstd": _zstd}
