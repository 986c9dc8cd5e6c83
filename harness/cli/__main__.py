"""``python -m harness.cli``: the ``kanewt`` command line."""

import sys

from harness.cli import main

sys.exit(main())
