"""The model file's schema (version 1), described once: TypedDicts for the code that reads and
writes it, and :func:`validate_document` for a file from anywhere. A field that the commands read
is checked here, so that a tampered or truncated file is refused in one line rather than
failing later inside ``show``, ``export`` or ``nav``."""

from __future__ import annotations

from typing import Any, NotRequired, TypedDict

from powerfit.core import columns as C
from powerfit.core.errors import FitError
from powerfit.core.numbers import brief, finite_number
from powerfit.model.expr import MAX_EXPRESSION_CHARS

__all__ = ["EngineInfo", "FrontMember", "InputSpec", "Metrics", "ModelDocument", "SafetyInfo", "TargetSpec",
           "validate_document"]

#: The largest |value| a target's range may claim (W, A, ...): far beyond any robot, below overflow.
MAX_TARGET = 1e9


class Metrics(TypedDict):
    """Scores on a split; ``None`` where the value was not finite when fitted."""

    r2: float | None
    mse: float | None
    mae: float | None
    max_error: float | None
    mape: float | None


class SafetyInfo(TypedDict):
    safe: bool
    reasons: list[str]
    notes: list[str]
    pole: dict[str, float] | None
    max_abs: float


class FrontMember(TypedDict):
    expression: str                       # physical units
    expression_normalized: str
    expression_engine: NotRequired[str]
    complexity: int
    length: NotRequired[int]
    train: Metrics
    val: Metrics
    eval_ns_per_point: NotRequired[float]
    safety: SafetyInfo


class TargetSpec(TypedDict):
    name: str
    unit: str
    min: float
    max: float


class InputSpec(TypedDict):
    name: str
    unit: str
    min: NotRequired[float]
    max: NotRequired[float]


class EngineInfo(TypedDict):
    name: str
    version: str
    parameters: NotRequired[dict[str, Any]]
    seed: NotRequired[int]
    operators: NotRequired[list[str]]


class ModelDocument(TypedDict):
    schema_version: int
    target: TargetSpec
    inputs: list[InputSpec]
    normalization: dict[str, Any]
    expression: str | None                # the selected member's, physical units
    expression_normalized: str | None
    selected: int | None
    front: list[FrontMember]
    envelope: dict[str, list[float]]      # name -> [lo, hi], physical units
    engine: EngineInfo
    data: dict[str, Any]                  # table path, sha256, rows ...
    platform: dict[str, Any] | None       # the robot it was fitted for: name, sha256 of its description
    baselines: NotRequired[list[dict[str, Any]]]
    selection: NotRequired[dict[str, Any]]
    envelope_margin: NotRequired[float]
    search: NotRequired[dict[str, Any]]
    settings: NotRequired[dict[str, Any]]
    created: NotRequired[str]
    powerfit_version: NotRequired[str]
    coverage: NotRequired[dict[str, Any]]     # regimes: the operating regimes' rows and shares, train / val


def _fail(source: str, where: str, want: str) -> FitError:
    return FitError(f"{source}: {where} must be {want}; is the file from `powerfit fit`?")


def _number(v: Any, source: str, where: str, *, nullable: bool = False) -> None:
    if v is None and nullable:
        return
    if not finite_number(v):
        raise _fail(source, where, "a finite number" + (" or null" if nullable else ""))


def _mapping(v: Any, source: str, where: str) -> dict[str, Any]:
    if not isinstance(v, dict):
        raise _fail(source, where, "an object")
    return v


def _text(v: Any, source: str, where: str, limit: int = 200) -> None:
    if not isinstance(v, str) or len(v) > limit:
        raise _fail(source, where, f"text of at most {limit} characters")


def _metrics(v: Any, source: str, where: str) -> None:
    """Scores: numbers (NaN or inf in memory, null in the file, where a member overflowed)."""
    m = _mapping(v, source, where)
    for key in ("r2", "mse", "mae", "max_error", "mape"):
        if key not in m:
            raise _fail(source, f"{where}.{key}", "present")
        if not _score(m[key]):
            raise _fail(source, f"{where}.{key}", "a number or null")
    for key in ("nmae", "mape_floor", "mape_rows"):          # newer scores, absent from older files
        if not _score(m.get(key)):
            raise _fail(source, f"{where}.{key}", "a number or null")


