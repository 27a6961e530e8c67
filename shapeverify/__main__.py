"""``python -m shapeverify``: the same command line as the ``shapeverify`` script."""

from .cli import main

main()
