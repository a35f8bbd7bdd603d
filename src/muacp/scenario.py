"""Scenarios as YAML files, loaded strictly into :class:`muacp.config.Scenario`.

The file is read with PyYAML's safe loader, taught YAML 1.2's floats (``1e6`` and
``1.0e-6`` are numbers, as in YAML 1.2 and JSON, not the strings YAML 1.1 makes them).
Every mapping must only use the fields of the dataclass it becomes; unknown keys, wrong
types and bad values raise :class:`ScenarioError`, a one-line message that names the
offending field, e.g. ``vehicles[2].lane: must be a lane index in [0, 2], got 5``.
"""

from __future__ import annotations

import copy
import dataclasses
import re
import types
import typing
from importlib import resources
from pathlib import Path
from typing import Any

import yaml

from muacp.config import Scenario, VehicleSpec, formation_slots
from muacp.uncertainty.settings import Schedule

BUNDLED_PACKAGE = "muacp.scenarios"


class ScenarioError(ValueError):
    """A scenario that cannot be loaded; the message names the bad field."""


class _Loader(yaml.SafeLoader):
    """``yaml.SafeLoader`` that also reads ``1e6`` and ``1.0e6`` (no dot or no exponent
    sign, which YAML 1.1 requires) as floats."""


_Loader.add_implicit_resolver(
    "tag:yaml.org,2002:float",
    re.compile(
        r"""^(?:[-+]?(?:[0-9][0-9_]*)\.[0-9_]*(?:[eE][-+]?[0-9]+)?
        |[-+]?(?:[0-9][0-9_]*)(?:[eE][-+]?[0-9]+)
        |\.[0-9_]+(?:[eE][-+]?[0-9]+)?
        |[-+]?\.(?:inf|Inf|INF)
        |\.(?:nan|NaN|NAN))$""",
        re.X,
    ),
    list("-+0123456789."),
)


def _schedule(value: Any, path: str) -> Schedule:
    """A number, or a list of ``[time_s, value]`` pairs."""
    try:
        if isinstance(value, int | float) and not isinstance(value, bool):
            return Schedule.constant(float(value))
        if isinstance(value, list) and all(
            isinstance(p, list)
            and len(p) == 2
            and all(isinstance(x, int | float) and not isinstance(x, bool) for x in p)
            for p in value
        ):
            return Schedule(tuple((float(t), float(v)) for t, v in value))
    except ValueError as exc:
        raise ScenarioError(f"{path}: {exc}") from None
    raise ScenarioError(
        f"{path}: must be a number or a list of [time_s, value] pairs, got {value!r}"
    )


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
    if dataclasses.is_dataclass(hint):  # every settings block, found from the type hints
        return _build(hint, value, path)
    if origin is tuple:
        args = typing.get_args(hint)
        if not isinstance(value, list | tuple):
            raise ScenarioError(f"{path}: must be a list, got {value!r}")
        if len(args) == 2 and args[1] is Ellipsis:
            return tuple(_convert(v, args[0], f"{path}[{i}]") for i, v in enumerate(value))
        if len(value) != len(args):
            raise ScenarioError(f"{path}: must have {len(args)} entries, got {len(value)}")
        pairs = enumerate(zip(value, args, strict=True))
        return tuple(_convert(v, a, f"{path}[{i}]") for i, (v, a) in pairs)
    if hint is float:
        if isinstance(value, bool) or not isinstance(value, int | float):
            raise ScenarioError(f"{path}: must be a number, got {value!r}")
        return float(value)
    if hint is int:
        if isinstance(value, bool) or not isinstance(value, int):
            raise ScenarioError(f"{path}: must be an integer, got {value!r}")
        return value
    if hint is str:
        if isinstance(value, bool) or not isinstance(value, str | int | float):
            raise ScenarioError(f"{path}: must be a string, got {value!r}")
        return str(value)
    raise TypeError(f"unsupported field type {hint!r} at {path}")  # a bug, not bad input


def _build(cls: type, data: Any, path: str) -> Any:
    """Build dataclass ``cls`` from mapping ``data``; errors are prefixed with ``path``."""
    prefix = f"{path}." if path else ""
    if not isinstance(data, dict):
        raise ScenarioError(f"{path or 'scenario'}: must be a mapping, got {data!r}")
    hints = typing.get_type_hints(cls)
    fields = {f.name: f for f in dataclasses.fields(cls) if f.init}
    for key in data:
        if key not in fields:
            raise ScenarioError(
                f"{prefix}{key}: unknown key (expected one of {', '.join(sorted(fields))})"
            )
    for name, f in fields.items():
        no_default = f.default is dataclasses.MISSING and f.default_factory is dataclasses.MISSING
        if no_default and name not in data:
            raise ScenarioError(f"{prefix}{name}: missing")
    kwargs = {k: _convert(v, hints[k], f"{prefix}{k}") for k, v in data.items()}
    try:
        return cls(**kwargs)
    except ValueError as exc:
        message = str(exc)
        if isinstance(exc, ScenarioError) or message.startswith(("vehicles", "tested")):
            raise ScenarioError(message) from None
        raise ScenarioError(f"{prefix}{message}") from None


