"""Scenario files: TOML -> a validated, frozen :class:`Scenario` (SI units, NED).

Files are data: parsed by ``tomllib`` and checked field by field, never evaluated. Unknown
keys, wrong types, wrong vector lengths, NaN and infinities, and a run beyond the limits of
:mod:`hexavoid.sim.budget` are refused with :class:`ScenarioError`, whose message names the
field.
"""

from __future__ import annotations

import tomllib
from importlib import resources
from pathlib import Path
from typing import Any, TypeVar

from pydantic import Field, ValidationError, field_validator, model_validator

from hexavoid.errors import UserError, elide
from hexavoid.estimation.tracker import TrackerParams
from hexavoid.guidance.options import GuidanceParams
from hexavoid.params import ControllerParams, EstimatorParams, LidarParams, VehicleParams
from hexavoid.perception.params import PerceptionParams
from hexavoid.sim.budget import check_obstacle_count, check_scenario
from hexavoid.validation import (
    Model,
    Name,
    PositiveFloat,
    Vec3,
    format_validation_error,
    whole_steps,
)

__all__ = [
    "Scenario",
    "UavConfig",
    "ObstacleConfig",
    "ScenarioError",
    "load_scenario",
    "builtin_path",
    "parse_toml",
    "apply_overrides",
    "load_model",
    "BUILTINS",
    "DEFAULT_POINT_SPACING_M",
]

BUILTINS = ("sim1", "sim2")
DEFAULT_POINT_SPACING_M = 0.1  # of an obstacle's surface points (OPEN-POINTS 8)
_TOO_DEEP = "arrays or tables nested too deeply"  # tomllib's RecursionError
M = TypeVar("M", bound=Model)


class ScenarioError(UserError):
    """A user's scenario or option is wrong; the message is one line naming the field."""


class UavConfig(Model):
    position_ned_m: Vec3 = (0.0, 0.0, -3.0)
    goal_ned_m: Vec3 = (0.0, 0.0, -3.0)
    yaw_deg: float = Field(default=0.0, ge=-180.0, le=180.0)


class ObstacleConfig(Model):
    radius_m: PositiveFloat
    position_ned_m: Vec3
    velocity_ned_mps: Vec3 = (0.0, 0.0, 0.0)
    acceleration_ned_mps2: Vec3 = (0.0, 0.0, 0.0)
    point_spacing_m: PositiveFloat = DEFAULT_POINT_SPACING_M


