"""``python -m shapeverify.cli``: the ``shapeverify`` script."""

from . import main

main()