def _score(v: Any) -> bool:
    """A score as the file may hold it: null, a float (NaN and inf where a member overflowed), or
    a number a float holds."""
    return v is None or (isinstance(v, float) and not isinstance(v, bool)) or finite_number(v)


def validate_document(doc: Any, source: str) -> ModelDocument:
    """``doc`` checked against the schema (types, ranges, the selected index); expressions are
    parsed separately, by the whitelist parser."""
    d = _mapping(doc, source, "the model file")
    for key in ("target", "inputs", "expression", "front", "envelope", "engine", "data", "selected", "normalization"):
        if key not in d:
            raise FitError(f"{source}: model file lacks '{key}'; is it from `powerfit fit`?")
    t = _mapping(d["target"], source, "target")
    _text(t.get("name"), source, "target.name", 64)
    _text(t.get("unit", ""), source, "target.unit")
    for key in ("min", "max"):
        _number(t.get(key), source, f"target.{key}")
        if abs(t[key]) > MAX_TARGET:
            raise _fail(source, f"target.{key} ({t[key]:.3g})", f"within ±{MAX_TARGET:.0e}")
    if not isinstance(d["inputs"], list) or not d["inputs"]:
        raise _fail(source, "inputs", "a non-empty list")
    for i, spec in enumerate(d["inputs"]):
        s = _mapping(spec, source, f"inputs[{i}]")
        _text(s.get("name"), source, f"inputs[{i}].name", 64)
        _text(s.get("unit", ""), source, f"inputs[{i}].unit")
    env = _mapping(d["envelope"], source, "envelope")
    for name, box in env.items():
        if not (isinstance(box, list) and len(box) == 2):
            raise _fail(source, f"envelope.{name}", "[lo, hi]")
        _number(box[0], source, f"envelope.{name}[0]")
        _number(box[1], source, f"envelope.{name}[1]")
        if box[0] > box[1]:
            raise _fail(source, f"envelope.{name} ({box[0]} > {box[1]})", "[lo, hi] with lo <= hi")
    plat = d.get("platform")
    if plat is not None:
        p = _mapping(plat, source, "platform")
        _text(p.get("name"), source, "platform.name", 128)
        if p.get("sha256") is not None:
            _text(p.get("sha256"), source, "platform.sha256", 64)
    front = d["front"]
    if not isinstance(front, list):
        raise _fail(source, "front", "a list")
    for k, m in enumerate(front):
        mm = _mapping(m, source, f"front[{k}]")
        _text(mm.get("expression"), source, f"front[{k}].expression", MAX_EXPRESSION_CHARS)
        if isinstance(mm.get("complexity"), bool) or not isinstance(mm.get("complexity"), int):
            raise _fail(source, f"front[{k}].complexity", "a whole number")
        _metrics(mm.get("train"), source, f"front[{k}].train")
        _metrics(mm.get("val"), source, f"front[{k}].val")
        ns = mm.get("eval_ns_per_point")
        if ns is not None and not (finite_number(ns) and ns >= 0):
            raise _fail(source, f"front[{k}].eval_ns_per_point", "a number >= 0 or null")
        safety = _mapping(mm.get("safety"), source, f"front[{k}].safety")
        reasons = safety.get("reasons", [])
        if not isinstance(safety.get("safe"), bool) or not isinstance(reasons, list) \
                or not all(isinstance(r, str) and len(r) <= 500 for r in reasons):
            raise _fail(source, f"front[{k}].safety", "an object with safe (true/false) and reasons (a list of text)")
    sel = d["selected"]
    if sel is not None and (isinstance(sel, bool) or not isinstance(sel, int) or not 0 <= sel < len(front)):
        raise _fail(source, f"selected ({brief(sel)})", f"null or a member index 0..{len(front) - 1}")
    if sel is not None and d["expression"] is None:
        raise _fail(source, "expression", "the selected member's expression")
    eng = _mapping(d["engine"], source, "engine")
    _text(eng.get("name"), source, "engine.name", 64)
    _text(str(eng.get("version", "")), source, "engine.version", 64)
    _whole(_mapping(d["data"], source, "data").get("rows"), source, "data.rows")
    _mapping(d["normalization"], source, "normalization")
    _mapping(d.get("selection", {}), source, "selection")
    for k, b in enumerate(_list(d.get("baselines", []), source, "baselines")):
        bb = _mapping(b, source, f"baselines[{k}]")
        _text(bb.get("name"), source, f"baselines[{k}].name", 100)
        _metrics(bb.get("val"), source, f"baselines[{k}].val")
        for name, score in _mapping(bb.get("val_by", {}), source, f"baselines[{k}].val_by").items():
            if not _score(_mapping(score, source, f"baselines[{k}].val_by.{name}").get("r2")):
                raise _fail(source, f"baselines[{k}].val_by.{name}.r2", "a number or null")
    _held_out(d, source)
    if "coverage" in d:
        _coverage(d["coverage"], source)
    return d  # type: ignore[return-value]


