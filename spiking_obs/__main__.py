"""``python -m spiking_obs`` — the same as the ``spiking-obs`` command."""

import sys

from spiking_obs.runner.cli import main

sys.exit(main())
