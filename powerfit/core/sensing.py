"""What a robot measures and publishes: its sensors' characteristics (for the simulator's sensor
models and the ACS712 conversion) and its firmware's conventions (battery percentage, joint
velocity units), shared by ingest, the simulator and the ROS node."""

from __future__ import annotations

from dataclasses import dataclass
from enum import StrEnum
from typing import Any

import numpy as np

from powerfit.core.errors import ConfigError
from powerfit.core.numbers import brief, finite_number
from powerfit.core.robot_ranges import check_nonneg, check_positive

__all__ = ["Firmware", "Sensors", "WheelSpeedUnit"]


class WheelSpeedUnit(StrEnum):
    """What a firmware reports as a wheel's joint velocity."""

    radps = "radps"                 # rad/s of the wheel (TurtleBot3 ROS 1 firmware)
    mps = "mps"                     # m/s at the tyre (TurtleBot3 ROS 2 node)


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
    #: the battery monitor's rate (Hz), and the span (s) each of its readings averages: None for one
    #: period (an integrating monitor, or an ADC behind its anti-aliasing filter), 0 for the value at
    #: the instant
    battery_rate_hz: float = 30.0
    battery_average_s: float | None = None
    #: where the odometry's heading comes from: the wheel encoders (the TurtleBot3's firmware), or
    #: the IMU's yaw rate fused in (a skid-steer's tracks slip sideways whenever it yaws, so its
    #: encoders make a poor compass: Clearpath's Husky runs robot_localization's EKF on the gyro)
    odometry_heading: str = "encoders"

    @property
    def battery_window_s(self) -> float:
        """The span (s) each battery reading averages."""
        return 1.0 / self.battery_rate_hz if self.battery_average_s is None else float(self.battery_average_s)

    def acs712_current(self, counts: Any) -> np.ndarray:
        """Thesis eq. 2.1-2.3: I = (VCC/(2^bits - 1)·raw − VCC/2) / sensitivity (A, discharge positive)."""
        full = 2 ** self.current_adc_bits - 1
        return np.asarray((self.current_vcc_v / full * np.asarray(counts, float) - self.current_vcc_v / 2)
                          / self.current_sensitivity_v_per_a, float)

    def __post_init__(self) -> None:
        check_positive("sensors", encoder_ticks_per_rev=self.encoder_ticks_per_rev,
                  lidar_beams=self.lidar_beams, lidar_range_max_m=self.lidar_range_max_m,
                  lidar_rate_hz=self.lidar_rate_hz, current_vcc_v=self.current_vcc_v,
                  current_adc_bits=self.current_adc_bits,
                  current_sensitivity_v_per_a=self.current_sensitivity_v_per_a,
                  battery_rate_hz=self.battery_rate_hz)
        if self.battery_average_s is not None:
            check_nonneg("sensors", battery_average_s=self.battery_average_s)
        check_nonneg("sensors", slip_std=self.slip_std, imu_accel_noise_std=self.imu_accel_noise_std,
                imu_gyro_noise_std=self.imu_gyro_noise_std, lidar_noise_std_m=self.lidar_noise_std_m,
                current_noise_std_a=self.current_noise_std_a, voltage_noise_std_v=self.voltage_noise_std_v,
                lidar_range_min_m=self.lidar_range_min_m)
        for name in ("imu_accel_bias", "imu_gyro_bias"):
            if not finite_number(getattr(self, name)):
                raise ConfigError(f"sensors.{name} = {brief(getattr(self, name))}: must be a number")
        if not 0 <= self.lidar_range_min_m < self.lidar_range_max_m:
            raise ConfigError("sensors.lidar_range_min_m must lie in [0, lidar_range_max_m)")
        if self.odometry_heading not in ("encoders", "imu"):
            raise ConfigError(f"sensors.odometry_heading {brief(self.odometry_heading)}: choose encoders or imu")


@dataclass(frozen=True, slots=True)
class Firmware:
    """What the robot's firmware publishes, and how (the conventions ingest and the ROS node share).

    ``percentage_ros1_nominal_v``: the TurtleBot3 ROS 1 firmware reports ``voltage / 11.1`` as
    ``BatteryState.percentage``; ``percentage_ros2_v``: the ROS 2 node maps this voltage range
    linearly onto 0-100.
    """

    joint_velocity_ros1: WheelSpeedUnit = WheelSpeedUnit.radps
    joint_velocity_ros2: WheelSpeedUnit = WheelSpeedUnit.mps
    percentage_ros1_nominal_v: float = 11.1
    percentage_ros2_v: tuple[float, float] = (10.5, 12.3)

    def __post_init__(self) -> None:
        for name in ("joint_velocity_ros1", "joint_velocity_ros2"):
            try:
                object.__setattr__(self, name, WheelSpeedUnit(getattr(self, name)))
            except ValueError as err:
                raise ConfigError(f"firmware.{name} = {brief(getattr(self, name))}: choose "
                                  f"{', '.join(u.value for u in WheelSpeedUnit)}") from err
        check_positive("firmware", percentage_ros1_nominal_v=self.percentage_ros1_nominal_v)
        pair = self.percentage_ros2_v
        if not (isinstance(pair, tuple | list) and len(pair) == 2 and all(finite_number(x) for x in pair)
                and 0 < pair[0] < pair[1]):
            raise ConfigError(f"firmware.percentage_ros2_v = {brief(pair)}: "
                              "must be two increasing positive voltages")

    def battery_percentage(self, voltage_v: Any, *, ros2: bool) -> Any:
        """``BatteryState.percentage`` as the firmware fills it: 0-100 over a voltage range (ROS 2)
        or voltage over the nominal voltage (ROS 1, not a state of charge)."""
        if ros2:
            lo, hi = self.percentage_ros2_v
            return np.clip((voltage_v - lo) / (hi - lo), 0, 1) * 100.0
        return voltage_v / self.percentage_ros1_nominal_v

    def joint_velocity(self, wheel_radps: Any, wheel_radius_m: float, *, ros2: bool) -> Any:
        """A wheel's ``JointState.velocity`` as the firmware reports it."""
        unit = self.joint_velocity_ros2 if ros2 else self.joint_velocity_ros1
        return wheel_radps * wheel_radius_m if unit is WheelSpeedUnit.mps else wheel_radps
