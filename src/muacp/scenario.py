"""Scenarios as YAML files, loaded strictly into :class:`muacp.config.Scenario`.

The file is read with PyYAML's safe loader, taught YAML 1.2's core schema for plain
scalars, as JSON reads them: ``true`` / ``false`` are the only booleans (``on``, ``off``,
``yes``, ``no`` are strings, so a key ``on:`` is the key ``"on"``), integers are decimal
without a leading zero (``0x14``, ``010``, ``0o10``, ``1_000`` and the sexagesimal ``1:00``
are strings, refused where a number is meant), ``1e6`` and ``1.0e-6`` are floats, and a
date is a string.
Every mapping must only use the fields of the dataclass it becomes; unknown keys, wrong
types and bad values raise :class:`ScenarioError`, a one-line message that names the
offending field, e.g. ``vehicles[2].lane: must be a lane index in [0, 2], got 5``.

Hostile input is refused before it costs much: files above :data:`MAX_BYTES`, a key given
twice in one mapping, nesting deeper than :data:`MAX_DEPTH`, and documents of more than
:data:`MAX_NODES` nodes once every alias is expanded (a "billion laughs" alias bomb), or
with an alias inside the node it names. Messages show a value as at most 80 characters.

A ``str`` source that is a bundled scenario's name is that bundled scenario, whatever the
working directory holds; anything else (``./lane_change_3``, ``my.yaml``, a
:class:`~pathlib.Path`) is a file path.

The reading itself (the loader, its limits, the bundled scenarios) is
:mod:`muacp.yaml_reader`; its names can be imported from here too.
"""

from __future__ import annotations

import copy
import dataclasses
import re
import types
import typing
from pathlib import Path
from typing import Any

import yaml

from muacp.config import (
    MAX_VEHICLES,
    ReplaySettings,
    Scenario,
    TrafficSettings,
    VehicleSpec,
    formation_slots,
)
from muacp.errors import ScenarioError as ScenarioError  # re-exported
from muacp.models.checks import short_repr
from muacp.models.driver import Spread
from muacp.models.network import SumoNetwork
from muacp.uncertainty.faults import FaultSettings
from muacp.uncertainty.settings import Schedule, SensorFailures
from muacp.yaml_reader import BUNDLED_PACKAGE as BUNDLED_PACKAGE
from muacp.yaml_reader import MAX_BYTES as MAX_BYTES
from muacp.yaml_reader import MAX_DEPTH as MAX_DEPTH
from muacp.yaml_reader import MAX_NODES as MAX_NODES
from muacp.yaml_reader import (
    _clip,
    _load,
    read_yaml,
)
from muacp.yaml_reader import bundled_names as bundled_names
from muacp.yaml_reader import parse_yaml as parse_yaml

_TRAFFIC_2D = (
    "density",
    "extent",
    "speed_offset",
    "trucks",
    "driver",
    "min_start_gap",
    "start_headway",
)
"""The ``traffic`` fields of the 2D simulator's human-driven cars."""


def _float(value: Any, path: str) -> float:
    """``float(value)`` of a number; an int too large for a float is refused by name."""
    try:
        return float(value)
    except OverflowError:
        raise ScenarioError(f"{path}: must be a finite number, got {short_repr(value)}") from None


def _schedule(value: Any, path: str) -> Schedule:
    """A number, or a list of ``[time_s, value]`` pairs."""
    try:
        if isinstance(value, int | float) and not isinstance(value, bool):
            return Schedule.constant(_float(value, path))
        if isinstance(value, list) and all(
            isinstance(p, list)
            and len(p) == 2
            and all(isinstance(x, int | float) and not isinstance(x, bool) for x in p)
            for p in value
        ):
            return Schedule(tuple((_float(t, path), _float(v, path)) for t, v in value))
    except ScenarioError:
        raise
    except ValueError as exc:
        raise ScenarioError(f"{path}: {exc}") from None
    raise ScenarioError(
        f"{path}: must be a number or a list of [time_s, value] pairs, got {short_repr(value)}"
    )