def _held_out(d: dict[str, Any], source: str) -> None:
    """The selected member's scores per held-out run and per terrain (``predict`` takes its energy
    band from the runs' energy errors)."""
    for k, r in enumerate(_list(d.get("validation_runs", []), source, "validation_runs")):
        rr = _mapping(r, source, f"validation_runs[{k}]")
        for key in ("run", "rows"):
            _whole(rr.get(key), source, f"validation_runs[{k}].{key}")
        _text(rr.get("source", ""), source, f"validation_runs[{k}].source", 4096)
        for key in ("r2", "nmae", "mae"):
            if not _score(rr.get(key)):
                raise _fail(source, f"validation_runs[{k}].{key}", "a number or null")
        _number(rr.get("energy_error"), source, f"validation_runs[{k}].energy_error", nullable=True)
    for name, score in _mapping(d.get("validation_terrains", {}), source, "validation_terrains").items():
        sc = _mapping(score, source, f"validation_terrains.{name}")
        _whole(sc.get("rows"), source, f"validation_terrains.{name}.rows")
        for key in ("r2", "nmae", "mse"):
            if not _score(sc.get(key)):
                raise _fail(source, f"validation_terrains.{name}.{key}", "a number or null")


def _list(v: Any, source: str, where: str, limit: int = 100_000) -> list[Any]:
    if v is None:
        return []
    if not isinstance(v, list) or len(v) > limit:
        raise _fail(source, where, f"a list of at most {limit}")
    return v


def _whole(v: Any, source: str, where: str) -> None:
    if isinstance(v, bool) or not isinstance(v, int) or not 0 <= v <= 1 << 53:
        raise _fail(source, where, "a whole number >= 0")


def _coverage(v: Any, source: str) -> None:
    """The regimes' rows and shares (``show`` prints them, and the warnings it derives from them:
    the stored warning texts are never printed from a file)."""
    regimes = _mapping(v, source, "coverage").get("regimes")
    if not isinstance(regimes, list) or len(regimes) > len(C.REGIMES):
        raise _fail(source, "coverage.regimes", f"a list of at most {len(C.REGIMES)} regimes")
    for k, r in enumerate(regimes):
        rr = _mapping(r, source, f"coverage.regimes[{k}]")
        if rr.get("regime") not in C.REGIMES:
            raise _fail(source, f"coverage.regimes[{k}].regime", "one of " + ", ".join(C.REGIMES))
        for key in ("train_rows", "val_rows"):
            if isinstance(rr.get(key), bool) or not isinstance(rr.get(key), int) or rr[key] < 0:
                raise _fail(source, f"coverage.regimes[{k}].{key}", "a whole number >= 0")
        for key in ("train_share", "val_share"):
            _number(rr.get(key), source, f"coverage.regimes[{k}].{key}")
            if not 0 <= rr[key] <= 1:
                raise _fail(source, f"coverage.regimes[{k}].{key}", "a share between 0 and 1")
