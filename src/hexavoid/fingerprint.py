"""The fingerprint of this installation's code: a SHA-256 of hexavoid's sources and built-in
scenarios. Campaign rows written by other code are not resumed (:mod:`hexavoid.campaign.store`),
and compiled kernels are cached in a folder of their own for each fingerprint
(:mod:`hexavoid.jit`), so no kernel compiled from other sources is ever loaded."""

from __future__ import annotations

import functools
import hashlib
from pathlib import Path

__all__ = ["code_fingerprint"]


@functools.cache
def code_fingerprint() -> str:
    """SHA-256 (hex) of every ``.py`` and ``.toml`` file of the package, with its path."""
    root = Path(__file__).resolve().parent
    digest = hashlib.sha256()
    for path in sorted([*root.rglob("*.py"), *root.rglob("*.toml")]):
        digest.update(path.relative_to(root).as_posix().encode() + b"\0" + path.read_bytes())
    return digest.hexdigest()
