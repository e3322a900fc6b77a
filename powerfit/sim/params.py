"""Robot parameters: one frozen record, loaded from YAML and validated.

The same record serves the simulator and (later) the controller's limits. Values for the
TurtleBot3 Burger are in ``data/burger.yaml``; the power-related ones are calibrated design
targets, not measurements (see that file's comments).
"""

from __future__ import annotations

import dataclasses
import difflib
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from powerfit.errors import ConfigError

__all__ = [
    "Geometry", "Limits", "Motor", "Drivetrain", "Electronics", "Battery", "Sensors",
    "RobotParams", "load_robot", "default_robot", "BURGER",
]


def _positive(owner: str, **values: float) -> None:
    for name, value in values.items():
        if not (np.isfinite(value) and value > 0):
            raise ConfigError(f"{owner}.{name} = {value!r}: must be a positive number")


def _nonneg(owner: str, **values: float) -> None:
    for name, value in values.items():
        if not (np.isfinite(value) and value >= 0):
            raise ConfigError(f"{owner}.{name} = {value!r}: must be zero or positive")


@dataclass(frozen=True, slots=True)
class Geometry:
    wheel_radius_m: float = 0.033
    wheel_separation_m: float = 0.160
    robot_radius_m: float = 0.105
    mass_kg: float = 1.1
    yaw_inertia_kgm2: float = 0.0075

    def __post_init__(self) -> None:
        _positive("geometry", **dataclasses.asdict(self))


@dataclass(frozen=True, slots=True)
class Limits:
    """Command and wheel limits. ``wheel_limit_*`` is thesis table 3.7 (speed by supply voltage)."""

    v_max_mps: float = 0.2108
    omega_max_radps: float = 2.635
    wheel_accel_max_radps2: float = 12.0
    wheel_limit_voltage_v: tuple[float, ...] = (9.0, 11.1, 12.0)
    wheel_limit_radps: tuple[float, ...] = (4.92, 5.97, 6.39)

    def __post_init__(self) -> None:
        _positive("limits", v_max_mps=self.v_max_mps, omega_max_radps=self.omega_max_radps,
                  wheel_accel_max_radps2=self.wheel_accel_max_radps2)
        vv, ww = self.wheel_limit_voltage_v, self.wheel_limit_radps
        if len(vv) != len(ww) or len(vv) < 1 or any(b <= a for a, b in zip(vv, vv[1:])):
            raise ConfigError("limits.wheel_limit_voltage_v must increase and match "
                              f"limits.wheel_limit_radps in length (got {vv!r} and {ww!r})")
        _positive("limits", **{f"wheel_limit_radps[{i}]": w for i, w in enumerate(ww)})

    def wheel_limit(self, voltage_v: float | np.ndarray) -> np.ndarray:
        """Wheel speed limit (rad/s) at a supply voltage, interpolated in table 3.7."""
        return np.interp(voltage_v, self.wheel_limit_voltage_v, self.wheel_limit_radps)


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

    def __post_init__(self) -> None:
        _positive("motor", torque_constant_nm_per_a=self.torque_constant_nm_per_a,
                  winding_resistance_ohm=self.winding_resistance_ohm,
                  gear_efficiency=self.gear_efficiency, driver_efficiency=self.driver_efficiency)
        _nonneg("motor", coulomb_friction_nm=self.coulomb_friction_nm,
                viscous_friction_nms=self.viscous_friction_nms,
                wheel_inertia_kgm2=self.wheel_inertia_kgm2, idle_current_a=self.idle_current_a)
        for name in ("gear_efficiency", "driver_efficiency"):
            if getattr(self, name) > 1:
                raise ConfigError(f"motor.{name} = {getattr(self, name)}: an efficiency is at most 1")


