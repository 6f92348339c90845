"""Monte Carlo campaigns (Section 6.3 and beyond): spec, generator, batches, store, runner.

The entry point is :func:`hexavoid.campaign.runner.run_campaign`.
"""

__all__: list[str] = []
