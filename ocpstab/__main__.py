"""``python -m ocpstab``."""

import sys

from .cli import main

sys.exit(main())
