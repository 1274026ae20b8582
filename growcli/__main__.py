"""``python -m growcli`` is the ``growcli`` command."""

import sys

from growcli.cli import main

sys.exit(main())
