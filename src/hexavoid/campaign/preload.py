"""Imported by the campaign's fork server (and only there; see :mod:`hexavoid.campaign.pool`):
every local worker then forks with the batch code imported and the compiled kernels loaded,
instead of each loading them, and on a cold cache they are compiled once, here."""

from __future__ import annotations

from hexavoid.campaign.batch import run_batch
from hexavoid.sim.warmup import warm_up

__all__ = ["run_batch"]

warm_up()
