"""``python -m hexavoid.cli``."""

from hexavoid.cli import entry

entry()
