import sys

from delta_sim.cli import entry

sys.exit(entry())
