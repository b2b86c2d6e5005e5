"""Pausing the cyclic garbage collector while bulk-building acyclic objects."""

from __future__ import annotations

import gc
from collections.abc import Iterator
from contextlib import contextmanager


@contextmanager
def no_gc() -> Iterator[None]:
    """Pause the cyclic garbage collector while bulk-building acyclic objects.

    Replay, the simulator and the table builders keep hundreds of thousands of new
    objects alive; with the collector on, each of its passes rescans that growing
    heap, which costs more than building them. Nothing built there forms a cycle, so
    reference counting frees it all.
    """
    was = gc.isenabled()
    gc.disable()
    try:
        yield
    finally:
        if was:
            gc.enable()
