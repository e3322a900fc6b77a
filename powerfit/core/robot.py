"""The robot description: one frozen record per platform, loaded from YAML and validated.

Every stage takes this record instead of constants: geometry and drive type, limits, the
footprint (a disc of ``robot_radius_m``), the battery pack and its OCV curve, the sensors, and
the firmware's conventions. The kinematics (thesis eq. 3.5-3.6) and the sensor conversions
(ACS712, battery percentage, joint velocity units) are written here once.

Descriptions ship as package data in ``powerfit/data/robots/NAME.yaml`` and are chosen with
``--platform NAME|FILE.yaml``. The motor, drivetrain and electronics sections are the
simulator's *true* physics (calibrated design targets for the Burger, see its YAML); nothing
fitted reads them.
"""

from __future__ import annotations

import dataclasses
import difflib
import itertools
import re
from dataclasses import dataclass, field
from enum import Enum, StrEnum
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from powerfit.core.columns import ONSET_RATE_RADPS, ONSET_SPEED_MPS
from powerfit.core.errors import ConfigError
from powerfit.core.numbers import brief
from powerfit.core.provenance import Provenance, power_physics_note, provenance_from_dict
from powerfit.core.robot_ranges import MAX_NAME, check_nonneg, check_numbers, check_positive, typed_value
from powerfit.core.sensing import Firmware, Sensors, WheelSpeedUnit
from powerfit.core.terrain import TerrainPhysics
from powerfit.core.yamlio import load_yaml, read_text

__all__ = [
    "DEFAULT_PLATFORM", "Battery", "Drive", "Drivetrain", "Electronics", "Firmware", "Geometry",
    "Limits", "Motor", "RobotDescription", "Sensors", "WheelSpeedUnit", "bundled_platforms",
    "default_platform", "load_platform", "robot_from_dict",
]

#: A terrain's name: it becomes a column (``terrain_<name>``) and a model input.
TERRAIN_NAME = re.compile(r"[a-z][a-z0-9_]*")

#: The platform every command uses unless ``--platform`` names another.
DEFAULT_PLATFORM = "turtlebot3_burger"


class Drive(StrEnum):
    """How the wheels steer the body."""

    differential = "differential"   # two driven wheels and casters (TurtleBot3)
    skid_steer = "skid_steer"       # wheels on each side driven together, skidding when turning
    ackermann = "ackermann"         # a car: front wheels steered, rear axle driven (an F1TENTH car)


def _tanh_for(*values: Any) -> Any:
    """CasADi's tanh where a value is a CasADi symbol or matrix, else numpy's."""
    if any(type(x).__module__.startswith("casadi") for x in values):
        import casadi

        return casadi.tanh
    return np.tanh


