"""Put on PYTHONPATH by tools/mutants.py for the processes of a mutant's run: drops the
original tree's ``src`` (the editable install's ``.pth`` entry, named by
``HEXAVOID_MUTANT_DROP``) from ``sys.path``, so that only the mutated copy's hexavoid can be
imported (hexavoid is a namespace package: both portions would otherwise merge), then runs
any ``sitecustomize`` this one shadows."""

import importlib.machinery
import importlib.util
import os
import sys

_drop = {os.path.realpath(p) for p in os.environ.get("HEXAVOID_MUTANT_DROP", "").split(os.pathsep)
         if p}  # fmt: skip
sys.path[:] = [p for p in sys.path if os.path.realpath(p or ".") not in _drop]
_here = os.path.dirname(os.path.abspath(__file__))
_spec = importlib.machinery.PathFinder.find_spec(
    "sitecustomize", [p for p in sys.path if os.path.realpath(p or ".") != _here]
)
if _spec is not None and _spec.loader is not None:
    _spec.loader.exec_module(importlib.util.module_from_spec(_spec))
