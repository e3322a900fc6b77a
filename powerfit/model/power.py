"""The power model as the stages downstream of the fit use it: one typed value, built once.

A :class:`PowerFunction` holds the model's CasADi function twice — exact (clamped to its
envelope: predictions, energy planning, reports) and the controller's copy (each |x| smoothed,
``CONTROLLER_SMOOTH_ABS``: the NMPC needs derivatives everywhere) — with its inputs, the input
box its data covered, the band of its energy predictions from its own validation, the file it
came from with its digest, and the robot it belongs to where that is known. It is made from a
model JSON or a ``.casadi`` Function file by :func:`powerfit.export.load_power`, once per drive,
and handed to the NMPC, prediction, energy planning and the reports; nothing reads the file again.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any, Protocol

import numpy as np

if TYPE_CHECKING:
    import casadi

    from powerfit.core.robot import RobotDescription

__all__ = ["CONTROLLER_SMOOTH_ABS", "PowerCallable", "PowerFunction", "energy_band", "training_regimes", "validation_residuals"]

#: The controller's copy of a power model replaces |x| by sqrt(x^2 + eps^2) with this eps: Ipopt
#: needs derivatives everywhere, and the difference is at most eps per |.| term (~0.02 W for
#: fitted models).
CONTROLLER_SMOOTH_ABS = 0.01


class PowerCallable(Protocol):
    """What prediction and planning call: a function of named canonical inputs (``v_mps``,
    ``omega_radps``, ...) to watts, as a CasADi ``Function`` is (or the simulator's true power,
    for the bounds); called with numbers, arrays or CasADi symbols in its input order."""

    def n_in(self) -> int: ...

    def name_in(self, i: int) -> str: ...

    def __call__(self, *args: Any) -> Any: ...


@dataclass(frozen=True)
class PowerFunction:
    """A power model, ready for a controller and for predictions (see the module docstring)."""

    function: casadi.Function            # exact, clamped to the envelope (W from canonical inputs)
    controller: casadi.Function          # the same with |x| smoothed, for the NMPC
    inputs: tuple[str, ...]
    envelope: dict[str, tuple[float, float]]   # the input box its data covered (empty for a .casadi file)
    band: tuple[float, str]              # (± share, how it was found) of its energy predictions
    source: Path
    sha256: str
    platform: str | None = None          # the robot it was fitted for, where known
    platform_sha256: str | None = None   # the digest of that robot's description, where the file records it
    #: the terrains it was fitted across (its table's ``terrain_<name>`` inputs, used by the
    #: expression or not: a class it left out is priced as the others it does not tell apart)
    terrains: tuple[str, ...] = ()
    #: the RMS residual (W) of its validation rows on each terrain, and overall under "" (what
    #: the model file records; empty for a .casadi file): how far a measurement strays from it
    residual_w: dict[str, float] = field(default_factory=dict)
    #: the share of its training rows in each motion regime (``fit.coverage.REGIMES``; empty when
    #: the file does not say): where the model has seen enough to be believed
    regime_share: dict[str, float] = field(default_factory=dict)

    @property
    def band_frac(self) -> float:
        return self.band[0]

    def fitted_for_other(self, platform: RobotDescription) -> str | None:
        """Why this model is not ``platform``'s (naming both), or None when it is or cannot be told
        (a file that records no robot)."""
        if self.platform is None or self.platform == platform.name:
            return None
        return (f"{self.source} was fitted for the {self.platform}, not the {platform.name}: its watts are another "
                f"robot's")

    def description_changed(self, platform: RobotDescription) -> str | None:
        """A note when the model is of this robot's name but was fitted on another version of its
        description (its values changed since), else None."""
        if self.platform != platform.name or self.platform_sha256 is None or self.platform_sha256 == platform.digest():
            return None
        return (f"{self.source} was fitted for a {platform.name} description whose values differ from this one's "
                "(edited since?); its predictions are of the robot as it was")


def energy_band(doc: dict[str, Any] | None) -> tuple[float, str]:
    """A model's relative energy band from its validation: the largest whole-run energy error it
    made on held-out runs, else its validation NMAE, else ±10 % assumed, said so."""
    if not doc:
        return 0.1, "no validation record: ±10 % assumed"
    runs = [r for r in doc.get("validation_runs", []) if r.get("energy_error") is not None]
    if len(runs) >= 2:
        worst = max(abs(float(r["energy_error"])) for r in runs)
        return worst, f"±{worst * 100:.1f} %: the largest whole-run energy error on {len(runs)} held-out runs"
    sel = doc.get("selected")
    val = doc["front"][sel]["val"] if sel is not None else {}
    nmae = val.get("nmae")
    if nmae is not None and np.isfinite(nmae):
        return float(nmae), f"±{nmae * 100:.1f} %: the validation NMAE (no held-out runs to score whole runs on)"
    return 0.1, "no validation score: ±10 % assumed"


def validation_residuals(doc: dict[str, Any] | None) -> dict[str, float]:
    """A model document's RMS validation residual (W) per terrain and overall (key ""), from its
    validation scores; values that are not finite and non-negative are left out."""
    from powerfit.core.numbers import finite_number

    out: dict[str, float] = {}
    if not doc:
        return out
    sel = doc.get("selected")
    try:
        mse = doc["front"][sel]["val"].get("mse") if sel is not None else None
    except (KeyError, IndexError, TypeError, AttributeError):
        mse = None
    if finite_number(mse) and float(mse) >= 0:        # type: ignore[arg-type]
        out[""] = float(np.sqrt(float(mse)))         # type: ignore[arg-type]
    per = doc.get("validation_terrains")
    if isinstance(per, dict):
        for name, score in per.items():
            m = score.get("mse") if isinstance(score, dict) else None
            if isinstance(name, str) and finite_number(m) and float(m) >= 0:     # type: ignore[arg-type]
                out[name] = float(np.sqrt(float(m)))                           # type: ignore[arg-type]
    return out


def training_regimes(doc: dict[str, Any] | None) -> dict[str, float]:
    """A model document's share of training rows per motion regime (its ``coverage``)."""
    from powerfit.core.numbers import finite_number

    cov = doc.get("coverage") if doc else None
    rows = cov.get("regimes") if isinstance(cov, dict) else None
    out: dict[str, float] = {}
    for r in rows if isinstance(rows, list) else []:
        share = r.get("train_share") if isinstance(r, dict) else None
        if isinstance(r, dict) and isinstance(r.get("regime"), str) and finite_number(share):
            out[r["regime"]] = float(share)              # type: ignore[arg-type]
    return out
