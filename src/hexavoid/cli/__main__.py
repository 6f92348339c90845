"""``python -m hexavoid.cli``."""

import sys

from hexavoid.cli import main

sys.exit(main())