@dataclass(frozen=True, slots=True)
class Geometry:
    """Wheels, track and footprint. ``effective_track_m`` is a skid-steer base's kinematic
    track (wider than the wheel separation, since the wheels skid when turning); ``None`` for a
    differential drive, whose track is the wheel separation."""

    wheel_radius_m: float = 0.033
    wheel_separation_m: float = 0.160
    robot_radius_m: float = 0.105
    mass_kg: float = 1.1
    yaw_inertia_kgm2: float = 0.0075
    drive: Drive = Drive.differential
    effective_track_m: float | None = None
    #: how far beyond its radius the planners keep the robot from walls: room for its tracking
    #: error at corners, which grows with its speed (the thesis's 0.055 m for a TurtleBot3)
    planning_margin_m: float = 0.055
    #: a car's (``drive: ackermann``) axle distance and steering limit: its tightest turn has the
    #: radius wheelbase / tan(steer_max), and it cannot turn in place
    wheelbase_m: float | None = None
    steer_max_rad: float | None = None

    def __post_init__(self) -> None:
        check_positive("geometry", wheel_radius_m=self.wheel_radius_m, wheel_separation_m=self.wheel_separation_m,
                  robot_radius_m=self.robot_radius_m, mass_kg=self.mass_kg,
                  yaw_inertia_kgm2=self.yaw_inertia_kgm2)
        check_nonneg("geometry", planning_margin_m=self.planning_margin_m)
        try:
            object.__setattr__(self, "drive", Drive(self.drive))
        except ValueError as err:
            raise ConfigError(f"geometry.drive = {brief(self.drive)}: choose "
                              f"{', '.join(d.value for d in Drive)}") from err
        if self.effective_track_m is not None:
            check_positive("geometry", effective_track_m=self.effective_track_m)
        car = (self.wheelbase_m, self.steer_max_rad)
        if (self.drive is Drive.ackermann) != (None not in car) or (self.drive is not Drive.ackermann and any(
                x is not None for x in car)):
            raise ConfigError("geometry: a car (drive: ackermann) gives wheelbase_m and steer_max_rad, and only a car "
                              f"does (drive {self.drive.value}, wheelbase_m {brief(car[0])}, steer_max_rad "
                              f"{brief(car[1])})")
        if self.wheelbase_m is not None and self.steer_max_rad is not None:
            check_positive("geometry", wheelbase_m=self.wheelbase_m, steer_max_rad=self.steer_max_rad)
            if not self.steer_max_rad < 1.4:
                raise ConfigError(f"geometry.steer_max_rad = {self.steer_max_rad:g}: a steering limit below 1.4 rad "
                                  "(80 degrees; a car's is 0.3-0.7)")

    @property
    def min_turn_radius_m(self) -> float:
        """The tightest turn's radius (m): a car's wheelbase / tan(steer_max); 0 for a base that
        turns in place."""
        if self.wheelbase_m is None or self.steer_max_rad is None:
            return 0.0
        return float(self.wheelbase_m / np.tan(self.steer_max_rad))

    def steerable(self, v_mps: Any, omega_radps: Any) -> Any:
        """The turn rate a car can make at speed ``v_mps``: ``omega_radps`` within ±|v|/R_min
        (numbers or arrays; unchanged for a base that turns in place)."""
        if self.drive is not Drive.ackermann:
            return omega_radps
        cap = np.abs(v_mps) / self.min_turn_radius_m
        return np.clip(omega_radps, -cap, cap)

    @property
    def track_m(self) -> float:
        """The track the kinematics use: the effective track of a skid-steer base, else the
        wheel separation."""
        return self.effective_track_m if self.effective_track_m is not None else self.wheel_separation_m

    def wheel_speeds(self, v_mps: Any, omega_radps: Any) -> tuple[Any, Any]:
        """(left, right) wheel speeds in rad/s for a body twist (thesis eq. 3.5-3.6)."""
        r, sep = self.wheel_radius_m, self.track_m
        return (2 * v_mps - omega_radps * sep) / (2 * r), (2 * v_mps + omega_radps * sep) / (2 * r)

    def derived_wheel_speeds(self, v_mps: Any, omega_radps: Any) -> tuple[Any, Any]:
        """What a table records as wheel speeds where the log has none: the kinematics' (thesis
        eq. 3.5-3.6) for a base whose two sides are driven apart, NaN for a car, whose one drive
        motor turns both rear wheels through a differential."""
        if self.drive is Drive.ackermann:
            nan = np.full(np.shape(v_mps), np.nan)
            return nan, nan.copy()
        return self.wheel_speeds(v_mps, omega_radps)

    def body_motion(self, left: Any, right: Any) -> tuple[Any, Any]:
        """(linear, angular) body motion from the ground motion of the left and right wheels:
        speeds in m/s give (m/s, rad/s), distances in m give (m, rad)."""
        return (left + right) / 2, (right - left) / self.track_m

    def onset(self, wheel_left_radps: Any, wheel_right_radps: Any, omega_radps: Any) -> tuple[Any, Any]:
        """(moving, turning), each 0..1: the share of the wheels that turn and whether the body
        yaws (the table's ``moving`` and ``turning`` columns; numbers, arrays or CasADi symbols).

        A DC drive's current follows its motors' torque, and part of that torque steps on as
        motion starts, whatever the speed: the gearbox's and tyres' dry (Coulomb) friction once a
        wheel turns, and a skid-steer's scrub once it turns in place (the real Husky draws about
        25 W at rest, 100-230 W driving straight and 400-570 W turning in place, almost whatever
        the rate). While it drives, the scrub builds with the tyres' slip angle instead (128 W at
        0.01 rad/s, 209 W at 0.17 rad/s at 0.46 m/s; see ``husky_a200.yaml``): ``turning`` alone
        prices a small correction at speed like a turn, a model weighs it by ``moving`` and the
        speed. Speeds and their squares cannot express a step in a few terms; these can. They
        are smooth (tanh of a square), so the NMPC's gradients exist at rest; they reach 0.76 at
        :data:`~powerfit.core.columns.ONSET_SPEED_MPS` (a wheel's ground speed) and
        :data:`~powerfit.core.columns.ONSET_RATE_RADPS`, 0.999 at twice those."""
        tanh = _tanh_for(wheel_left_radps, wheel_right_radps, omega_radps)
        r = self.wheel_radius_m
        moving = (tanh((r * wheel_left_radps / ONSET_SPEED_MPS) ** 2)
                  + tanh((r * wheel_right_radps / ONSET_SPEED_MPS) ** 2)) / 2
        return moving, tanh((omega_radps / ONSET_RATE_RADPS) ** 2)

    def twist(self, wheel_left_radps: Any, wheel_right_radps: Any) -> tuple[Any, Any]:
        """(v, omega) in m/s and rad/s from wheel speeds in rad/s."""
        r = self.wheel_radius_m
        return self.body_motion(r * wheel_left_radps, r * wheel_right_radps)


