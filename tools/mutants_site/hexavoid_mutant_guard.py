"""pytest plugin of tools/mutants.py (``-p hexavoid_mutant_guard``): after collection, every
hexavoid module loaded must come from the mutated copy's ``src`` (``HEXAVOID_MUTANT_SRC``);
otherwise the run stops with exit status 4, which the script reports as an error."""

from __future__ import annotations

import os
import sys

import pytest


def outside() -> list[str]:
    """The hexavoid package portions and module files loaded from outside the copy."""
    src = os.path.realpath(os.environ["HEXAVOID_MUTANT_SRC"]) + os.sep
    import hexavoid

    bad = [p for p in hexavoid.__path__ if not os.path.realpath(p).startswith(src)]
    for name, mod in list(sys.modules.items()):
        f = getattr(mod, "__file__", None)
        if (name == "hexavoid" or name.startswith("hexavoid.")) and f:
            if not os.path.realpath(f).startswith(src):
                bad.append(f)
    return bad


def pytest_collection_finish(session: pytest.Session) -> None:
    bad = outside()
    if bad:
        pytest.exit(f"mutant guard: hexavoid imported from outside the copy: {bad[0]}", 4)
