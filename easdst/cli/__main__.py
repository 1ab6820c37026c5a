"""``python -m easdst.cli``: the same as the ``easdst`` command."""

from easdst.cli import main

main()