def _spread(value: Any, path: str) -> Spread:
    """A number (fixed) or ``[low, high]`` (uniform)."""
    numbers = value if isinstance(value, list) else [value, value]
    if len(numbers) != 2 or any(
        isinstance(x, bool) or not isinstance(x, int | float) for x in numbers
    ):
        raise ScenarioError(f"{path}: must be a number or [low, high], got {short_repr(value)}")
    try:
        return Spread(_float(numbers[0], path), _float(numbers[1], path))
    except ValueError as exc:
        raise ScenarioError(f"{path}: {exc}") from None


def _key(key: Any) -> str:
    """A mapping key as a message shows it."""
    plain = isinstance(key, str) and len(key) <= 64 and key.isprintable() and key.strip() == key
    return key if plain and key else short_repr(key)


def _convert(value: Any, hint: Any, path: str) -> Any:
    """Convert a YAML value to the annotated type, checking it on the way."""
    origin = typing.get_origin(hint)
    if origin in (typing.Union, types.UnionType):
        options = typing.get_args(hint)
        if value is None and type(None) in options:
            return None
        inner = [o for o in options if o is not type(None)]
        return _convert(value, inner[0], path)
    if hint is Schedule:
        return _schedule(value, path)
    if hint is Spread:
        return _spread(value, path)
    if dataclasses.is_dataclass(hint):  # every settings block, found from the type hints
        return _build(hint, value, path)
    if origin is tuple:
        args = typing.get_args(hint)
        if not isinstance(value, list | tuple):
            raise ScenarioError(f"{path}: must be a list, got {short_repr(value)}")
        if len(args) == 2 and args[1] is Ellipsis:
            return tuple(_convert(v, args[0], f"{path}[{i}]") for i, v in enumerate(value))
        if len(value) != len(args):
            raise ScenarioError(f"{path}: must have {len(args)} entries, got {len(value)}")
        pairs = enumerate(zip(value, args, strict=True))
        return tuple(_convert(v, a, f"{path}[{i}]") for i, (v, a) in pairs)
    if hint is float:
        if isinstance(value, bool) or not isinstance(value, int | float):
            raise ScenarioError(f"{path}: must be a number, got {short_repr(value)}")
        return _float(value, path)
    if hint is int:
        if isinstance(value, bool) or not isinstance(value, int):
            raise ScenarioError(f"{path}: must be an integer, got {short_repr(value)}")
        return value
    if hint is bool:
        if not isinstance(value, bool):
            raise ScenarioError(f"{path}: must be true or false, got {short_repr(value)}")
        return value
    if hint is str:
        if isinstance(value, bool) or not isinstance(value, str | int | float):
            raise ScenarioError(f"{path}: must be a string, got {short_repr(value)}")
        return str(value)
    raise TypeError(f"unsupported field type {hint!r} at {path}")  # a bug, not bad input


def _build(cls: type, data: Any, path: str) -> Any:
    """Build dataclass ``cls`` from mapping ``data``; errors are prefixed with ``path``."""
    prefix = f"{path}." if path else ""
    if not isinstance(data, dict):
        raise ScenarioError(f"{path or 'scenario'}: must be a mapping, got {short_repr(data)}")
    hints = typing.get_type_hints(cls)
    fields = {f.name: f for f in dataclasses.fields(cls) if f.init}
    for key in data:
        if key not in fields:
            raise ScenarioError(
                f"{prefix}{_key(key)}: unknown key (expected one of {', '.join(sorted(fields))})"
            )
    for name, f in fields.items():
        no_default = f.default is dataclasses.MISSING and f.default_factory is dataclasses.MISSING
        if no_default and name not in data:
            raise ScenarioError(f"{prefix}{name}: missing")
    kwargs = {k: _convert(v, hints[k], f"{prefix}{k}") for k, v in data.items()}
    try:
        return cls(**kwargs)
    except ValueError as exc:
        message = _clip(str(exc), 300)  # a block may show a long string whole
        if isinstance(exc, ScenarioError):  # already names its field from the root
            raise ScenarioError(message) from None
        raise ScenarioError(f"{prefix}{message}") from None


