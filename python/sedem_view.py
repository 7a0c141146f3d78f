#!/usr/bin/python3
"""`sedem view DIR`: writes DIR/view.html (see python/sedem/view.py); run by the sedem binary from beside it."""
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))  # the package sedem beside this script

import sedem.view  # noqa: E402

if __name__ == "__main__":
    sys.exit(sedem.view.main())