@dataclass(frozen=True, slots=True)
class Limits:
    """Command and wheel limits. ``wheel_limit_*`` is thesis table 3.7 (speed by supply voltage)."""

    v_max_mps: float = 0.2108
    omega_max_radps: float = 2.635
    wheel_accel_max_radps2: float = 12.0
    wheel_limit_voltage_v: tuple[float, ...] = (9.0, 11.1, 12.0)
    wheel_limit_radps: tuple[float, ...] = (4.92, 5.97, 6.39)

    def __post_init__(self) -> None:
        check_positive("limits", v_max_mps=self.v_max_mps, omega_max_radps=self.omega_max_radps,
                  wheel_accel_max_radps2=self.wheel_accel_max_radps2)
        vv, ww = self.wheel_limit_voltage_v, self.wheel_limit_radps
        check_numbers("limits", wheel_limit_voltage_v=vv, wheel_limit_radps=ww)
        if len(vv) != len(ww) or len(vv) < 1 or any(b <= a for a, b in itertools.pairwise(vv)):
            raise ConfigError("limits.wheel_limit_voltage_v must increase and match "
                              f"limits.wheel_limit_radps in length (got {brief(vv)} and {brief(ww)})")
        check_positive("limits", **{f"wheel_limit_radps[{i}]": w for i, w in enumerate(ww)})

    def wheel_limit(self, voltage_v: float | np.ndarray) -> np.ndarray:
        """Wheel speed limit (rad/s) at a supply voltage, interpolated in table 3.7."""
        return np.asarray(np.interp(voltage_v, self.wheel_limit_voltage_v, self.wheel_limit_radps))


@dataclass(frozen=True, slots=True)
class Motor:
    """One wheel's servo, referred to the wheel (output) shaft."""

    torque_constant_nm_per_a: float = 1.0
    winding_resistance_ohm: float = 9.0
    coulomb_friction_nm: float = 0.0678
    viscous_friction_nms: float = 0.00724
    gear_efficiency: float = 0.8
    wheel_inertia_kgm2: float = 2.0e-4
    idle_current_a: float = 0.048
    driver_efficiency: float = 0.92
    no_load_current_a: float = 0.0          # drawn while the wheel turns, whatever its load (gearbox, tracks)

    def __post_init__(self) -> None:
        check_positive("motor", torque_constant_nm_per_a=self.torque_constant_nm_per_a,
                  winding_resistance_ohm=self.winding_resistance_ohm,
                  gear_efficiency=self.gear_efficiency, driver_efficiency=self.driver_efficiency)
        check_nonneg("motor", coulomb_friction_nm=self.coulomb_friction_nm,
                viscous_friction_nms=self.viscous_friction_nms,
                wheel_inertia_kgm2=self.wheel_inertia_kgm2, idle_current_a=self.idle_current_a)
        for name in ("gear_efficiency", "driver_efficiency"):
            if getattr(self, name) > 1:
                raise ConfigError(f"motor.{name} = {getattr(self, name)}: an efficiency is at most 1")