def scenario_from_dict(data: Any) -> Scenario:
    """Validate a parsed YAML document into a :class:`Scenario`."""
    if not isinstance(data, dict):
        raise ScenarioError(f"scenario: must be a mapping, got {type(data).__name__}")
    fields = {f.name for f in dataclasses.fields(Scenario)}
    for key in data:
        if key not in fields:
            raise ScenarioError(
                f"{_key(key)}: unknown key (expected one of {', '.join(sorted(fields))})"
            )
    for required in ("name", "vehicles"):
        if required not in data:
            raise ScenarioError(f"{required}: missing")
    if not isinstance(data["vehicles"], list):
        raise ScenarioError("vehicles: must be a list of vehicles")
    if len(data["vehicles"]) > MAX_VEHICLES:
        raise ScenarioError(
            f"vehicles: at most {MAX_VEHICLES} vehicles, got {len(data['vehicles'])}"
        )
    if "humans" in data:
        raise ScenarioError(
            "humans: unknown key (list human-driven vehicles under vehicles, with role: HV)"
        )
    vehicles = tuple(
        _build(VehicleSpec, v, f"vehicles[{i}]") for i, v in enumerate(data["vehicles"])
    )
    hints = typing.get_type_hints(Scenario)
    kwargs = {k: _convert(v, hints[k], k) for k, v in data.items() if k != "vehicles"}
    try:
        scenario = Scenario(vehicles=vehicles, **kwargs)
        formation_slots(scenario)
    except ValueError as exc:
        message = _yaml_indices(str(exc), vehicles)
        raise ScenarioError(_clip(message, 300)) from None
    others = [v for v in vehicles if v.role == "HV"] + list(data.get("recorded") or [])
    if len(vehicles) < 2 and not others:  # a lone vehicle has no gap to measure
        raise ScenarioError(
            "vehicles: a scenario needs at least two vehicles (an LV and a vehicle it leads, "
            "meets or drives among), got 1"
        )
    return scenario


def _yaml_indices(message: str, vehicles: tuple[VehicleSpec, ...]) -> str:
    """A message of :class:`Scenario` with its ``vehicles[i]`` (an index among the fleet
    vehicles) and ``humans[k]`` (among the human-driven ones) turned into the index of the
    vehicle in the file's ``vehicles`` list."""
    fleet = [i for i, v in enumerate(vehicles) if v.role != "HV"]
    humans = [i for i, v in enumerate(vehicles) if v.role == "HV"]

    def index(match: re.Match[str]) -> str:
        k = int(match.group(2))
        order = humans if match.group(1) == "humans" else fleet
        return f"vehicles[{order[k]}]" if k < len(order) else match.group(0)

    return re.sub(r"\b(vehicles|humans)\[([0-9]+)\]", index, message)


def apply_overrides(data: Any, overrides: dict[str, Any]) -> Any:
    """A copy of a scenario document with dotted keys set (the values copied too), e.g.
    ``{"communication.sigma": 0.5, "solver.name": "ipopt", "vehicles.1.x": 14.0}`` (a
    number indexes a list, ``vehicles.1`` being the second vehicle)."""
    if not isinstance(data, dict):
        return data
    out = copy.deepcopy(data)
    for key, value in overrides.items():
        node: Any = out
        parts = key.split(".")
        for depth, part in enumerate(parts):
            last = depth == len(parts) - 1
            if isinstance(node, list):
                if not re.fullmatch(r"[0-9]{1,9}", part) or int(part) >= len(node):
                    where = _clip(".".join(parts[:depth]), 80) or "scenario"
                    raise ScenarioError(
                        f"{_clip(key, 80)}: {where} has {len(node)} entries, "
                        f"{short_repr(part)} is not an index"
                    )
                part = int(part)
            elif not isinstance(node, dict):
                where = _clip(".".join(parts[:depth]), 80)
                raise ScenarioError(f"{_clip(key, 80)}: {where} is not a mapping")
            if last:  # a copy: a later key must not reach into the caller's value
                node[part] = copy.deepcopy(value)
            else:
                if isinstance(node, dict) and node.get(part) is None:
                    node[part] = {}
                node = node[part]
    return out