@dataclass(frozen=True, slots=True)
class Drivetrain:
    """Ground contact: rolling resistance and the yaw scrub of tyres and caster when turning."""

    rolling_resistance: float = 0.02
    scrub_torque_nm: float = 0.2106
    scrub_viscous_nms: float = 0.01
    smoothing_radps: float = 0.05

    def __post_init__(self) -> None:
        _nonneg("drivetrain", rolling_resistance=self.rolling_resistance,
                scrub_torque_nm=self.scrub_torque_nm, scrub_viscous_nms=self.scrub_viscous_nms)
        _positive("drivetrain", smoothing_radps=self.smoothing_radps)


@dataclass(frozen=True, slots=True)
class Electronics:
    """Constant-power loads (W, at their own rails) behind one regulator."""

    loads_w: dict[str, float] = field(default_factory=lambda: {"sbc": 2.6, "lidar": 1.0, "opencr": 0.55})
    regulator_efficiency: float = 0.85

    def __post_init__(self) -> None:
        _nonneg("electronics.loads_w", **self.loads_w)
        _positive("electronics", regulator_efficiency=self.regulator_efficiency)
        if self.regulator_efficiency > 1:
            raise ConfigError(f"electronics.regulator_efficiency = {self.regulator_efficiency}: at most 1")

    @property
    def battery_side_w(self) -> float:
        return sum(self.loads_w.values()) / self.regulator_efficiency


@dataclass(frozen=True, slots=True)
class Battery:
    """Series LiPo pack; ``ocv_*`` is the open-circuit voltage of one cell against SoC."""

    cells_series: int = 3
    capacity_ah: float = 1.8
    internal_resistance_ohm: float = 0.12
    cutoff_v: float = 10.5
    ocv_soc: tuple[float, ...] = (0.0, 0.05, 0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9, 1.0)
    ocv_cell_v: tuple[float, ...] = (3.27, 3.61, 3.69, 3.73, 3.77, 3.80, 3.84, 3.87, 3.95, 4.02, 4.11, 4.20)

    def __post_init__(self) -> None:
        _positive("battery", cells_series=self.cells_series, capacity_ah=self.capacity_ah,
                  cutoff_v=self.cutoff_v)
        _nonneg("battery", internal_resistance_ohm=self.internal_resistance_ohm)
        s, v = self.ocv_soc, self.ocv_cell_v
        if len(s) != len(v) or len(s) < 2 or any(b <= a for a, b in zip(s, s[1:])):
            raise ConfigError("battery.ocv_soc must increase and match battery.ocv_cell_v in length")
        if s[0] != 0.0 or s[-1] != 1.0:
            raise ConfigError(f"battery.ocv_soc must run from 0 to 1 (got {s[0]}..{s[-1]})")
        if any(b < a for a, b in zip(v, v[1:])):
            raise ConfigError("battery.ocv_cell_v must not decrease with SoC")

    def ocv(self, soc: float | np.ndarray) -> np.ndarray:
        """Open-circuit pack voltage (V) at a state of charge (0..1)."""
        return self.cells_series * np.interp(soc, self.ocv_soc, self.ocv_cell_v)

    def soc_at_ocv(self, pack_v: float) -> float:
        """Inverse of :meth:`ocv` (for starting a run at a given voltage)."""
        return float(np.interp(pack_v / self.cells_series, self.ocv_cell_v, self.ocv_soc))


@dataclass(frozen=True, slots=True)
class Sensors:
    encoder_ticks_per_rev: int = 4096
    slip_std: float = 0.004
    imu_accel_noise_std: float = 0.02
    imu_gyro_noise_std: float = 0.002
    imu_accel_bias: float = 0.01
    imu_gyro_bias: float = 0.001
    lidar_beams: int = 360
    lidar_range_min_m: float = 0.12
    lidar_range_max_m: float = 3.5
    lidar_noise_std_m: float = 0.005
    lidar_rate_hz: float = 5.0
    current_vcc_v: float = 5.0
    current_adc_bits: int = 10
    current_sensitivity_v_per_a: float = 0.1
    current_noise_std_a: float = 0.03
    voltage_noise_std_v: float = 0.005

    def __post_init__(self) -> None:
        _positive("sensors", encoder_ticks_per_rev=self.encoder_ticks_per_rev,
                  lidar_beams=self.lidar_beams, lidar_range_max_m=self.lidar_range_max_m,
                  lidar_rate_hz=self.lidar_rate_hz, current_vcc_v=self.current_vcc_v,
                  current_adc_bits=self.current_adc_bits,
                  current_sensitivity_v_per_a=self.current_sensitivity_v_per_a)
        if not 0 <= self.lidar_range_min_m < self.lidar_range_max_m:
            raise ConfigError("sensors.lidar_range_min_m must lie in [0, lidar_range_max_m)")


