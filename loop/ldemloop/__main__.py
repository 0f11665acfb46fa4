"""`python3 -m ldemloop DATASET_DIR --ldem LDEM --out DIR ...`: the loop's command line (cli.py)."""
import sys

from .cli import main

sys.exit(main())
