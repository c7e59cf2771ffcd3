"""``python -m shiftnmf`` and the ``shiftnmf`` console script."""

import sys

from ._cli import main

__all__ = ["main"]

if __name__ == "__main__":
    sys.exit(main())
