"""Reading a DataFlash log leaves pymavlink as it is: the reader's tolerance and quiet are its own subclass's."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

BIN = Path(__file__).resolve().parents[1] / "data" / "ardusub" / "small.BIN"


def test_reading_a_bin_patches_no_pymavlink_global() -> None:
    code = (
        "import pymavlink.DFReader as m; before = m.DFFormat; "
        "from uuvlab.logs import open_log; log = open_log(sys.argv[1], cache=False); "
        "assert log.meta.format == 'dataflash' and len(log.heading) > 0; "
        "assert m.DFFormat is before, m.DFFormat; assert 'print' not in vars(m); "
        "assert not any('uuvlab' in getattr(v, '__module__', '') for v in vars(m).values() if isinstance(v, type))"
    )
    done = subprocess.run([sys.executable, "-c", "import sys; " + code, str(BIN)], capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