def parse_override(text: str) -> tuple[str, Any]:
    """``"planner.horizon=30"`` -> ``("planner.horizon", 30)``: a dotted key and a YAML value.

    :raises ScenarioError: no ``=``, an empty key or a value that is not YAML
    """
    key, sep, value = text.partition("=")
    key = key.strip()
    if not sep or not key or any(not part for part in key.split(".")):
        raise ScenarioError(f"--set: expected KEY=VALUE with a dotted KEY, got {short_repr(text)}")
    try:
        return key, _load(value)
    except ScenarioError as exc:
        raise ScenarioError(
            f"--set {_clip(key, 80)}: value is not valid YAML{exc}; got {short_repr(value)}"
        ) from None


def load_scenario(source: str | Path, overrides: dict[str, Any] | None = None) -> Scenario:
    """Load a bundled scenario by name, or a YAML file by path, with optional overrides
    of single fields by dotted key (see :func:`apply_overrides`).

    :raises ScenarioError: missing file, bad YAML or an invalid field
    """
    data = read_yaml(source)
    if overrides:
        data = apply_overrides(data, overrides)
    return scenario_from_dict(data)


def _plain(value: Any) -> Any:
    """A YAML-safe copy of a scenario value (dataclasses, schedules, tuples)."""
    if isinstance(value, Schedule):
        if len(value.points) == 1:
            return value.points[0][1]
        return [[t, v] for t, v in value.points]
    if isinstance(value, Spread):
        return value.low if value.low == value.high else [value.low, value.high]
    if dataclasses.is_dataclass(value):
        return {f.name: _plain(getattr(value, f.name)) for f in dataclasses.fields(value) if f.init}
    if isinstance(value, tuple | list):
        return [_plain(v) for v in value]
    return value


def scenario_to_dict(scenario: Scenario) -> dict[str, Any]:
    """The complete scenario, every default spelled out, as a YAML-safe document:
    ``scenario_from_dict(scenario_to_dict(s)) == s``. A ``faults`` block with no fault on is
    left out, so a scenario without faults dumps (and digests) as it did before the block
    existed."""
    out = _plain(scenario)
    if scenario.faults == FaultSettings():
        del out["faults"]
    out["vehicles"] = out["vehicles"] + out.pop("humans")  # YAML lists all under vehicles
    if scenario.traffic == TrafficSettings(
        vehicles=scenario.traffic.vehicles,
        speed=scenario.traffic.speed,
        spacing=scenario.traffic.spacing,
        lanes=scenario.traffic.lanes,
    ):
        for key in _TRAFFIC_2D:  # a scenario without 2D traffic digests as it did before
            del out["traffic"][key]
    for vehicle in out["vehicles"]:
        if vehicle["driver"] is None:
            del vehicle["driver"]
    if scenario.perception.failures == SensorFailures():  # idealised sensors: as before
        del out["perception"]["failures"]
    if out["planner"]["margin_source"] == "prediction":  # the default, written only when not
        del out["planner"]["margin_source"]
    if out["road"]["path"] is None:  # the straight road: as before
        del out["road"]["path"]
    else:
        path = out["road"]["path"]
        for key in ("segments", "points"):
            if not path[key]:
                del path[key]
    if out["road"]["lane_widths"] is None:  # lanes of one width: as before
        del out["road"]["lane_widths"]
    if not out["recorded"]:
        del out["recorded"]
    if scenario.replay == ReplaySettings():
        del out["replay"]
    if scenario.sumo == SumoNetwork():  # no network: as before
        del out["sumo"]
    return out


def dump_scenario(scenario: Scenario) -> str:
    """The complete scenario as YAML text (see :func:`scenario_to_dict`)."""
    return yaml.safe_dump(scenario_to_dict(scenario), sort_keys=False)
