"""Reading YAML for muacp (scenarios, sweep files): PyYAML's safe loader taught YAML 1.2's
core schema for plain scalars, that refuses duplicate keys, documents above
:data:`MAX_BYTES`, nesting deeper than :data:`MAX_DEPTH` and more than :data:`MAX_NODES`
nodes with every alias expanded (:mod:`muacp.scenario` says what each reading means), and
the bundled scenarios by name."""

from __future__ import annotations

import re
from importlib import resources
from pathlib import Path
from typing import Any

import yaml

from muacp.errors import ScenarioError
from muacp.models.checks import short_repr

BUNDLED_PACKAGE = "muacp.scenarios"


MAX_BYTES = 1_000_000
"""Largest scenario or sweep file [bytes]."""


MAX_NODES = 100_000
"""Most YAML nodes of one document, every alias expanded [-]."""


MAX_DEPTH = 64
"""Deepest nesting of YAML collections [-]."""


class _Loader(yaml.SafeLoader):
    """``yaml.SafeLoader`` with YAML 1.2's core-schema booleans, integers and floats (see
    the module docstring), that refuses duplicate keys, and caps the
    document's nesting and its size with every alias expanded (see the module docstring)."""

    def __init__(self, stream: str) -> None:
        super().__init__(stream)
        self._nodes = 0  # nodes so far, aliases counted as the nodes they expand to
        self._depth = 0
        self._sizes: dict[int, int] = {}  # id(node) -> its expanded size, once complete

    def _count(self, nodes: int, mark: Any) -> None:
        self._nodes += nodes
        if self._nodes > MAX_NODES:
            raise yaml.composer.ComposerError(
                None, None, f"more than {MAX_NODES} nodes with every alias expanded", mark
            )

    def compose_node(self, parent: Any, index: Any) -> Any:
        event = self.peek_event()
        if isinstance(event, yaml.AliasEvent):
            node = self.anchors.get(event.anchor)
            if node is not None:  # else PyYAML reports the undefined alias
                size = self._sizes.get(id(node))
                if size is None:  # still being composed: the alias is inside its anchor
                    raise yaml.composer.ComposerError(
                        None,
                        None,
                        f"alias *{event.anchor} is inside the node it names",
                        event.start_mark,
                    )
                self._count(size, event.start_mark)
            return super().compose_node(parent, index)
        self._depth += 1
        if self._depth > MAX_DEPTH:
            raise yaml.composer.ComposerError(
                None, None, f"nested deeper than {MAX_DEPTH} levels", event.start_mark
            )
        self._count(1, event.start_mark)
        node = super().compose_node(parent, index)
        self._depth -= 1
        children: list[Any] = []
        if isinstance(node, yaml.SequenceNode):
            children = node.value
        elif isinstance(node, yaml.MappingNode):
            children = [n for pair in node.value for n in pair]
            _refuse_duplicate_keys(node)
        self._sizes[id(node)] = 1 + sum(self._sizes[id(c)] for c in children)
        return node


def _refuse_duplicate_keys(node: yaml.MappingNode) -> None:
    """A mapping that gives one scalar key twice (a merge key's keys may be overridden, as
    YAML says: they are not the mapping's own)."""
    seen: set[tuple[str, str]] = set()
    for key_node, _ in node.value:
        if not isinstance(key_node, yaml.ScalarNode) or key_node.tag.endswith(":merge"):
            continue
        key = (key_node.tag, key_node.value)
        if key in seen:
            raise yaml.constructor.ConstructorError(
                "while constructing a mapping",
                node.start_mark,
                f"duplicate key {short_repr(key_node.value)}",
                key_node.start_mark,
            )
        seen.add(key)


