"""A YAML loader that remembers the line of every mapping key and sequence item.

Validation reports each problem as ``file:line: field: message``. PyYAML's ``SafeLoader``
knows each node's position while it constructs; this subclass keeps it: mappings become
:class:`MarkedDict` (a ``dict`` with ``key_lines``) and sequences :class:`MarkedList`
(a ``list`` with ``item_lines``). Both behave as plain containers everywhere else.
Lines are 1-based, as editors show them.
"""

from __future__ import annotations

import re
from typing import Any

import yaml

from delta_sim.errors import parse_yaml


class MarkedDict(dict):
    """A dict that knows the line of its own start and of each of its keys."""

    start_line: int = 0
    key_lines: dict
    duplicates: list  #: (key, line) of keys given twice; the later value wins in PyYAML

    def __init__(self, *args, **kwargs):
        super().__init__(*args, **kwargs)
        self.key_lines = {}
        self.duplicates = []


class MarkedList(list):
    """A list that knows the line of its own start and of each item."""

    start_line: int = 0
    item_lines: list

    def __init__(self, *args):
        super().__init__(*args)
        self.item_lines = []


class MarkedLoader(yaml.SafeLoader):
    """``yaml.SafeLoader`` building :class:`MarkedDict` / :class:`MarkedList` containers."""


def _construct_mapping(loader: MarkedLoader, node: yaml.MappingNode) -> MarkedDict:
    loader.flatten_mapping(node)
    out = MarkedDict()
    out.start_line = node.start_mark.line + 1
    for key_node, value_node in node.value:
        key = loader.construct_object(key_node, deep=True)
        if key in out:
            # Duplicate keys silently overwrite in plain PyYAML; keep the first line so the
            # validator can report the duplicate.
            out.duplicates.append((key, key_node.start_mark.line + 1))
        out[key] = loader.construct_object(value_node, deep=True)
        out.key_lines[key] = key_node.start_mark.line + 1
    return out


def _construct_sequence(loader: MarkedLoader, node: yaml.SequenceNode) -> MarkedList:
    out = MarkedList(loader.construct_object(child, deep=True) for child in node.value)
    out.start_line = node.start_mark.line + 1
    out.item_lines = [child.start_mark.line + 1 for child in node.value]
    return out


#: YAML 1.2 floats. PyYAML implements YAML 1.1, whose float pattern needs a dot *and* a
#: signed exponent: ``8.2e6`` or ``1e-5`` would load as the *strings* "8.2e6", "1e-5". Both
#: campaign and vehicle files are read with this pattern added, so they hold numbers.
FLOAT_12 = re.compile(
    r"""^(?:[-+]?(?:[0-9][0-9_]*)\.[0-9_]*(?:[eE][-+]?[0-9]+)?
    |[-+]?(?:[0-9][0-9_]*)(?:[eE][-+]?[0-9]+)
    |[-+]?\.[0-9_]+(?:[eE][-+]?[0-9]+)?
    |[-+]?\.(?:inf|Inf|INF)
    |\.(?:nan|NaN|NAN))$""",
    re.X,
)
MarkedLoader.add_implicit_resolver("tag:yaml.org,2002:float", FLOAT_12, list("-+0123456789."))
MarkedLoader.add_constructor(yaml.resolver.BaseResolver.DEFAULT_MAPPING_TAG, _construct_mapping)
MarkedLoader.add_constructor(yaml.resolver.BaseResolver.DEFAULT_SEQUENCE_TAG, _construct_sequence)


def load_marked(text: str) -> Any:
    """Parse YAML text into marked containers (raises ``yaml.YAMLError`` on bad syntax, and on
    nesting deeper than PyYAML's recursive parser can follow: :func:`delta_sim.errors.parse_yaml`)."""
    return parse_yaml(text, MarkedLoader)


def line_of(data: Any, loc: tuple) -> int:
    """Best line for the location ``loc`` (a tuple of keys / indices) inside ``data``.

    Walks as deep as the location exists; elements that are not keys of the current
    mapping (such as a pydantic union tag) are skipped. A missing key reports the line of
    the mapping that lacks it.
    """
    line = getattr(data, "start_line", 1) or 1
    node = data
    for part in loc:
        if isinstance(node, MarkedDict) and part in node:
            line = node.key_lines.get(part, line)
            node = node[part]
        elif isinstance(node, MarkedList) and isinstance(part, int) and 0 <= part < len(node):
            line = node.item_lines[part]
            node = node[part]
        else:
            continue
    return line


def to_plain(data: Any) -> Any:
    """Deep copy of marked containers as plain ``dict`` / ``list``."""
    if isinstance(data, dict):
        return {k: to_plain(v) for k, v in data.items()}
    if isinstance(data, list):
        return [to_plain(v) for v in data]
    return data