@dataclass(frozen=True, slots=True)
class Drivetrain:
    """Ground contact: rolling resistance and the yaw scrub of tyres and caster when turning.

    The scrub moment is ``scrub_torque_nm·tanh(ω / (smoothing_radps + scrub_onset_rad_per_m·|v|))``
    plus the viscous part: at rest it saturates within ``smoothing_radps``; while driving, the
    tyres' lateral slip angle (about ω·ℓ/|v|, ℓ the contacts' distance ahead of the centre)
    sets it, so the yaw rate it takes to saturate grows with speed (0: Coulomb at any speed)."""

    rolling_resistance: float = 0.02
    scrub_torque_nm: float = 0.2106
    scrub_viscous_nms: float = 0.01
    smoothing_radps: float = 0.05
    scrub_onset_rad_per_m: float = 0.0

    def __post_init__(self) -> None:
        check_nonneg("drivetrain", rolling_resistance=self.rolling_resistance,
                scrub_torque_nm=self.scrub_torque_nm, scrub_viscous_nms=self.scrub_viscous_nms,
                scrub_onset_rad_per_m=self.scrub_onset_rad_per_m)
        check_positive("drivetrain", smoothing_radps=self.smoothing_radps)


@dataclass(frozen=True, slots=True)
class Electronics:
    """Constant-power loads (W, at their own rails) behind one regulator."""

    loads_w: dict[str, float] = field(default_factory=lambda: {"sbc": 2.6, "lidar": 1.0, "opencr": 0.55})
    regulator_efficiency: float = 0.85

    def __post_init__(self) -> None:
        check_nonneg("electronics.loads_w", **self.loads_w)
        check_positive("electronics", regulator_efficiency=self.regulator_efficiency)
        if self.regulator_efficiency > 1:
            raise ConfigError(f"electronics.regulator_efficiency = {self.regulator_efficiency}: at most 1")

    @property
    def battery_side_w(self) -> float:
        return sum(self.loads_w.values()) / self.regulator_efficiency


#: Open-circuit voltage of one cell against SoC (0, 0.05, 0.1, 0.2 … 1.0), per chemistry: the
#: widely used resting-voltage tables (LiPo/Li-ion 4.20 V full; LiFePO4's flat 3.2–3.3 V
#: plateau; a lead-acid cell 1.93–2.13 V, i.e. 11.6–12.8 V for a 12 V block at rest).
OCV_TABLES: dict[str, tuple[float, ...]] = {
    "lipo": (3.27, 3.61, 3.69, 3.73, 3.77, 3.80, 3.84, 3.87, 3.95, 4.02, 4.11, 4.20),
    "liion": (3.00, 3.30, 3.45, 3.55, 3.62, 3.67, 3.72, 3.79, 3.87, 3.96, 4.06, 4.20),
    "lifepo4": (2.50, 3.00, 3.15, 3.22, 3.25, 3.26, 3.27, 3.28, 3.30, 3.32, 3.34, 3.40),
    "lead_acid": (1.93, 1.94, 1.95, 1.97, 1.99, 2.01, 2.03, 2.05, 2.07, 2.09, 2.11, 2.13),
}
OCV_SOC: tuple[float, ...] = (0.0, 0.05, 0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9, 1.0)


