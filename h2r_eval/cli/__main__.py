"""``python -m h2r_eval.cli`` is ``h2r-eval``."""

import sys

from h2r_eval.cli import main

sys.exit(main())
