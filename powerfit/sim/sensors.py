"""Sensor models, computed from the simulator's ground-truth :class:`~powerfit.sim.robot.Trace`.

Each function samples the trace at a sensor's rate and adds that sensor's imperfections,
vectorised over the whole run:

* encoders: 4096 ticks/rev, quantised wheel angles; odometry integrates tick deltas the way
  the OpenCR firmware does (so wheel slip shows up as odometry drift);
* IMU (200 Hz): acceleration and yaw rate with white noise and a constant bias;
* battery (30 Hz): terminal voltage with noise, and the thesis's ACS712 current sensor —
  noise, then 10-bit ADC quantisation of ``VCC/2 + sensitivity·I`` (eq. 2.1–2.3);
* LDS-01 lidar (5 Hz): exact ray casting, ±15 mm noise, readings outside 0.12–3.5 m → inf.
"""

from __future__ import annotations

import numpy as np

from powerfit.core.robot import RobotDescription
from powerfit.sim.robot import Trace
from powerfit.sim.world import World

__all__ = ["DYNAMIXEL_VELOCITY_UNIT_RADPS", "IMU_RATE_HZ", "adc_counts", "battery", "imu", "lidar_scans", "odometry",
           "sample_times"]

IMU_RATE_HZ = 200.0

#: XL430 'present velocity' resolution: 0.229 rpm.
DYNAMIXEL_VELOCITY_UNIT_RADPS = 0.229 * 2 * np.pi / 60


def sample_times(trace: Trace, rate_hz: float) -> np.ndarray:
    """Indices of trace samples closest to a ``rate_hz`` clock starting at the first sample."""
    t = trace["t_s"]
    if t.size == 0:
        return np.zeros(0, dtype=int)
    period = 1.0 / rate_hz
    ticks = np.arange(t[0], t[-1] + 1e-9, period)
    idx = np.clip(np.searchsorted(t, ticks - 1e-9), 0, t.size - 1)
    return np.unique(idx)


def odometry(p: RobotDescription, trace: Trace, idx: np.ndarray) -> dict[str, np.ndarray]:
    """Wheel-encoder odometry at trace samples ``idx`` (firmware-style dead reckoning).

    Returns x, y, theta (odom frame = start pose), v, omega (from tick deltas), wheel
    positions (rad, quantised) and wheel velocities (rad/s, Dynamixel units).
    """
    g = p.geometry
    tick = 2 * np.pi / p.sensors.encoder_ticks_per_rev
    pl = np.floor(trace["phi_l"][idx] / tick) * tick
    pr = np.floor(trace["phi_r"][idx] / tick) * tick
    t = trace["t_s"][idx]
    dl = np.diff(pl, prepend=0.0) * g.wheel_radius_m
    dr = np.diff(pr, prepend=0.0) * g.wheel_radius_m
    ds, dth = g.body_motion(dl, dr)
    theta = np.cumsum(dth)
    mid = theta - dth / 2
    x = np.cumsum(ds * np.cos(mid))
    y = np.cumsum(ds * np.sin(mid))
    dt = np.diff(t, prepend=t[0] - (t[1] - t[0] if t.size > 1 else 1.0))
    v, omega = ds / dt, dth / dt
    unit = DYNAMIXEL_VELOCITY_UNIT_RADPS
    return {"x": x, "y": y, "theta": theta, "v": v, "omega": omega, "pos_l": pl, "pos_r": pr,
            "vel_l": np.round(trace["wl"][idx] / unit) * unit,
            "vel_r": np.round(trace["wr"][idx] / unit) * unit}


def imu(p: RobotDescription, trace: Trace, idx: np.ndarray, rng: np.random.Generator) -> dict[str, np.ndarray]:
    """IMU samples: body-frame acceleration (x forward, y left, z up) and yaw rate, with noise."""
    s = p.sensors
    n = idx.size
    v, om = trace["v"][idx], trace["omega"][idx]
    ax = trace["a"][idx] + s.imu_accel_bias + s.imu_accel_noise_std * rng.standard_normal(n)
    ay = v * om + s.imu_accel_noise_std * rng.standard_normal(n)
    az = 9.81 + s.imu_accel_noise_std * rng.standard_normal(n)
    gz = om + s.imu_gyro_bias + s.imu_gyro_noise_std * rng.standard_normal(n)
    t = trace["t_s"][idx]
    yaw = np.concatenate([[0.0], np.cumsum(gz[1:] * np.diff(t))]) + trace["theta"][idx[0]] if n else gz
    return {"ax": ax, "ay": ay, "az": az, "gz": gz, "yaw": yaw}


def adc_counts(p: RobotDescription, current_a: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """ACS712 readings: 10-bit ADC counts of ``VCC/2 + sensitivity·I`` with sensor noise."""
    s = p.sensors
    full = 2**s.current_adc_bits - 1
    i_meas = current_a + s.current_noise_std_a * rng.standard_normal(np.shape(current_a))
    vout = s.current_vcc_v / 2 + s.current_sensitivity_v_per_a * i_meas
    return np.clip(np.round(vout * full / s.current_vcc_v), 0, full).astype(np.int64)


def battery(p: RobotDescription, trace: Trace, idx: np.ndarray, rng: np.random.Generator) -> dict[str, np.ndarray]:
    """Battery samples: voltage (V), ADC counts, sensed current (A, discharge positive), true values."""
    s = p.sensors
    volt = trace["voltage_v"][idx] + s.voltage_noise_std_v * rng.standard_normal(idx.size)
    counts = adc_counts(p, trace["current_a"][idx], rng)
    return {"voltage": volt, "counts": counts, "current": p.sensors.acs712_current(counts),
            "true_current": trace["current_a"][idx], "true_power": trace["power_w"][idx],
            "soc": trace["soc"][idx]}


def lidar_scans(p: RobotDescription, world: World, poses: np.ndarray, rng: np.random.Generator,
                batch: int = 256) -> np.ndarray:
    """LDS-01 scans from poses (K, 3): ranges (K, beams), beam i at angle 2π·i/beams (robot frame)."""
    s = p.sensors
    beams = np.arange(s.lidar_beams) * (2 * np.pi / s.lidar_beams)
    out = np.empty((len(poses), s.lidar_beams))
    for i in range(0, len(poses), batch):
        pose = poses[i:i + batch]
        ang = pose[:, 2:3] + beams[None, :]
        r = world.raycast(pose[:, :2], ang, s.lidar_range_max_m)
        r = r + s.lidar_noise_std_m * rng.standard_normal(r.shape)
        out[i:i + batch] = np.where((r < s.lidar_range_min_m) | (r > s.lidar_range_max_m), np.inf, r)
    return out