class Scenario(Model):
    name: Name = "scenario"
    duration_s: PositiveFloat
    uav: UavConfig = UavConfig()
    # any number up to budget.MAX_OBSTACLES; the trace's obs_* columns are the first one's
    obstacles: list[ObstacleConfig] = Field(default_factory=list)
    vehicle: VehicleParams = VehicleParams()
    controller: ControllerParams = ControllerParams()
    lidar: LidarParams = LidarParams()
    estimator: EstimatorParams = EstimatorParams()
    guidance: GuidanceParams = GuidanceParams()
    perception: PerceptionParams = PerceptionParams()  # clusters (issue 16)
    tracker: TrackerParams = TrackerParams()  # the multi-target tracker (issue 16)

    @field_validator("obstacles", mode="before")
    @classmethod
    def _not_too_many(cls, value: Any) -> Any:
        if isinstance(value, list):  # before each is validated: a huge count is refused fast
            check_obstacle_count(len(value), "obstacles")
        return value

    @model_validator(mode="after")
    def _rates_nest(self) -> Scenario:
        self.steps_per_frame  # noqa: B018 - raises ValueError when the rates do not nest
        return self

    @model_validator(mode="after")
    def _within_limits(self) -> Scenario:
        check_scenario(self, DEFAULT_POINT_SPACING_M)  # ValueError beyond a documented limit
        return self

    def with_(self, **changes: Any) -> Scenario:
        """A copy with ``changes`` made and validated as a scenario file's fields are. Keys are
        dotted field paths, list items by index: ``sc.with_(duration_s=5.0)``,
        ``sc.with_(**{"guidance.algorithm": "baseline", "obstacles.0.radius_m": 1.5})``.
        Raises :class:`ScenarioError` (one line naming the field) for an unknown field or a
        bad value, as ``--set`` does."""
        data = self.model_dump()
        for key, value in changes.items():
            node: Any = data
            parts = key.split(".")
            for depth, part in enumerate(parts):
                if isinstance(node, list):
                    if not (part.isdecimal() and int(part) < len(node)):
                        raise ScenarioError(f"{key}: no element {part!r}")
                    index: Any = int(part)
                elif isinstance(node, dict) and part in node:
                    index = part
                else:
                    raise ScenarioError(f"{key}: no such field {part!r}")
                if depth == len(parts) - 1:
                    node[index] = value
                else:
                    node = node[index]
        try:
            return Scenario.model_validate(data)
        except ValidationError as err:
            raise ScenarioError(format_validation_error(err)) from None

    @property
    def steps_per_frame(self) -> int:
        """100 Hz steps per LiDAR frame."""
        return whole_steps(self.lidar.period_s, self.controller.dt_s, "lidar.period_s",
                           "controller.dt_s")  # fmt: skip

    @property
    def n_steps(self) -> int:
        """Number of 100 Hz steps, a whole number of LiDAR frames covering ``duration_s``."""
        spf = self.steps_per_frame
        return -(-round(self.duration_s / self.controller.dt_s) // spf) * spf


def builtin_path(name: str) -> Path:
    """Path of a scenario shipped with the package, by name (``sim1``, ``sim2``, ``sim3``)."""
    return Path(str(resources.files("hexavoid") / "scenarios" / "paper" / f"{name}.toml"))


def parse_toml(source: str | Path, builtins: tuple[str, ...]) -> tuple[dict[str, Any], str]:
    """Raw TOML table of a file or built-in name, and the label to use in messages."""
    if isinstance(source, str) and source in builtins:
        path = builtin_path(source)
    else:
        path = Path(source)
        if not path.is_file():
            raise ScenarioError(
                f"{source}: no such file, and not a built-in name "
                f"(built-ins: {', '.join(builtins)})"
            )
    try:
        return tomllib.loads(path.read_text(encoding="utf-8")), path.name
    except tomllib.TOMLDecodeError as err:
        raise ScenarioError(f"{path.name}: not valid TOML: {err}") from None
    except RecursionError:
        raise ScenarioError(f"{path.name}: not valid TOML: {_TOO_DEEP}") from None
    except (OSError, UnicodeDecodeError) as err:
        raise ScenarioError(f"{path.name}: cannot be read: {err}") from None


def _parse_value(key: str, text: str) -> Any:
    """The VALUE of ``--set KEY=VALUE`` (see :func:`apply_overrides`)."""
    if "\n" in text or "\r" in text:
        raise ScenarioError(f"--set {key}: the value holds a newline")
    try:
        return tomllib.loads(f"v = {text}")["v"]
    except tomllib.TOMLDecodeError:
        return text  # a bare word such as `baseline` is a string
    except RecursionError:
        raise ScenarioError(f"--set {key}: {_TOO_DEEP}") from None


def apply_overrides(raw: dict[str, Any], model: type[Model], sets: list[str]) -> dict[str, Any]:
    """Apply ``--set KEY=VALUE`` overrides to a raw table; KEY must name a field of ``model``.

    VALUE is read as a TOML value (``2.5``, ``[1, 2, 3]``, ``true``), or else as a string.
    """
    for item in sets:
        key, sep, text = item.partition("=")
        if not sep or not key.strip():
            raise ScenarioError(f"--set {elide(repr(item))}: expected KEY=VALUE")
        parts = key.strip().split(".")
        key = elide(key)
        node: Any = raw
        cls: Any = model
        for depth, part in enumerate(parts):
            last = depth == len(parts) - 1
            if isinstance(node, list):
                if not part.isdecimal() or int(part) >= len(node):
                    raise ScenarioError(f"--set {key}: no element {elide(part)!r}")
                idx: Any = int(part)
            else:
                fields = getattr(cls, "model_fields", None)
                if fields is None or part not in fields:
                    raise ScenarioError(f"--set {key}: no such field {elide(part)!r}")
                if not isinstance(node, dict):
                    raise ScenarioError(f"--set {key}: {'.'.join(parts[:depth])} is not a table")
                idx = part
                ann = fields[part].annotation
                cls = _model_in(ann)
            if last:
                node[idx] = _parse_value(key, text)
            else:
                if isinstance(node, dict) and idx not in node:
                    node[idx] = {} if cls is not None else node.get(idx)
                node = node[idx]
    return raw


def _model_in(annotation: Any) -> Any:
    """The Model class inside an annotation (``X`` or ``list[X]``), else None."""
    if isinstance(annotation, type) and issubclass(annotation, Model):
        return annotation
    for arg in getattr(annotation, "__args__", ()):
        found = _model_in(arg)
        if found is not None:
            return found
    return None


def load_model(
    model: type[M], source: str | Path, builtins: tuple[str, ...], sets: list[str] | None
) -> M:
    """A validated ``model`` from a TOML file or built-in name, with ``--set`` overrides."""
    raw, label = parse_toml(source, builtins)
    raw = apply_overrides(raw, model, sets or [])
    try:
        return model.model_validate(raw)
    except ValidationError as err:
        raise ScenarioError(format_validation_error(err, prefix=f"{label}: ")) from None


def load_scenario(source: str | Path, sets: list[str] | None = None) -> Scenario:
    """A validated scenario from a TOML file or built-in name, with ``--set`` overrides."""
    return load_model(Scenario, source, BUILTINS, sets)