@dataclass(frozen=True, slots=True)
class Battery:
    """A pack of ``cells_series`` × ``cells_parallel`` cells of one ``chemistry``;
    ``capacity_ah`` is the whole pack's. ``ocv_*`` is the open-circuit voltage of one cell
    against SoC; left empty, the chemistry's table (:data:`OCV_TABLES`)."""

    cells_series: int = 3
    capacity_ah: float = 1.8
    internal_resistance_ohm: float = 0.12
    cutoff_v: float = 10.5
    chemistry: str = "lipo"
    cells_parallel: int = 1
    ocv_soc: tuple[float, ...] = ()
    ocv_cell_v: tuple[float, ...] = ()

    def __post_init__(self) -> None:
        check_positive("battery", cells_series=self.cells_series, capacity_ah=self.capacity_ah,
                  cutoff_v=self.cutoff_v, cells_parallel=self.cells_parallel)
        check_nonneg("battery", internal_resistance_ohm=self.internal_resistance_ohm)
        if not isinstance(self.chemistry, str) or self.chemistry not in OCV_TABLES:
            raise ConfigError(f"battery.chemistry {brief(self.chemistry)}: choose {', '.join(OCV_TABLES)}")
        if not self.ocv_soc and not self.ocv_cell_v:
            object.__setattr__(self, "ocv_soc", OCV_SOC)
            object.__setattr__(self, "ocv_cell_v", OCV_TABLES[self.chemistry])
        s, v = self.ocv_soc, self.ocv_cell_v
        check_numbers("battery", ocv_soc=s, ocv_cell_v=v)
        if len(s) != len(v) or len(s) < 2 or any(b <= a for a, b in itertools.pairwise(s)):
            raise ConfigError("battery.ocv_soc must increase and match battery.ocv_cell_v in length")
        if s[0] != 0.0 or s[-1] != 1.0:
            raise ConfigError(f"battery.ocv_soc must run from 0 to 1 (got {s[0]}..{s[-1]})")
        if any(b < a for a, b in itertools.pairwise(v)):
            raise ConfigError("battery.ocv_cell_v must not decrease with SoC")
        if not (0.5 <= v[0] and v[-1] <= 10.0):
            raise ConfigError(f"battery.ocv_cell_v = {brief(v)}: one cell's volts, 0.5 to 10 (a Li-ion cell's "
                              "are 3 to 4.2)")
        if self.cutoff_v >= self.cells_series * v[-1]:
            raise ConfigError(f"battery.cutoff_v = {self.cutoff_v:g}: at or above the full pack's "
                              f"{self.cells_series * v[-1]:g} V ({self.cells_series} cells of {v[-1]:g} V); "
                              "the robot could never drive")

    @property
    def thesis_pack(self) -> bool:
        """The thesis's 3S LiPo, whose 12.3 -> 11.2 V runs and voltage map are calibrated for it."""
        return (self.chemistry, self.cells_series) == ("lipo", 3)

    @property
    def nominal_v(self) -> float:
        """The pack's voltage at half charge."""
        return float(self.ocv(0.5))

    def ocv(self, soc: float | np.ndarray) -> np.ndarray:
        """Open-circuit pack voltage (V) at a state of charge (0..1)."""
        return np.asarray(self.cells_series * np.interp(soc, self.ocv_soc, self.ocv_cell_v))

    def soc_at_ocv(self, pack_v: float) -> float:
        """Inverse of :meth:`ocv` (for starting a run at a given voltage)."""
        return float(np.interp(pack_v / self.cells_series, self.ocv_cell_v, self.ocv_soc))

    def ocv_under_load(self, terminal_v: Any, discharge_a: Any) -> np.ndarray:
        """The open-circuit voltage behind a terminal voltage measured under load: the sag across
        the internal resistance added back (a Husky at 15 A sags 0.75 V, which the flat lead-acid
        curve reads as 0.3 of SoC). A current that is not finite is taken as no load."""
        i = np.nan_to_num(np.asarray(discharge_a, float), nan=0.0, posinf=0.0, neginf=0.0)
        return np.asarray(np.asarray(terminal_v, float) + i * self.internal_resistance_ohm, float)


