import sys

from ..cli import main

sys.exit(main(["samples", *sys.argv[1:]]))
