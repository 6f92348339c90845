"""The one exception type for a user's mistake: the CLI prints its message and exits 2; and
:func:`elide`, which keeps a message that quotes a user's input short."""

from __future__ import annotations

__all__ = ["UserError", "elide"]


class UserError(ValueError):
    """Bad input from a user (file, option, folder); the message is one line naming the field."""


def elide(text: str, head: int = 60, tail: int = 20) -> str:
    """``text`` when it is at most ``head + tail + 1`` characters long, else its first ``head``
    and last ``tail`` characters with "…" between."""
    if len(text) <= head + tail + 1:
        return text
    return f"{text[:head]}…{text[-tail:]}"