@dataclass(frozen=True, slots=True)
class RobotDescription:
    name: str = DEFAULT_PLATFORM
    geometry: Geometry = field(default_factory=Geometry)
    limits: Limits = field(default_factory=Limits)
    motor: Motor = field(default_factory=Motor)
    drivetrain: Drivetrain = field(default_factory=Drivetrain)
    electronics: Electronics = field(default_factory=Electronics)
    battery: Battery = field(default_factory=Battery)
    sensors: Sensors = field(default_factory=Sensors)
    firmware: Firmware = field(default_factory=Firmware)
    #: per terrain name, the drive parameters that ground changes (empty: one kind of floor)
    terrain: dict[str, TerrainPhysics] = field(default_factory=dict)
    #: per section, the basis of its values and their source (:mod:`powerfit.core.provenance`)
    provenance: dict[str, Provenance] = field(default_factory=dict)

    def __post_init__(self) -> None:
        for name in self.terrain:
            if not (isinstance(name, str) and TERRAIN_NAME.fullmatch(name)):
                raise ConfigError(f"terrain name {brief(name)}: lower-case letters, digits and _ (asphalt, "
                                  "sandy_loam): it names the model's terrain_<name> input")

    def on_terrain(self, name: str | None) -> RobotDescription:
        """The description with the drive parameters of terrain ``name`` (itself for None)."""
        if name is None:
            return self
        try:
            t = self.terrain[name]
        except KeyError as err:
            raise ConfigError(f"terrain {brief(name)}: the {self.name}'s description knows "
                              f"{', '.join(self.terrain) or 'no terrain'}") from err
        return dataclasses.replace(self, motor=dataclasses.replace(self.motor, **t.overrides("motor")),
                                   drivetrain=dataclasses.replace(self.drivetrain, **t.overrides("drivetrain")))

    def to_dict(self) -> dict[str, Any]:
        return dataclasses.asdict(self)

    def plain(self) -> dict[str, Any]:
        """The description as plain YAML/JSON values (choices as their names, tuples as lists):
        what :func:`load_platform` reads back as an equal description."""
        def plain(o: Any) -> Any:
            if isinstance(o, dict):
                return {k: plain(v) for k, v in o.items()}
            if isinstance(o, list | tuple):
                return [plain(v) for v in o]
            return o.value if isinstance(o, Enum) else o

        out: dict[str, Any] = plain(self.to_dict())
        if not out["terrain"]:              # one kind of floor: the file (and its digest) as before terrains
            del out["terrain"]
        if not out["provenance"]:
            del out["provenance"]
        for section, keys in _OMITTED_AT_DEFAULT.items():   # likewise the settings added since
            for key in keys:
                if out[section][key] == getattr(_SECTION_TYPES[section](), key):
                    del out[section][key]
        return out

    def digest(self) -> str:
        """A SHA-256 of the description's values: two descriptions with one digest are the same robot."""
        import hashlib
        import json

        values = self.plain()
        values.pop("provenance", None)      # documentation, not the robot
        return hashlib.sha256(json.dumps(values, sort_keys=True).encode()).hexdigest()

    def power_physics_note(self) -> str | None:
        """One line where the power physics do not stand on a real robot's data (see
        :func:`powerfit.core.provenance.power_physics_note`), else None."""
        return power_physics_note(self.name, self.provenance, bool(self.terrain))

    def dump(self) -> str:
        """The description as a YAML file that :func:`load_platform` reads back exactly."""
        return str(yaml.safe_dump(self.plain(), sort_keys=False))


#: settings a description gained after descriptions were digested: left out of its plain form
#: (its file and digest) while at their defaults, so that a model fitted before keeps its robot
_OMITTED_AT_DEFAULT = {"sensors": ("battery_rate_hz", "battery_average_s"), "geometry": ("wheelbase_m", "steer_max_rad")}

_SECTION_TYPES: dict[str, type] = {
    "geometry": Geometry, "limits": Limits, "motor": Motor, "drivetrain": Drivetrain,
    "electronics": Electronics, "battery": Battery, "sensors": Sensors, "firmware": Firmware}


def section_changes(source: str, section: str, raw: Any) -> dict[str, Any]:
    """A part of a section (a recipe's ``battery:`` over its robot's), each key checked as a robot
    file's is, its lists as tuples."""
    if not isinstance(raw, dict):
        raise ConfigError(f"{source}: '{section}' must be a mapping of the robot description's {section} keys")
    return _checked(source, section, _SECTION_TYPES[section], raw)


def _checked(source: str, section: str, cls: type, raw: dict[Any, Any]) -> dict[str, Any]:
    """``raw``'s keys, each known to ``cls`` and checked (:func:`typed_value`), its lists as tuples."""
    kinds = {f.name: str(f.type) for f in dataclasses.fields(cls)}
    out: dict[str, Any] = {}
    for key, value in raw.items():
        if key not in kinds:
            hint = difflib.get_close_matches(str(key), kinds, n=1)
            more = f"; did you mean '{hint[0]}'?" if hint else f"; known: {', '.join(sorted(kinds))}"
            raise ConfigError(f"{source}: unknown key {brief(key)} in section '{section}'{more}")
        value = typed_value(source, section, key, kinds[key], value)
        out[key] = tuple(value) if isinstance(value, list) else value
    return out


