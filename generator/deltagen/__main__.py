"""``python -m deltagen`` is the ``deltagen`` command."""

import sys

from .cli import main

sys.exit(main())
