"""The NMPC's parameter vector, declared once by name (as do-mpc's structured ``opt_p``).

A :class:`ParamLayout` lists the fields of the vector a controller is solved for — the state it
starts from, the move before, the local goal, the obstacle, limits — each with its size. From
that one declaration come the slices the CasADi build reads (:meth:`ParamLayout.view`) and the
numeric vector each solve passes (:meth:`ParamLayout.pack`), so the two can never disagree on
where a value lives. The first two fields are always the state ``x0`` and the move before
``u_prev``: the transcription reads them to roll out and to pin the first stage.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from powerfit.core.errors import ConfigError

__all__ = ["ParamLayout", "ParamView"]


class ParamView:
    """The fields of a symbolic (or numeric) parameter vector by name: ``p.goal``, ``p["goal"]``."""

    __slots__ = ("_fields",)

    def __init__(self, fields: dict[str, Any]) -> None:
        self._fields = fields

    def __getattr__(self, name: str) -> Any:
        try:
            return self._fields[name]
        except KeyError:
            raise AttributeError(f"the parameter layout has no field {name!r}; it has {', '.join(self._fields)}") \
                from None

    def __getitem__(self, name: str) -> Any:
        return self._fields[name]


@dataclass(frozen=True, slots=True)
class ParamLayout:
    """Named fields of a parameter vector, in order, with their sizes."""

    fields: tuple[tuple[str, int], ...]

    def __post_init__(self) -> None:
        names = [n for n, _ in self.fields]
        if names[:2] != ["x0", "u_prev"]:
            raise ConfigError(f"a parameter layout starts with x0 and u_prev, not {names[:2]}")
        if len(set(names)) != len(names) or any(size < 1 for _, size in self.fields):
            raise ConfigError(f"parameter layout {self.fields}: names must be unique and sizes >= 1")

    @classmethod
    def of(cls, **sizes: int) -> ParamLayout:
        """A layout from keyword sizes, in the order given: ``ParamLayout.of(x0=4, u_prev=2, goal=2)``."""
        return cls(tuple(sizes.items()))

    @property
    def size(self) -> int:
        return sum(n for _, n in self.fields)

    @property
    def slices(self) -> dict[str, slice]:
        out, at = {}, 0
        for name, n in self.fields:
            out[name] = slice(at, at + n)
            at += n
        return out

    def sizes(self) -> dict[str, int]:
        return dict(self.fields)

    def view(self, P: Any) -> ParamView:
        """The vector ``P`` (a CasADi symbol or a NumPy array) cut into its fields; a field of
        size 1 is a scalar element."""
        return ParamView({name: P[s.start] if s.stop - s.start == 1 else P[s]
                          for name, s in self.slices.items()})

    def pack(self, values: Mapping[str, Any]) -> np.ndarray:
        """The numeric vector of one solve: every field, each flattened to its size."""
        missing = [n for n, _ in self.fields if n not in values]
        extra = sorted(set(values) - {n for n, _ in self.fields})
        if missing or extra:
            raise ConfigError(f"parameters: missing {missing}, unknown {extra}")
        parts = []
        for name, n in self.fields:
            v = np.asarray(values[name], float).ravel()
            if v.size != n:
                raise ConfigError(f"parameter {name}: {v.size} values for a field of {n}")
            parts.append(v)
        return np.concatenate(parts)
