"""Python guidance plugins: found by ``module:Class``, one fresh instance a run, and each
frame's call of its ``decide`` (:mod:`hexavoid.guidance.contract`), whose errors become
:class:`~hexavoid.guidance.contract.PluginError`.

A plugin is code, so it is given on the command line (``--plugin package.module:Class``) or
to the API (``simulate(scenario, plugin=...)``, ``run_campaign(..., plugin=...)``), never by
a scenario or a spec file, which stay data.
"""

from __future__ import annotations

import copy
import importlib
import math
import numbers
import re
from dataclasses import dataclass
from typing import Any

import numpy as np

from hexavoid.errors import UserError, elide
from hexavoid.guidance.contract import Decision, Mode, PluginError, View
from hexavoid.guidance.registry import names

__all__ = ["Plugin", "as_plugin", "load_plugin", "decide", "command_of", "when"]

_NAME = re.compile(r"^[A-Za-z][A-Za-z0-9_-]{0,63}$")


@dataclass(frozen=True)
class Plugin:
    """A plugin as runs and campaigns carry it (pickled to the workers): ``name``, the
    algorithm it flies as (its ``name`` attribute, else its class's name), and ``source``, the
    object given: a class (or any callable without ``decide``), called with no arguments
    for each run; or an instance, deep-copied for each run. Either way every run starts
    from the same plugin, so a row depends on no batch or worker."""

    name: str
    source: Any

    def instance(self) -> Any:
        """A fresh plugin object for one run; :class:`PluginError` when making it raises."""
        copied = hasattr(self.source, "decide") and not isinstance(self.source, type)
        try:
            made = copy.deepcopy(self.source) if copied else self.source()
        except Exception as err:
            how = "copying the instance" if copied else "making an instance"
            raise PluginError(f"{self.name}: {how} raised {type(err).__name__}: {err}") from err
        if not callable(getattr(made, "decide", None)):
            raise PluginError(f"{self.name}: {type(made).__name__} has no decide(view) method")
        return made


def as_plugin(obj: Any) -> Plugin:
    """``obj`` as a :class:`Plugin` (a Plugin, a class or an instance; see there)."""
    if isinstance(obj, Plugin):
        return obj
    cls = obj if isinstance(obj, type) else type(obj)
    name = getattr(obj, "name", None)
    name = name if isinstance(name, str) else cls.__name__
    if not _NAME.match(name):
        raise UserError(f"plugin name {elide(repr(name))}: a letter, then letters, digits, "
                        "'_' or '-' (64 at most)")  # fmt: skip
    if name in names():
        raise UserError(f"plugin name {name!r} is an algorithm's already; give the class a "
                        "name attribute of its own")  # fmt: skip
    return Plugin(name, obj)


def load_plugin(ref: str) -> Plugin:
    """The plugin ``package.module:Class`` (importable: installed or on ``PYTHONPATH``);
    :class:`UserError` naming what is missing."""
    module_name, colon, attr = ref.partition(":")
    if not colon or not module_name or not attr:
        raise UserError(f"--plugin {elide(ref)}: give it as package.module:Class")
    try:
        module = importlib.import_module(module_name)
    except Exception as err:
        raise UserError(f"--plugin {elide(ref)}: cannot import {elide(module_name)} "
                        f"({type(err).__name__}: {err})") from None  # fmt: skip
    obj: Any = module
    for part in attr.split("."):
        if not hasattr(obj, part):
            raise UserError(f"--plugin {elide(ref)}: {elide(module_name)} has no {elide(attr)}")
        obj = getattr(obj, part)
    return as_plugin(obj)


def _point(value: Any) -> np.ndarray | None:
    """``value`` as 3 finite floats (a C array), or None."""
    try:
        p = np.ascontiguousarray(value, dtype=np.float64)
    except (TypeError, ValueError):
        return None
    return p if p.shape == (3,) and bool(np.isfinite(p).all()) else None


def command_of(d: Any, name: str, where: str) -> tuple[int, np.ndarray, float]:
    """The :class:`~hexavoid.guidance.contract.Decision` ``d`` of the plugin ``name`` as the
    loop's command ``(mode, r_cmd_ned, psi_cmd)`` (psi NaN: hexavoid's yaw rule);
    :class:`PluginError` when it is no valid Decision (``where`` says when, for the message)."""
    if not isinstance(d, Decision):
        raise PluginError(f"{name}.decide returned {type(d).__name__}, not a Decision {where}")
    aim = _point(d.r_cmd_ned)
    if d.mode not in (Mode.GOAL, Mode.AVOID) or aim is None:
        got = f"mode {d.mode!r}, r_cmd_ned {elide(repr(d.r_cmd_ned))}"
        raise PluginError(f"{name}.decide: {got}: a Mode and 3 finite floats {where}")
    psi = d.psi_cmd_rad
    if psi is not None and not (isinstance(psi, numbers.Real) and not isinstance(psi, bool)
                                and math.isfinite(psi)):  # fmt: skip
        raise PluginError(f"{name}.decide: psi_cmd_rad {psi!r}: a finite float or None {where}")
    return int(d.mode), aim, math.nan if psi is None else float(psi)


def when(view: View) -> str:
    """The frame and time of ``view``, as error messages name them."""
    return f"(frame {view.frame}, t = {view.t_s:.2f} s)"


def decide(plugin: Plugin, obj: Any, view: View) -> tuple[int, np.ndarray, float]:
    """``obj.decide(view)`` (``obj`` an instance of ``plugin``) as the loop's command
    (:func:`command_of`); :class:`PluginError` with the plugin's own error when it raises."""
    try:
        d = obj.decide(view)
    except Exception as err:
        raise PluginError(f"{plugin.name}.decide raised {type(err).__name__}: {err} "
                          f"{when(view)}") from err  # fmt: skip
    return command_of(d, plugin.name, when(view))
