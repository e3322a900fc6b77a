"""Canonical column names of the training table, with their units.

Every stage speaks these names; physical units are part of the name.
"""

from __future__ import annotations

from typing import Final, NamedTuple

__all__ = [
    "ACC",
    "ALPHA",
    "COLUMNS",
    "CURRENT",
    "MOVING",
    "OMEGA",
    "ONSET_RATE_RADPS",
    "ONSET_SPEED_MPS",
    "POWER",
    "REGIMES",
    "SEGMENT",
    "SOC",
    "SPLIT",
    "TERRAIN_PREFIX",
    "THESIS_FEATURES",
    "TURNING",
    "VOLTAGE",
    "WHEEL_L",
    "WHEEL_R",
    "Column",
    "T",
    "V",
    "label_of",
    "unit_of",
]


class Column(NamedTuple):
    name: str
    unit: str
    description: str


T: Final = "t_s"
SEGMENT: Final = "segment"
SPLIT: Final = "split"
V: Final = "v_mps"
OMEGA: Final = "omega_radps"
WHEEL_L: Final = "wheel_left_radps"
WHEEL_R: Final = "wheel_right_radps"
ACC: Final = "a_mps2"
ALPHA: Final = "alpha_radps2"
MOVING: Final = "moving"
TURNING: Final = "turning"
SOC: Final = "soc"
VOLTAGE: Final = "voltage_v"
CURRENT: Final = "current_a"
POWER: Final = "power_w"

COLUMNS: Final[tuple[Column, ...]] = (
    Column(T, "s", "time since the first sample of the run"),
    Column(SEGMENT, "", "index of the gap-free segment the row belongs to"),
    Column(SPLIT, "", "'train' or 'val'"),
    Column(V, "m/s", "linear velocity (odometry twist)"),
    Column(OMEGA, "rad/s", "angular velocity (odometry twist)"),
    Column(WHEEL_L, "rad/s", "left wheel angular speed"),
    Column(WHEEL_R, "rad/s", "right wheel angular speed"),
    Column(ACC, "m/s^2", "linear acceleration"),
    Column(ALPHA, "rad/s^2", "angular acceleration"),
    Column(MOVING, "1", "share of the wheels that turn, 0..1 (smooth: tanh((u / 0.02 m/s)^2) per wheel)"),
    Column(TURNING, "1", "whether the robot yaws, 0..1 (smooth: tanh((omega / 0.05 rad/s)^2))"),
    Column(SOC, "1", "state of charge, 0..1"),
    Column(VOLTAGE, "V", "battery terminal voltage"),
    Column(CURRENT, "A", "battery current, discharge positive"),
    Column(POWER, "W", "electrical power drawn from the battery, discharge positive"),
)

#: Where :data:`MOVING` and :data:`TURNING` reach 0.76 (tanh 1): a wheel's ground speed and the
#: yaw rate. Below the slowest deliberate motion of the bundled robots (the Husky's wheel speeds
#: come in steps of 0.04 m/s) and above their odometry's noise at rest. See
#: :meth:`powerfit.core.robot.Geometry.onset`.
ONSET_SPEED_MPS: Final = 0.02
ONSET_RATE_RADPS: Final = 0.05

#: The operating regimes a wheeled table's rows fall in, from its onset columns and speed (see
#: :func:`powerfit.fit.coverage.regimes`); a fit reports how its training and held-out rows cover them.
REGIMES: Final = ("standing", "driving straight", "turning while driving", "turning in place")

#: Inputs of the thesis's Eureqa model (table 3.5), in its order.
THESIS_FEATURES: Final = (V, OMEGA, WHEEL_L, WHEEL_R, ACC, ALPHA, SOC)
#: A column (and model input) named ``terrain_<name>`` is 1 on terrain ``<name>`` and 0 elsewhere.
TERRAIN_PREFIX: Final = "terrain_"

_UNITS: Final = {c.name: c.unit for c in COLUMNS}


def unit_of(name: str) -> str:
    """Unit of a canonical column ('' for unitless, '?' for unknown names)."""
    return _UNITS.get(name, "?")


_WORDS: Final = {c.name: c.description.split(" (")[0].split(",")[0] for c in COLUMNS}


def label_of(name: str) -> str:
    """A column in words with its unit, for legends and axes: ``left wheel angular speed [rad/s]``
    (an unknown name is shown as it is)."""
    unit = _UNITS.get(name)
    words = _WORDS.get(name, name)
    return f"{words} [{unit}]" if unit and unit != "1" else words
