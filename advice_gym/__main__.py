"""``python -m advice_gym``: the ``advice-gym`` command (see `adapters.cli`)."""

import sys
from importlib import import_module

# the command line sits in the layer above this package: imported by name, at run time only
sys.exit(import_module("adapters.cli").main())
