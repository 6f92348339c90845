"""The one exception type for a user's mistake: the CLI prints its message and exits 2."""

from __future__ import annotations

__all__ = ["UserError"]


class UserError(ValueError):
    """Bad input from a user (file, option, folder); the message is one line naming the field."""
