"""hexavoid: reactive, LiDAR-based collision avoidance of a hexacopter against moving obstacles
(Park & Cho, Remote Sensing 12(6) 975, 2020), as a library.

The public names load when first used (PEP 562), so ``import hexavoid`` (and the command
line's ``--help``) imports neither numba nor pyarrow:

- :func:`load_scenario` (a TOML file or ``"sim1"``, ``"sim2"``, with ``--set``-style
  overrides) -> :class:`Scenario`; ``scenario.with_(**{"guidance.algorithm": "robust"})``
  changes fields and validates them as a file would be;
- :func:`simulate` (a :class:`Scenario`) -> :class:`SimResult` (``.summary``, ``.trace``,
  ``.exit_status``, ``.to_arrow()``, ``.plot(kind)`` -> a matplotlib figure);
- :func:`load_campaign_spec` and :func:`run_campaign` (a spec, ``n``, ``seed``, ``workers``,
  ``out``) -> :class:`CampaignResult`: the campaign's summary (a dict), ``.store``,
  ``.runs(columns)``.

SI units and NED frames throughout (``r_ned`` in m, ``v_ned`` in m/s, angles in rad unless
a name says ``_deg``).
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from hexavoid.campaign.runner import CampaignResult, run_campaign
    from hexavoid.campaign.spec import CampaignSpec, load_campaign_spec
    from hexavoid.sim.loop import simulate
    from hexavoid.sim.result import SimResult
    from hexavoid.sim.scenario import Scenario, load_scenario

__all__ = ["load_scenario", "Scenario", "simulate", "SimResult", "load_campaign_spec",
           "CampaignSpec", "run_campaign", "CampaignResult", "__version__"]  # fmt: skip

_WHERE = {
    "load_scenario": "hexavoid.sim.scenario", "Scenario": "hexavoid.sim.scenario",
    "simulate": "hexavoid.sim.loop", "SimResult": "hexavoid.sim.result",
    "load_campaign_spec": "hexavoid.campaign.spec", "CampaignSpec": "hexavoid.campaign.spec",
    "run_campaign": "hexavoid.campaign.runner", "CampaignResult": "hexavoid.campaign.runner",
}  # fmt: skip


def __getattr__(name: str) -> Any:
    if name == "__version__":
        from importlib.metadata import version

        return version("hexavoid")
    if name in _WHERE:
        value = getattr(importlib.import_module(_WHERE[name]), name)
        globals()[name] = value  # later reads skip this hook
        return value
    raise AttributeError(f"module 'hexavoid' has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted([*globals(), *__all__])
