#!/usr/bin/python3
"""The loop's command line as a script (what `ldem loop` runs): the same as `python3 -m ldemloop` (ldemloop/cli.py).

    /usr/bin/python3 loop/ldem_loop.py DATASET_DIR --ldem PATH_TO_LDEM --out OUT_DIR [--jobs 2] ...

Run as a script, its folder loop/ is the first entry of the module path, so the package ldemloop next to it is
imported without any installation.
"""

import sys

from ldemloop.cli import main

if __name__ == "__main__":
    sys.exit(main())
