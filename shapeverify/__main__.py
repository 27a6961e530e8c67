"""``python -m shapeverify``: the same command line as the ``shapeverify`` script."""

from ._entry import main

main()