_CORE_TAGS = {f"tag:yaml.org,2002:{t}" for t in ("bool", "int", "float", "timestamp")}
_Loader.yaml_implicit_resolvers = {  # YAML 1.1's readings of these tags dropped ...
    first: [(tag, rx) for tag, rx in resolvers if tag not in _CORE_TAGS]
    for first, resolvers in yaml.SafeLoader.yaml_implicit_resolvers.items()
}
_Loader.add_implicit_resolver(  # ... and YAML 1.2's (JSON's) taken instead
    "tag:yaml.org,2002:bool",
    re.compile(r"^(?:true|True|TRUE|false|False|FALSE)$"),
    list("tTfF"),
)
_Loader.add_implicit_resolver(
    "tag:yaml.org,2002:int", re.compile(r"^[-+]?(?:0|[1-9][0-9]*)$"), list("-+0123456789")
)
_Loader.add_implicit_resolver(
    "tag:yaml.org,2002:float",
    re.compile(
        r"""^(?:[-+]?(?:[0-9]+\.[0-9]*|\.[0-9]+)(?:[eE][-+]?[0-9]+)?
        |[-+]?[0-9]+[eE][-+]?[0-9]+
        |[-+]?\.(?:inf|Inf|INF)
        |\.(?:nan|NaN|NAN))$""",
        re.X,
    ),
    list("-+0123456789."),
)


def bundled_names() -> list[str]:
    """Names of the scenarios shipped with the package."""
    root = resources.files(BUNDLED_PACKAGE)
    return sorted(p.name[:-5] for p in root.iterdir() if p.name.endswith(".yaml"))


def read_yaml(source: str | Path, what: str = "scenario") -> Any:
    """Parse a bundled scenario (by name) or a YAML file (by path).

    A ``str`` that is a bundled scenario's name (no ``/``, no ``.yaml``) always means the
    bundled scenario, even when the working directory holds a file or folder of that name
    (``./NAME`` is that file); any other source is a path.

    :raises ScenarioError: missing or too large file, or bad YAML
    """
    if what == "scenario" and isinstance(source, str) and source in bundled_names():
        text = resources.files(BUNDLED_PACKAGE).joinpath(f"{source}.yaml").read_text()
        return parse_yaml(text, what)
    path = Path(source)
    shown = repr(_clip(str(source), 200))
    if not path.is_file():
        hint = ""
        if what == "scenario":
            hint = f" and no bundled scenario of that name (bundled: {', '.join(bundled_names())})"
        raise ScenarioError(f"{what}: no file {shown}{hint}")
    try:
        with path.open("rb") as fh:
            raw = fh.read(MAX_BYTES + 1)
        if len(raw) > MAX_BYTES:
            raise ScenarioError(f"{what}: {shown} is larger than {MAX_BYTES} bytes")
        text = raw.decode("utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise ScenarioError(f"{what}: cannot read {shown}: {short_repr(str(exc))}") from None
    return parse_yaml(text, what)


def parse_yaml(text: str, what: str = "scenario") -> Any:
    """Parse YAML text with the scenario loader (see the module docstring for its limits).

    :param what: the message's first word
    :raises ScenarioError: bad or refused YAML
    """
    try:
        return _load(text)
    except ScenarioError as exc:
        raise ScenarioError(f"{what}: bad YAML{exc}") from None


def _load(text: str) -> Any:
    """:func:`parse_yaml` without the message's first word."""
    try:
        return yaml.load(text, Loader=_Loader)  # noqa: S506 - a SafeLoader subclass
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f" (line {mark.line + 1})" if mark is not None else ""
        problem = getattr(exc, "problem", None) or "invalid YAML"
        raise ScenarioError(f"{where}: {_clip(problem)}") from None
    except (ValueError, OverflowError) as exc:  # e.g. a date past 9999, a 5000-digit int
        raise ScenarioError(f": {_clip(str(exc))}") from None


def _clip(text: str, limit: int = 160) -> str:
    """``text`` on one line, cut to ``limit`` characters."""
    text = " ".join(text.split())
    return text if len(text) <= limit else text[: limit - 3] + "..."
