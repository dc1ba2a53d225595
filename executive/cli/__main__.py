"""python -m executive.cli: the same as bt-exec."""

import sys

from executive.cli.main import main

sys.exit(main())
