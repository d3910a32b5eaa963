"""``python -m ambctl``: the same as the ``ambctl`` command."""

from .cli import main

main()