def scenario_from_dict(data: Any) -> Scenario:
    """Validate a parsed YAML document into a :class:`Scenario`."""
    if not isinstance(data, dict):
        raise ScenarioError(f"scenario: must be a mapping, got {type(data).__name__}")
    fields = {f.name for f in dataclasses.fields(Scenario)}
    for key in data:
        if key not in fields:
            raise ScenarioError(f"{key}: unknown key (expected one of {', '.join(sorted(fields))})")
    for required in ("name", "vehicles"):
        if required not in data:
            raise ScenarioError(f"{required}: missing")
    if not isinstance(data["vehicles"], list):
        raise ScenarioError("vehicles: must be a list of vehicles")
    vehicles = tuple(
        _build(VehicleSpec, v, f"vehicles[{i}]") for i, v in enumerate(data["vehicles"])
    )
    hints = typing.get_type_hints(Scenario)
    kwargs = {k: _convert(v, hints[k], k) for k, v in data.items() if k != "vehicles"}
    try:
        scenario = Scenario(vehicles=vehicles, **kwargs)
        formation_slots(scenario)
    except ValueError as exc:
        raise ScenarioError(str(exc)) from None
    return scenario


def bundled_names() -> list[str]:
    """Names of the scenarios shipped with the package."""
    root = resources.files(BUNDLED_PACKAGE)
    return sorted(p.name[:-5] for p in root.iterdir() if p.name.endswith(".yaml"))


def read_yaml(source: str | Path, what: str = "scenario") -> Any:
    """Parse a bundled scenario (by name) or a YAML file (by path).

    :raises ScenarioError: missing file or bad YAML
    """
    text: str
    path = Path(source)
    if (
        what == "scenario"
        and isinstance(source, str)
        and source in bundled_names()
        and (not path.exists())
    ):
        text = resources.files(BUNDLED_PACKAGE).joinpath(f"{source}.yaml").read_text()
    else:
        if not path.is_file():
            hint = ""
            if what == "scenario":
                hint = (
                    f" and no bundled scenario of that name (bundled: {', '.join(bundled_names())})"
                )
            raise ScenarioError(f"{what}: no file {str(source)!r}{hint}")
        try:
            text = path.read_text()
        except (OSError, UnicodeDecodeError) as exc:
            raise ScenarioError(f"{what}: cannot read {str(source)!r}: {exc}") from None
    try:
        return yaml.load(text, Loader=_Loader)  # noqa: S506 - a SafeLoader subclass
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f" (line {mark.line + 1})" if mark is not None else ""
        problem = getattr(exc, "problem", None) or "invalid YAML"
        raise ScenarioError(f"{what}: bad YAML{where}: {problem}") from None


def apply_overrides(data: Any, overrides: dict[str, Any]) -> Any:
    """A copy of a scenario document with dotted keys set, e.g.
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
                if not part.isdigit() or int(part) >= len(node):
                    where = ".".join(parts[:depth]) or "scenario"
                    raise ScenarioError(
                        f"{key}: {where} has {len(node)} entries, {part!r} is not an index"
                    )
                part = int(part)
            elif not isinstance(node, dict):
                raise ScenarioError(f"{key}: {'.'.join(parts[:depth])} is not a mapping")
            if last:
                node[part] = value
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
        raise ScenarioError(f"--set: expected KEY=VALUE with a dotted KEY, got {text!r}")
    try:
        return key, yaml.load(value, Loader=_Loader)  # noqa: S506 - a SafeLoader subclass
    except yaml.YAMLError:
        raise ScenarioError(f"--set {key}: value is not valid YAML: {value!r}") from None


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
    if dataclasses.is_dataclass(value):
        return {f.name: _plain(getattr(value, f.name)) for f in dataclasses.fields(value) if f.init}
    if isinstance(value, tuple | list):
        return [_plain(v) for v in value]
    return value


def scenario_to_dict(scenario: Scenario) -> dict[str, Any]:
    """The complete scenario, every default spelled out, as a YAML-safe document:
    ``scenario_from_dict(scenario_to_dict(s)) == s``."""
    return _plain(scenario)


def dump_scenario(scenario: Scenario) -> str:
    """The complete scenario as YAML text (see :func:`scenario_to_dict`)."""
    return yaml.safe_dump(scenario_to_dict(scenario), sort_keys=False)
