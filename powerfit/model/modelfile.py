"""The power-model file: a versioned JSON schema, read as data.

Written by ``fit``; read by ``fit show``, ``export`` and (through ``export``) ``nav``. Every
expression in it is parsed with the whitelist parser of :mod:`powerfit.model.expr` against the
declared inputs: nothing in the file is ever executed.
"""

from __future__ import annotations

import json
import keyword
import math
import re
from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np

from powerfit.core.errors import FitError
from powerfit.core.numbers import brief
from powerfit.core.outputs import atomic_write_text
from powerfit.model.expr import ExpressionError, Node, depth, evaluate, parse
from powerfit.model.safety import SafetyReport, check_safety
from powerfit.model.schema import FrontMember, ModelDocument, validate_document

__all__ = ["BUNDLED_MODELS", "BUNDLED_TERRAIN_MODELS", "DEFAULT_MODEL", "MODEL_SCHEMA_VERSION", "PowerModel", "bundled_model", "bundled_platform", "load_model", "model_from_dict", "save_model"]

MODEL_SCHEMA_VERSION = 1
#: The power model of the simulated TurtleBot3 Burger that ``nav``, ``experiment`` and the demo use
#: by default (package data; how it was fitted: ``models/README.md``).
DEFAULT_MODEL = Path(str(resources.files("powerfit").joinpath("data", "models", "burger_power.json")))
#: The bundled model of each simulated robot (``models/README.md`` tells how each was fitted).
BUNDLED_MODELS = {"turtlebot3_burger": "burger_power.json", "husky_a200": "husky_power.json"}
#: The bundled model of a robot that prices the ground (terrain inputs), used on a terrain world.
BUNDLED_TERRAIN_MODELS = {"husky_a200": "husky_terrain_power.json"}


def bundled_platform(path: Path | str) -> str | None:
    """The robot a bundled model file belongs to; None for any other file."""
    target = Path(path).resolve()
    for table in (BUNDLED_MODELS, BUNDLED_TERRAIN_MODELS):
        for name in table:
            if bundled_model(name, terrain=table is BUNDLED_TERRAIN_MODELS).resolve() == target:
                return name
    return None


def bundled_model(platform: str, *, terrain: bool = False) -> Path:
    """The bundled power model of a simulated robot (``terrain``: the one that prices the ground),
    or a one-line error saying how to make one."""
    from powerfit.core.errors import ConfigError

    table = BUNDLED_TERRAIN_MODELS if terrain else BUNDLED_MODELS
    if platform not in table:
        what = "terrain power model (one with terrain inputs)" if terrain else "power model"
        raise ConfigError(f"no bundled {what} of {platform!r} (bundled: {', '.join(table)}); pass "
                          f"--model {platform}=MODEL.json from `powerfit fit` on its logs")
    return Path(str(resources.files("powerfit").joinpath("data", "models", table[platform])))


@dataclass(frozen=True)
class PowerModel:
    """A loaded model file: the raw document plus the parsed selected expression."""

    doc: ModelDocument
    node: Node | None                    # selected expression, physical units (None: nothing selected)
    source: str = ""

    @property
    def inputs(self) -> list[str]:
        return [i["name"] for i in self.doc["inputs"]]

    @property
    def target(self) -> str:
        return str(self.doc["target"]["name"])

    @property
    def envelope(self) -> dict[str, tuple[float, float]]:
        return {k: (float(v[0]), float(v[1])) for k, v in self.doc["envelope"].items()}

    @property
    def front(self) -> list[FrontMember]:
        return list(self.doc["front"])

    @property
    def selected(self) -> int | None:
        s = self.doc.get("selected")
        return None if s is None else int(s)

    def member_node(self, k: int) -> Node:
        try:
            return parse(self.front[k]["expression"], self.inputs)
        except ExpressionError as err:
            raise FitError(f"{self.source}: front[{k}].expression: {err}") from err

    def safety(self, node: Node) -> SafetyReport:
        """``node``'s safety for a controller, checked afresh over the envelope (a file's own flag
        is only what it says of itself), up to 100 times the target's largest value."""
        return check_safety(node, self.envelope, bound=100.0 * max(1.0, abs(float(self.doc["target"].get("max", 1.0)))))

    def predict(self, columns: dict[str, np.ndarray], k: int | None = None) -> np.ndarray:
        node = self.node if k is None else self.member_node(k)
        if node is None:
            raise FitError(f"{self.source}: no expression is selected; pick one with `powerfit show --pick K`")
        n = len(next(iter(columns.values())))
        return np.broadcast_to(evaluate(node, columns), (n,)).astype(float)


def _jsonable(o: Any) -> Any:
    if isinstance(o, (np.floating, np.integer)):
        return o.item()
    if isinstance(o, np.ndarray):
        return o.tolist()
    raise TypeError(type(o).__name__)


def _clean(o: Any) -> Any:
    """NaN/inf are not JSON: write them as null."""
    if isinstance(o, float) and not math.isfinite(o):
        return None
    if isinstance(o, dict):
        return {k: _clean(v) for k, v in o.items()}
    if isinstance(o, (list, tuple)):
        return [_clean(v) for v in o]
    return o


