"""``python -m mesocontact`` is the ``mesocontact`` command."""

from .cli import main

raise SystemExit(main())
