"""``python -m mgs_mj.cli``: the ``mgs-mj`` command."""

import sys

from mgs_mj.cli import main

sys.exit(main())