def save_model(doc: ModelDocument | dict[str, Any], path: Path | str, *, force: bool = False) -> None:
    text = json.dumps(_clean(doc), indent=2, default=_jsonable, allow_nan=False)
    atomic_write_text(Path(path), text + "\n", force=force)


#: At most this many inputs in a model file.
MAX_INPUTS = 32
#: A model file is at most this large (a front of 100 members of 20,000 characters each fits).
MAX_FILE_CHARS = 4_000_000
#: the deepest selected expression loaded: exports and the NMPC walk it recursively (a fit's are tens deep)
MAX_DEPTH = 300
_NAME = re.compile(r"[A-Za-z_][A-Za-z0-9_]{0,63}")
#: Names that are words of a target language (Python, C, MATLAB) or the modules generated code uses.
_RESERVED = frozenset(keyword.kwlist) | frozenset(keyword.softkwlist) | {
    "ca", "np", "sp", "math", "end", "function", "double", "int", "float", "return", "static", "const", "void",
    "inf", "nan", "pi", "eps", "INPUTS", "ENVELOPE", "CLAMPED"}


def check_name(name: str, source: str = "<model>") -> None:
    """A target or input name becomes an identifier in generated code: ASCII letters, digits and
    ``_`` (at most 64), not a word of any target language."""
    if not _NAME.fullmatch(name) or name in _RESERVED:
        raise FitError(f"{source}: name {name[:40]!r} cannot be an identifier in generated code; use ASCII "
                       "letters, digits and _ (at most 64), not a Python/C/MATLAB word")


def model_from_dict(doc: Any, source: str = "<model>") -> PowerModel:
    """Validate a model document and parse its expressions (whitelist only)."""
    if not isinstance(doc, dict):
        raise FitError(f"{source}: a model file is a JSON object")
    ver = doc.get("schema_version")
    if ver != MODEL_SCHEMA_VERSION:
        raise FitError(f"{source}: unknown schema_version {brief(ver)} (this powerfit reads {MODEL_SCHEMA_VERSION}); "
                       "refit with this version or upgrade powerfit")
    doc = validate_document(doc, source)
    try:
        names = [str(i["name"]) for i in doc["inputs"]]
        if len(names) > MAX_INPUTS:
            raise FitError(f"{source}: {len(names)} inputs; a model has at most {MAX_INPUTS}")
        if len(set(names)) < len(names):
            twice = next(n for n in names if names.count(n) > 1)
            raise FitError(f"{source}: input {twice[:40]!r} is listed twice; each input once")
        for n in [*names, str(doc["target"]["name"])]:
            check_name(n, source)
        env = {k: (float(v[0]), float(v[1])) for k, v in doc["envelope"].items()}
    except (KeyError, TypeError, ValueError, IndexError) as err:
        raise FitError(f"{source}: malformed target, inputs or envelope ({type(err).__name__}: {err})") from err
    if set(env) != set(names):
        raise FitError(f"{source}: envelope names {sorted(env)} differ from inputs {names}")
    node = None
    try:
        if doc.get("expression") is not None:
            node = parse(doc["expression"], names)
            if (levels := depth(node)) > MAX_DEPTH:
                raise FitError(f"{source}: the selected expression is nested {levels} levels deep (at most "
                               f"{MAX_DEPTH}); code is generated from it recursively — fit again with a smaller "
                               "--max-complexity")
        if doc.get("expression_normalized") is not None:
            parse(doc["expression_normalized"], names)
        for _k, m in enumerate(doc["front"]):
            parse(m["expression"], names)
    except ExpressionError as err:
        raise FitError(f"{source}: refused to load: {err}") from err
    except (KeyError, TypeError) as err:
        raise FitError(f"{source}: malformed front ({err!r})") from err
    return PowerModel(doc, node, source)


def load_model(path: Path | str) -> PowerModel:
    """Read and validate a model file. Raises :class:`FitError` with a one-line reason."""
    path = Path(path)
    try:
        text = path.read_text()
    except FileNotFoundError as err:
        raise FitError(f"{path}: no such model file") from err
    except UnicodeDecodeError as err:
        raise FitError(f"{path}: not a text file; a model file is JSON") from err
    if len(text) > MAX_FILE_CHARS:
        raise FitError(f"{path}: {len(text)} characters; a model file is at most {MAX_FILE_CHARS}")
    try:
        doc = json.loads(text)
    except RecursionError as err:
        raise FitError(f"{path}: JSON nested too deeply; is it a powerfit model file?") from err
    except json.JSONDecodeError as err:
        raise FitError(f"{path}: not valid JSON ({err.msg} at line {err.lineno}); is it a powerfit model file?") from err
    except ValueError as err:             # a number of more digits than Python converts (4300)
        raise FitError(f"{path}: {str(err).split(';')[0]}; is it a powerfit model file?") from err
    return model_from_dict(doc, str(path))
