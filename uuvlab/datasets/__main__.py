"""``python -m uuvlab.datasets [ROOT]``: regenerate the sample datasets (``make datasets``)."""

from __future__ import annotations

import sys

from .generate import main

if __name__ == "__main__":
    sys.exit(main())
