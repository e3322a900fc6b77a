"""YAML as every loader reads it: PyYAML's safe loader, with a budget on what its aliases expand to.

PyYAML's ``safe_load`` builds an alias as a shared reference, so a "billion laughs" file (nine
anchors, each a list of nine aliases of the one before) loads at once, and blows up only when a
loader walks it — 40 s to "out of memory" in a recipe or a robot file, naming no file. Here the
document is composed first, the size it expands to is counted over the node graph (each node once,
memoised), and a document over :data:`MAX_YAML_NODES` is refused in one line naming the file
before anything is built.
"""

from __future__ import annotations

from typing import Any

import yaml

from powerfit.core.errors import ConfigError

__all__ = ["MAX_YAML_NODES", "load_yaml"]

#: The most nodes a robot, recipe, parameter, world or map file expands to (a bundled one: < 2000).
MAX_YAML_NODES = 1_000_000


def _expanded(node: yaml.Node, memo: dict[int, int]) -> int:
    key = id(node)
    if key in memo:
        return memo[key]
    memo[key] = 1                       # (a cycle counts once: the constructor refuses none of them)
    if isinstance(node, yaml.SequenceNode):
        size = 1 + sum(_expanded(v, memo) for v in node.value)
    elif isinstance(node, yaml.MappingNode):
        size = 1 + sum(_expanded(k, memo) + _expanded(v, memo) for k, v in node.value)
    else:
        size = 1
    memo[key] = size
    return size


def load_yaml(text: str, source: str) -> Any:
    """The document in ``text`` (a YAML error propagates as PyYAML's); refused, naming ``source``,
    when its aliases expand it beyond :data:`MAX_YAML_NODES` nodes."""
    loader = yaml.SafeLoader(text)
    try:
        node = loader.get_single_node()
        if node is None:
            return None
        try:
            size = _expanded(node, {})
        except RecursionError as err:
            raise ConfigError(f"{source}: nested too deeply to read") from err
        if size > MAX_YAML_NODES:
            raise ConfigError(f"{source}: its aliases expand it to {size:.3g} nodes (at most {MAX_YAML_NODES:g}); "
                              "write the values out, or drop the repeated anchors")
        return loader.construct_document(node)
    finally:
        loader.dispose()
