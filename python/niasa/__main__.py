"""``python -m niasa``: the same as the ``niasa`` command."""

from niasa.cli import main

raise SystemExit(main())
