"""``python3 -m ThreePlanesWorkbench``: the command line of SPEC.md section 3."""

import sys

from ThreePlanesWorkbench.cli import main

sys.exit(main())