@dataclass(frozen=True, slots=True)
class RobotParams:
    name: str = "turtlebot3_burger"
    geometry: Geometry = field(default_factory=Geometry)
    limits: Limits = field(default_factory=Limits)
    motor: Motor = field(default_factory=Motor)
    drivetrain: Drivetrain = field(default_factory=Drivetrain)
    electronics: Electronics = field(default_factory=Electronics)
    battery: Battery = field(default_factory=Battery)
    sensors: Sensors = field(default_factory=Sensors)

    def to_dict(self) -> dict[str, Any]:
        return dataclasses.asdict(self)


_SECTIONS = {f.name: f.type for f in dataclasses.fields(RobotParams) if f.name != "name"}
_SECTION_TYPES = {"geometry": Geometry, "limits": Limits, "motor": Motor, "drivetrain": Drivetrain,
                  "electronics": Electronics, "battery": Battery, "sensors": Sensors}


def _build(source: str, section: str, cls: type, raw: Any) -> Any:
    if not isinstance(raw, dict):
        raise ConfigError(f"{source}: section '{section}' must be a mapping, got {type(raw).__name__}")
    names = {f.name for f in dataclasses.fields(cls)}
    kwargs: dict[str, Any] = {}
    for key, value in raw.items():
        if key not in names:
            hint = difflib.get_close_matches(str(key), names, n=1)
            more = f"; did you mean '{hint[0]}'?" if hint else f"; known: {', '.join(sorted(names))}"
            raise ConfigError(f"{source}: unknown key '{section}.{key}'{more}")
        if isinstance(value, list):
            value = tuple(value)
        kwargs[key] = value
    try:
        return cls(**kwargs)
    except ConfigError as err:
        raise ConfigError(f"{source}: {err}") from err
    except TypeError as err:
        raise ConfigError(f"{source}: section '{section}': {err}") from err


def robot_from_dict(raw: Any, source: str = "<robot>") -> RobotParams:
    if not isinstance(raw, dict):
        raise ConfigError(f"{source}: a robot file is a mapping of sections "
                          f"({', '.join(_SECTION_TYPES)})")
    kwargs: dict[str, Any] = {}
    for key, value in raw.items():
        if key == "name":
            kwargs["name"] = str(value)
        elif key in _SECTION_TYPES:
            kwargs[key] = _build(source, key, _SECTION_TYPES[key], value or {})
        else:
            hint = difflib.get_close_matches(str(key), [*_SECTION_TYPES, "name"], n=1)
            more = f"; did you mean '{hint[0]}'?" if hint else ""
            raise ConfigError(f"{source}: unknown section '{key}'{more}")
    return RobotParams(**kwargs)


def load_robot(path: Path | str) -> RobotParams:
    """Load a robot parameter file; missing keys take the Burger's values."""
    path = Path(path)
    try:
        raw = yaml.safe_load(path.read_text())
    except FileNotFoundError as err:
        raise ConfigError(f"{path}: robot file not found") from err
    except yaml.YAMLError as err:
        raise ConfigError(f"{path}: not valid YAML ({str(err).splitlines()[0]})") from err
    return robot_from_dict(raw, str(path))


def default_robot() -> RobotParams:
    """The TurtleBot3 Burger shipped with the package."""
    text = resources.files("powerfit.sim").joinpath("data/burger.yaml").read_text()
    return robot_from_dict(yaml.safe_load(text), "burger.yaml")


BURGER = RobotParams()
