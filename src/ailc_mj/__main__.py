"""``python -m ailc_mj`` is ``ailc-mj``."""

import sys

from .cli import main

sys.exit(main())
