"""Campaign spec files: TOML -> a validated, frozen :class:`CampaignSpec`.

A campaign is a base scenario (the ``[base]`` table, with the same keys as a scenario file but
no ``[[obstacles]]``: the obstacle is drawn), the distributions of eqs 26-29 (``[draw]``) or a
table of encounters to fly (``[encounters]``, :mod:`hexavoid.campaign.encounters`), the
algorithms to compare on the same encounters, the default size and seed. Like scenario files,
specs are data: unknown keys, wrong types, NaN and infinities, and a campaign whose largest
obstacle would take a run beyond the limits of :mod:`hexavoid.sim.budget`, are refused with a
one-line :class:`ScenarioError` naming the field.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any, Literal

import numpy as np
from pydantic import (
    Field,
    SerializerFunctionWrapHandler,
    ValidationError,
    model_serializer,
    model_validator,
)

from hexavoid.campaign.encounters import MAX_ENCOUNTERS, EncounterTable, read_encounter_table
from hexavoid.errors import elide
from hexavoid.guidance.options import AlgorithmName
from hexavoid.guidance.registry import PROPOSED
from hexavoid.sim.budget import MAX_OBSTACLES, check_drawn_obstacle, check_table_encounter
from hexavoid.sim.scenario import (
    DEFAULT_POINT_SPACING_M,
    Scenario,
    ScenarioError,
    apply_overrides,
    parse_toml,
)
from hexavoid.validation import (
    Model,
    Name,
    NonNegFloat,
    PositiveFloat,
    format_validation_error,
    whole_steps,
)
from hexavoid.world.obstacles import surface_point_count

__all__ = ["Uniform", "IntRange", "DrawSpec", "EncountersSpec", "CampaignSpec",
           "load_campaign_spec", "CAMPAIGN_BUILTINS", "MAX_SCENARIOS", "MAX_SEED"]  # fmt: skip

CAMPAIGN_BUILTINS = ("sim3",)
MAX_SCENARIOS = 10**8  # n_scenarios (the paper's: 500)
MAX_SEED = 2**63 - 1  # seed, from 0
_NOT_BOTH = "give [draw] (the paper's generator) or [encounters] (a table), not both"


class Uniform(Model):
    """A continuous uniform distribution on ``[low, high]``."""

    low: float
    high: float

    @model_validator(mode="after")
    def _ordered(self) -> Uniform:
        if self.high < self.low:
            raise ValueError(f"high ({self.high}) must be >= low ({self.low})")
        return self


class IntRange(Uniform):
    """A uniform distribution on the integers ``low`` to ``high``, both included."""

    low: int
    high: int


_ONE_OBSTACLE = IntRange(low=1, high=1)


class DrawSpec(Model):
    """The ``[draw]`` table: the generator of Section 6.3 (eqs 26-29) and its exclusions."""

    impact_distance_m: Uniform = Uniform(low=0.0, high=25.0)  # l_p, along start -> goal
    avg_speed_mps: PositiveFloat = 3.5  # v_avg of eq 26
    min_time_to_go_s: NonNegFloat = 2.0  # draws with t_go <= this are excluded
    speed_mps: Uniform = Uniform(low=2.0, high=6.0)  # v_o
    accel_mps2: Uniform = Uniform(low=0.0, high=2.0)  # a_o
    theta_deg: Uniform = Uniform(low=0.0, high=180.0)  # theta_p of eq 28
    varphi_deg: Uniform = Uniform(low=0.0, high=360.0)  # varphi_p of eq 28
    radius_m: Uniform = Uniform(low=1.0, high=3.0)
    # OPEN-POINTS 22, "approaching from the direction outside the FoV":
    #   "approach": the obstacle's start, seen from the impact point by a UAV with its initial
    #     attitude, lies outside the LiDAR pyramid (H x V, unbounded range);
    #   "start_bearing": the same test seen from the UAV's start instead of the impact point;
    #   "none": no FoV exclusion.
    fov_exclusion: Literal["approach", "start_bearing", "none"] = "approach"
    # OPEN-POINTS 22, "500 scenarios": "kept" = N scenarios survive the exclusions (rejected
    # draws are redrawn and counted); "drawn" = N draws, the excluded ones are not simulated.
    count: Literal["kept", "drawn"] = "kept"
    # obstacles an encounter (issue 16), each drawn as above with its own impact point, the
    # count drawn after the first obstacle: {1, 1} draws the paper's encounters exactly
    n_obstacles: IntRange = _ONE_OBSTACLE

    @model_serializer(mode="wrap")
    def _dump(self, handler: SerializerFunctionWrapHandler) -> dict[str, Any]:
        """``n_obstacles`` only when not 1: the manifests of one obstacle stay as they were."""
        data: dict[str, Any] = handler(self)
        if self.n_obstacles == _ONE_OBSTACLE:
            data.pop("n_obstacles", None)
        return data

    @model_validator(mode="after")
    def _counted(self) -> DrawSpec:
        n = self.n_obstacles
        if n.low < 1:
            raise ValueError(f"n_obstacles.low must be >= 1, got {n.low}")
        if n.high > MAX_OBSTACLES:
            raise ValueError(f"n_obstacles.high: {n.high} is more than {MAX_OBSTACLES} (the "
                             "limit of obstacles a run: hexavoid.sim.budget)")  # fmt: skip
        return self

    @model_validator(mode="after")
    def _positive(self) -> DrawSpec:
        for name in ("impact_distance_m", "speed_mps", "accel_mps2"):
            if getattr(self, name).low < 0.0:
                raise ValueError(f"{name}.low must be >= 0, got {getattr(self, name).low}")
        if self.radius_m.low <= 0.0:
            raise ValueError(f"radius_m.low must be > 0, got {self.radius_m.low}")
        return self


class EncountersSpec(Model):
    """The ``[encounters]`` table: the encounters are the rows of ``file``, flown in order.

    A spec file gives ``file`` only; :func:`load_campaign_spec` reads and validates the table
    and puts it in ``table``, with its ``sha256`` and size, which the manifest keeps (the rows
    are not dumped). A spec read back from a manifest has no ``table``: it can be summarised
    and plotted, not flown."""

    file: str = Field(min_length=1)  # as the spec gives it
    sha256: str = Field(pattern=r"^[0-9a-f]{64}$")  # of the file's bytes
    n_encounters: int = Field(ge=1, le=MAX_ENCOUNTERS)
    table: EncounterTable | None = Field(default=None, exclude=True)

    @model_validator(mode="before")
    @classmethod
    def _from_table(cls, data: Any) -> Any:
        table = data.get("table") if isinstance(data, dict) else None
        if isinstance(table, EncounterTable):
            data = {"sha256": table.sha256, "n_encounters": len(table), **data}
        elif isinstance(data, dict) and "sha256" not in data:
            raise ValueError("file: the table was not read (load the spec with "
                             "hexavoid.campaign.spec.load_campaign_spec)")  # fmt: skip
        return data

    @model_validator(mode="after")
    def _matches(self) -> EncountersSpec:
        t = self.table
        if t is not None and (t.sha256, len(t)) != (self.sha256, self.n_encounters):
            raise ValueError("sha256: not the table's")
        return self


def _table_size(enc: Any) -> int | None:
    """The encounters in ``[encounters]`` as given to :class:`CampaignSpec` (None: not known,
    the model refuses it)."""
    if isinstance(enc, EncountersSpec):
        return enc.n_encounters
    table = enc.get("table") if isinstance(enc, dict) else None
    if isinstance(table, EncounterTable):
        return len(table)
    n = enc.get("n_encounters") if isinstance(enc, dict) else None
    return n if isinstance(n, int) and not isinstance(n, bool) else None


class CampaignSpec(Model):
    """A whole campaign file. ``algorithms[0]`` is the primary one of the summary. Exactly one
    of ``draw`` (the default) and ``encounters`` is set."""

    name: Name = "campaign"
    # default of --n; with [encounters], the table's size
    n_scenarios: int = Field(default=500, ge=1, le=MAX_SCENARIOS)
    seed: int = Field(default=0, ge=0, le=MAX_SEED)  # default of --seed
    algorithms: list[AlgorithmName] = Field(default=[PROPOSED], min_length=1)
    series_period_s: PositiveFloat = 0.1  # period of the stored separation-vs-time series
    bound: bool = False  # each encounter's avoidability bound in its rows (campaign.bound)
    # the name of the Python plugin flown beside ``algorithms`` (docs/plugins.md): set by
    # run_campaign(plugin=...) / --plugin, never by a file (a file that names code is code)
    plugin: Name | None = None
    base: Scenario
    draw: DrawSpec | None = None  # DrawSpec() unless [encounters] is given
    encounters: EncountersSpec | None = None

    @model_validator(mode="before")
    @classmethod
    def _draw_or_table(cls, data: Any) -> Any:
        if not isinstance(data, dict):
            return data
        table = data.get("encounters")
        if table is None:
            return data if data.get("draw") is not None else {**data, "draw": DrawSpec()}
        if "draw" in data:
            raise ValueError(f"draw: {_NOT_BOTH}")
        n = _table_size(table)
        if "n_scenarios" not in data and n is not None:  # every encounter of the table
            data = {**data, "n_scenarios": n}
        return data

    @model_serializer(mode="wrap")
    def _dump(self, handler: SerializerFunctionWrapHandler) -> dict[str, Any]:
        """As a spec file gives it: ``draw`` or ``encounters``, not the other (None); ``bound``
        only when set (so the manifests of campaigns without it are as before it existed)."""
        data: dict[str, Any] = handler(self)
        data.pop("draw" if self.encounters is not None else "encounters", None)
        for key in ("bound", "plugin"):  # only when set: older manifests stay as they were
            if not getattr(self, key):
                data.pop(key, None)
        return data

    @model_validator(mode="before")
    @classmethod
    def _algorithm_at_top(cls, data: Any) -> Any:
        base = data.get("base") if isinstance(data, dict) else None
        guidance = base.get("guidance") if isinstance(base, dict) else None
        if isinstance(guidance, dict) and "algorithm" in guidance:
            raise ValueError(
                "base.guidance.algorithm: not allowed in a campaign; list them at the top level "
                "(algorithms = [...])"
            )
        return data

    @model_validator(mode="after")
    def _consistent(self) -> CampaignSpec:
        if len(set(self.flown)) != len(self.flown):
            raise ValueError(f"algorithms: listed twice in {self.flown}")
        if self.base.obstacles:
            raise ValueError("base.obstacles: not allowed in a campaign; the obstacle is drawn")
        self.series_stride  # noqa: B018 - raises ValueError when the periods do not nest
        start, goal = self.base.uav.position_ned_m, self.base.uav.goal_ned_m
        if self.draw is not None:
            if math.dist(start, goal) == 0.0:  # a hovering UAV has no path to put r_p on
                raise ValueError(
                    f"base.uav.goal_ned_m: must differ from the start {start}: the paper's "
                    "generator (eqs 26-29) puts the impact point on the path; fly a hovering "
                    "UAV with an [encounters] table"
                )
            # the drawn obstacles have the default point spacing
            check_drawn_obstacle(self.base, self.draw.radius_m.high, DEFAULT_POINT_SPACING_M,
                                 count=self.draw.n_obstacles.high)  # fmt: skip
        elif self.encounters is None:
            raise ValueError("draw: give [draw] (the paper's generator) or [encounters]")
        else:
            self._check_table(self.encounters)
        return self

    def _check_table(self, enc: EncountersSpec) -> None:
        if self.n_scenarios > enc.n_encounters:
            raise ValueError(f"n_scenarios: {self.n_scenarios} is more than the "
                             f"{enc.n_encounters} encounters of {elide(enc.file)}")  # fmt: skip
        if enc.table is not None:  # the encounter of most surface points (default spacing)
            t = enc.table
            radii = t.values[:, 0]
            points = np.array([surface_point_count(r, DEFAULT_POINT_SPACING_M) for r in radii])
            e = int(np.add.reduceat(points, t.starts[:-1]).argmax())
            a, b = int(t.starts[e]), int(t.starts[e + 1])
            check_table_encounter(self.base, radii[a:b].tolist(),
                                  [f"{t.label} row {r + 1}, column radius_m" for r in range(a, b)],
                                  DEFAULT_POINT_SPACING_M)  # fmt: skip

    @property
    def flown(self) -> list[str]:
        """The algorithms the rows hold, in order: ``algorithms``, then the plugin's name."""
        return [*self.algorithms, *([self.plugin] if self.plugin else [])]

    @property
    def series_stride(self) -> int:
        """Number of 100 Hz trace steps between two stored separation samples."""
        return whole_steps(self.series_period_s, self.base.controller.dt_s, "series_period_s",
                           "base.controller.dt_s")  # fmt: skip


