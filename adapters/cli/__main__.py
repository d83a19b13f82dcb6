"""``python -m adapters.cli``: the ``advice-gym`` command."""

import sys

from adapters.cli import main

sys.exit(main())
