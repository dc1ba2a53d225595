import sys

from executive.sim.cli import main

sys.exit(main())