def _read_table(raw: dict[str, Any], source: str | Path, label: str) -> dict[str, Any]:
    """``raw`` with its ``[encounters]`` table read (relative to the spec file's folder, or to
    the current directory for a built-in spec) and validated, once, here."""
    enc = raw.get("encounters")
    if not isinstance(enc, dict):
        return raw  # absent, or refused by the model, naming the field
    for key in enc:
        if key != "file":
            raise ScenarioError(f"{label}: encounters.{elide(key)}: unknown key")
    if not isinstance(enc.get("file"), str):
        got = "required field is missing" if "file" not in enc else (
            f"expected a path (a string), got {elide(repr(enc['file']))}")  # fmt: skip
        raise ScenarioError(f"{label}: encounters.file: {got}")
    if "draw" in raw:
        raise ScenarioError(f"{label}: draw: {_NOT_BOTH}")
    name: str = enc["file"]
    path = Path(name)
    if not path.is_absolute() and not (isinstance(source, str) and source in CAMPAIGN_BUILTINS):
        path = Path(source).parent / path
    table = read_encounter_table(path, elide(name))
    return {**raw, "encounters": {"file": name, "table": table}}


def load_campaign_spec(source: str | Path, sets: list[str] | None = None) -> CampaignSpec:
    """A validated campaign spec from a TOML file or built-in name (``sim3``), with ``--set``;
    its encounter table, if any, read and validated (:mod:`hexavoid.campaign.encounters`).
    ``--set encounters.file=...`` on a spec that draws replaces its ``[draw]`` and its
    ``n_scenarios`` (unless ``--set`` gives them too: then both are refused)."""
    raw, label = parse_toml(source, CAMPAIGN_BUILTINS)
    set_keys = {item.partition("=")[0].strip().split(".")[0] for item in sets or []}
    if "encounters" in set_keys and "encounters" not in raw and "draw" not in set_keys:
        # a table given by --set replaces the file's generator, and the size meant for it
        raw.pop("draw", None)
        if "n_scenarios" not in set_keys:
            raw.pop("n_scenarios", None)
    raw = _read_table(apply_overrides(raw, CampaignSpec, sets or []), source, label)
    if "plugin" in raw:
        raise ScenarioError(f"{label}: plugin: a spec file names no code; give the plugin on "
                            "the command line (--plugin package.module:Class)")  # fmt: skip
    try:
        return CampaignSpec.model_validate(raw)
    except ValidationError as err:
        raise ScenarioError(format_validation_error(err, prefix=f"{label}: ")) from None
