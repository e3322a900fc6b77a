"""YAML as every loader reads it: PyYAML's safe loader, with a budget on what its aliases expand to.

PyYAML's ``safe_load`` builds an alias as a shared reference, so a "billion laughs" file (nine
anchors, each a list of nine aliases of the one before) loads at once, and blows up only when a
loader walks it — 40 s to "out of memory" in a recipe or a robot file, naming no file. Here the
document is composed first, the size it expands to is counted over the node graph (each node once,
memoised), and a document over :data:`MAX_YAML_NODES` is refused in one line naming the file
before anything is built.
"""

from __future__ import annotations

import re
from pathlib import Path
from typing import Any

import yaml

from powerfit.core.errors import ConfigError

__all__ = ["MAX_TEXT_BYTES", "MAX_YAML_NODES", "load_yaml", "read_text"]

#: The most nodes a robot, recipe, parameter, world or map file expands to (a bundled one: < 2000).
MAX_YAML_NODES = 1_000_000
#: The largest robot, recipe, parameter, world, map or terrain file read (a bundled one: < 20 kB).
MAX_TEXT_BYTES = 16 << 20


def read_text(path: Path | str) -> str:
    """A user's text file, as UTF-8: one that is not, or is larger than any such file, is refused
    naming the path (a missing or unreadable file raises the OSError, which names it)."""
    path = Path(path)
    if (size := path.stat().st_size) > MAX_TEXT_BYTES:
        raise ConfigError(f"{path}: {size} bytes is larger than any robot, recipe, parameter or map file "
                          f"(at most {MAX_TEXT_BYTES})")
    try:
        return path.read_text(encoding="utf-8")
    except UnicodeDecodeError as err:
        raise ConfigError(f"{path}: not UTF-8 text (byte {err.object[err.start]:#04x} at offset {err.start}); "
                          "save it as UTF-8") from err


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


class _Loader(yaml.SafeLoader):  # type: ignore[misc]
    """PyYAML's safe loader, reading numbers as YAML 1.2 does: ``1e9`` and ``1.0e9`` (text to
    YAML 1.1, which wants ``1.0e+9``) are floats, as every user who writes them means."""


_Loader.yaml_implicit_resolvers = {k: list(v) for k, v in yaml.SafeLoader.yaml_implicit_resolvers.items()}
_Loader.add_implicit_resolver(
    "tag:yaml.org,2002:float",
    re.compile(r"""^(?:[-+]?(?:[0-9][0-9_]*)\.[0-9_]*(?:[eE][-+]?[0-9]+)?
                |[-+]?(?:[0-9][0-9_]*)(?:[eE][-+]?[0-9]+)
                |\.[0-9_]+(?:[eE][-+]?[0-9]+)?
                |[-+]?\.(?:inf|Inf|INF)
                |\.(?:nan|NaN|NAN))$""", re.X),
    list("-+0123456789."))


def load_yaml(text: str, source: str) -> Any:
    """The document in ``text`` (a YAML error propagates as PyYAML's); refused, naming ``source``,
    when its aliases expand it beyond :data:`MAX_YAML_NODES` nodes."""
    loader = _Loader(text)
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
        try:
            return loader.construct_document(node)
        except ValueError as err:          # an integer of more digits than Python converts (4300)
            raise ConfigError(f"{source}: {str(err).split(';')[0]}; no setting is that long") from err
    finally:
        loader.dispose()
