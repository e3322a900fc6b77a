"""Where a robot description's values come from, section by section, and what that means for its
simulated energy.

A description's ``provenance:`` section gives, for each of its sections, the basis of its values
and their source::

    provenance:
      geometry: {basis: published, source: "jackal_description's URDF"}
      motor: {basis: derived, source: "the husky_a200's calibration, scaled by mass and top speed"}

Bases, from the strongest: ``calibrated`` (solved against a real robot's logged power),
``figures`` (tuned to a real robot's published power figures), ``measured`` (measured by hand),
``published`` (a datasheet, a URDF, a manual), ``derived`` (scaled from another robot's
calibration), ``borrowed`` (another robot's values as they are), ``assumed`` (an engineering
guess). The power physics (motor, drivetrain, electronics, terrain) stand on real data where all
of them are calibrated, figures or measured; otherwise :func:`power_physics_note` gives the one
line that ``simulate``, ``fit``, ``nav`` and ``show`` say, once. Provenance is documentation: it
is no part of a description's digest.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from powerfit.core.errors import ConfigError
from powerfit.core.numbers import brief

__all__ = ["BASES", "ON_DATA", "POWER_SECTIONS", "Provenance", "power_physics_note", "provenance_from_dict"]

BASES = ("calibrated", "figures", "measured", "published", "derived", "borrowed", "assumed")
#: the bases that stand on a real robot's power
ON_DATA = ("calibrated", "figures", "measured")
#: the sections the simulator's power is computed from
POWER_SECTIONS = ("motor", "drivetrain", "electronics")
MAX_SOURCE = 400


@dataclass(frozen=True, slots=True)
class Provenance:
    """The basis of one section's values and where they come from."""

    basis: str
    source: str = ""

    def __post_init__(self) -> None:
        if self.basis not in BASES:
            raise ConfigError(f"provenance basis {brief(self.basis)}: choose {', '.join(BASES)}")
        if not (isinstance(self.source, str) and len(self.source) <= MAX_SOURCE):
            raise ConfigError(f"provenance source {brief(self.source)}: a line of text up to {MAX_SOURCE} characters")


def provenance_from_dict(raw: Any, source: str, sections: tuple[str, ...]) -> dict[str, Provenance]:
    """A ``provenance:`` section read, each key one of the description's ``sections``."""
    if not isinstance(raw, dict):
        raise ConfigError(f"{source}: section 'provenance' must map sections to {{basis: ..., source: ...}}")
    out = {}
    for key, value in raw.items():
        if key not in sections:
            raise ConfigError(f"{source}: provenance of {brief(key)}: no such section (sections: {', '.join(sections)})")
        if not isinstance(value, dict) or set(value) - {"basis", "source"} or "basis" not in value:
            raise ConfigError(f"{source}: provenance.{key} must be {{basis: {'|'.join(BASES)}, source: TEXT}}")
        try:
            out[str(key)] = Provenance(value["basis"], value.get("source", ""))
        except ConfigError as err:
            raise ConfigError(f"{source}: provenance.{key}: {err}") from err
    return out


def power_physics_note(name: str, provenance: dict[str, Provenance], has_terrain: bool = False) -> str | None:
    """One line where the description's power physics do not stand on a real robot's data (None
    where they do): which sections, on what basis, and what it means for the energy."""
    sections = (*POWER_SECTIONS, "terrain") if has_terrain else POWER_SECTIONS
    if not provenance:
        return (f"the {name}'s description states no provenance: its power physics ({', '.join(POWER_SECTIONS)}) "
                "are not known to be calibrated, and simulated energy is an estimate (give each section "
                "provenance: {basis: calibrated|measured|..., source: ...})")
    weak = {s: provenance[s].basis if s in provenance else "unstated" for s in sections
            if s not in provenance or provenance[s].basis not in ON_DATA}
    if not weak:
        return None
    said = ", ".join(f"{s} {b}" for s, b in weak.items())
    return (f"the {name}'s power physics are not all calibrated on data ({said}): its simulated energy is an "
            "estimate, and a model fitted on its simulated logs learns these values, not the robot's")