def _build(source: str, section: str, cls: type, raw: Any) -> Any:
    if not isinstance(raw, dict):
        raise ConfigError(f"{source}: section '{section}' must be a mapping, got {type(raw).__name__}")
    kwargs = _checked(source, section, cls, raw)
    try:
        return cls(**kwargs)
    except ConfigError as err:
        raise ConfigError(f"{source}: {err}") from err
    except TypeError as err:
        raise ConfigError(f"{source}: section '{section}': {err}") from err


def robot_from_dict(raw: Any, source: str = "<robot>") -> RobotDescription:
    if not isinstance(raw, dict):
        raise ConfigError(f"{source}: a robot file is a mapping of sections "
                          f"({', '.join(_SECTION_TYPES)})")
    kwargs: dict[str, Any] = {}
    for key, value in raw.items():
        if key == "name":
            value = str(value) if isinstance(value, int | float) and not isinstance(value, bool) else value
            if not (isinstance(value, str) and 0 < len(value) <= MAX_NAME and value.isprintable()):
                raise ConfigError(f"{source}: name {brief(value)}: the robot's name, 1 to {MAX_NAME} printable "
                                  "characters")
            kwargs["name"] = value
        elif key == "terrain":
            if not isinstance(value, dict):
                raise ConfigError(f"{source}: section 'terrain' must map terrain names to their drive parameters, "
                                  f"got {type(value).__name__}")
            kwargs["terrain"] = {k: _build(source, f"terrain.{k}", TerrainPhysics, v or {}) for k, v in value.items()}
        elif key in _SECTION_TYPES:
            kwargs[key] = _build(source, key, _SECTION_TYPES[key], value or {})
        elif key == "provenance":
            kwargs["provenance"] = provenance_from_dict(value, source, (*_SECTION_TYPES, "terrain"))
        else:
            hint = difflib.get_close_matches(str(key), [*_SECTION_TYPES, "name", "terrain", "provenance"], n=1)
            more = f"; did you mean '{hint[0]}'?" if hint else ""
            raise ConfigError(f"{source}: unknown section {brief(key)}{more}")
    try:
        return RobotDescription(**kwargs)
    except ConfigError as err:                 # (a check across sections: name the file)
        raise ConfigError(f"{source}: {err}") from err


def _robots_dir() -> Any:
    return resources.files("powerfit").joinpath("data", "robots")


def bundled_platforms() -> tuple[str, ...]:
    """Names of the robot descriptions shipped with powerfit."""
    return tuple(sorted(p.name[:-5] for p in _robots_dir().iterdir() if p.name.endswith(".yaml")))


def load_platform(platform: str | Path | None = None) -> RobotDescription:
    """A bundled robot description by name (``turtlebot3_burger``), or a YAML file by path.

    Sections and keys a file leaves out take the Burger's values.
    """
    if platform is None:
        platform = DEFAULT_PLATFORM
    text = str(platform)
    if text in bundled_platforms():
        source = f"{text}.yaml"
        raw_text = _robots_dir().joinpath(source).read_text()
    else:
        path = Path(platform)
        try:
            found = path.suffix.lower() in (".yaml", ".yml") and path.is_file()
        except (OSError, ValueError):       # a name the file system cannot hold
            found = False
        if not found:
            hint = difflib.get_close_matches(text, bundled_platforms(), n=1)
            more = f"did you mean '{hint[0]}'?" if hint else f"bundled: {', '.join(bundled_platforms())}"
            raise ConfigError(f"--platform {text!r}: no such robot description file or bundled platform; {more}")
        source = str(path)
        try:
            raw_text = read_text(path)
        except OSError as err:
            raise ConfigError(f"{path}: cannot read the robot description ({err})") from err
    try:
        raw = load_yaml(raw_text, source)
    except yaml.YAMLError as err:
        raise ConfigError(f"{source}: not valid YAML ({str(err).splitlines()[0]})") from err
    return robot_from_dict(raw, source)


def default_platform() -> RobotDescription:
    """The TurtleBot3 Burger shipped with the package."""
    return load_platform(DEFAULT_PLATFORM)
