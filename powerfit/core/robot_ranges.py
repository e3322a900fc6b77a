"""The range of every value a robot description holds: what no robot's lies outside.

A robot file (or a recipe's ``battery:`` over one) is checked key by key here, before its
sections' own checks: a count is a whole number in a robot's range, a number no boolean, no
larger than any robot's and inside its quantity's physical range, a load and a voltage table
within a pack's. The same ranges bound the command-line options that stand for them
(``--capacity``, ``--v-max``, ``--omega-max``).
"""

from __future__ import annotations

from typing import Any

from powerfit.core.errors import ConfigError
from powerfit.core.numbers import brief, finite_number

__all__ = ["COUNT_RANGES", "MAX_LOAD_W", "MAX_NAME", "MAX_PHYSICAL", "RANGES", "check_nonneg", "check_numbers",
           "check_positive", "typed_value"]

#: the counts a description holds, and the range a robot's can take
COUNT_RANGES: dict[str, tuple[int, int]] = {
    "cells_series": (1, 64), "cells_parallel": (1, 64), "encoder_ticks_per_rev": (1, 10_000_000),
    "lidar_beams": (3, 100_000), "current_adc_bits": (1, 32)}
#: a number larger than this is no robot's (volts, amps, metres, kilograms, ohms, …)
MAX_PHYSICAL = 1e6
#: each quantity's physical range, where it is narrower than 0 .. MAX_PHYSICAL: no robot's lies
#: outside it (a 1e-300 m/s top speed would plan a path of 1e300 steps, a 1e-300 m wheel NaN torques,
#: a negative no-load current negative energy)
RANGES: dict[str, tuple[float, float]] = {
    "wheel_radius_m": (0.005, 2.0), "wheel_separation_m": (0.02, 10.0), "robot_radius_m": (0.02, 5.0),
    "mass_kg": (0.05, 1e4), "yaw_inertia_kgm2": (1e-6, 1e5), "effective_track_m": (0.02, 20.0),
    "planning_margin_m": (0.0, 2.0), "v_max_mps": (0.01, 50.0), "omega_max_radps": (0.01, 50.0),
    "wheel_accel_max_radps2": (0.01, 1e4), "torque_constant_nm_per_a": (1e-4, 100.0),
    "winding_resistance_ohm": (0.0, 1e3), "coulomb_friction_nm": (0.0, 1e4), "viscous_friction_nms": (0.0, 1e4),
    "wheel_inertia_kgm2": (0.0, 1e3), "idle_current_a": (0.0, 1e3), "no_load_current_a": (0.0, 1e3),
    "rolling_resistance": (0.0, 1.0), "scrub_torque_nm": (0.0, 1e5), "scrub_viscous_nms": (0.0, 1e5),
    "smoothing_radps": (1e-4, 10.0), "scrub_onset_rad_per_m": (0.0, 100.0),
    "capacity_ah": (1e-3, 1e5),               # 1 mAh (the smallest drone cell's 20) .. a truck's pack
    "internal_resistance_ohm": (0.0, 10.0), "cutoff_v": (0.5, 1e3), "lidar_range_min_m": (0.0, 100.0),
    "lidar_range_max_m": (0.1, 1e3), "lidar_rate_hz": (0.1, 100.0), "percentage_ros1_nominal_v": (0.5, 1e3),
    "slip_std": (0.0, 1.0), "lidar_noise_std_m": (0.0, 1.0), "current_noise_std_a": (0.0, 100.0),
    "voltage_noise_std_v": (0.0, 10.0), "current_vcc_v": (0.5, 50.0), "current_sensitivity_v_per_a": (1e-5, 10.0),
    "battery_rate_hz": (0.1, 1000.0), "battery_average_s": (0.0, 10.0), "wheelbase_m": (0.05, 10.0),
    "steer_max_rad": (0.01, 1.4),
}
#: the largest electronics load (W) and the longest robot name
MAX_LOAD_W, MAX_NAME = 1e5, 64


def typed_value(source: str, where: str, key: str, kind: str, value: Any) -> Any:
    """``value`` checked for what its section's own checks leave out: a count is a whole number
    in its range (2.5 beams, ``true`` cells), a number is no boolean and no larger than any
    robot's (:data:`MAX_PHYSICAL`), a capacity above its floor — one line naming the key. Numbers
    that are not numbers at all are the section's to refuse."""
    at = f"{source}: {where}.{key} = {brief(value)}"
    if kind == "int":
        lo, hi = COUNT_RANGES.get(key, (1, 1_000_000))
        if isinstance(value, bool) or not isinstance(value, int) or not lo <= value <= hi:
            raise ConfigError(f"{at}: must be a whole number from {lo} to {hi}")
    elif kind in ("float", "float | None") and value is not None:
        if isinstance(value, bool):
            raise ConfigError(f"{at}: must be a number, not true or false")
        if finite_number(value) and abs(float(value)) > MAX_PHYSICAL:
            raise ConfigError(f"{at}: larger than any robot's (at most {MAX_PHYSICAL:g} in its unit)")
        if key in RANGES and finite_number(value) and not RANGES[key][0] <= float(value) <= RANGES[key][1]:
            low, high = RANGES[key]
            raise ConfigError(f"{at}: must be {low:g} to {high:g}; no robot's is outside that")
    elif kind.startswith("dict") and isinstance(value, dict):     # loads_w: name -> watts
        for name, watts in value.items():
            if not (finite_number(watts) and 0 <= float(watts) <= MAX_LOAD_W):
                raise ConfigError(f"{source}: {where}.{key}.{brief(name)} = {brief(watts)}: must be 0 to "
                                  f"{MAX_LOAD_W:g} W")
    elif kind.startswith("tuple") and isinstance(value, list | tuple) and key.endswith("_v"):
        # (not numbers at all: the section's own check says so)
        if all(finite_number(v) for v in value) and not all(0 < float(v) <= 1e3 for v in value):
            raise ConfigError(f"{at}: volts, each above 0 and at most 1000")
    return value


def check_positive(owner: str, **values: float) -> None:
    for name, value in values.items():
        if not (finite_number(value) and value > 0):
            raise ConfigError(f"{owner}.{name} = {brief(value)}: must be a positive number")


def check_numbers(owner: str, **values: Any) -> None:
    """Each value a list of finite numbers (a table's column)."""
    for name, value in values.items():
        if not (isinstance(value, tuple | list) and all(finite_number(x) for x in value)):
            raise ConfigError(f"{owner}.{name} = {brief(value)}: must be a list of numbers")


def check_nonneg(owner: str, **values: float) -> None:
    for name, value in values.items():
        if not (finite_number(value) and value >= 0):
            raise ConfigError(f"{owner}.{name} = {brief(value)}: must be zero or positive")
