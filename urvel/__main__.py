"""``python -m urvel``: the same command line as ``urvel``."""

from urvel.cli import main

main()
