"""``python -m flc_blocks reproduce --out results/``, as `flc_blocks.cli`."""

import sys

from .cli import main

if __name__ == "__main__":
    sys.exit(main())
