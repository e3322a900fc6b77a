"""Sensor models, computed from the simulator's ground-truth :class:`~powerfit.sim.robot.Trace`.

Each function samples the trace at a sensor's rate and adds that sensor's imperfections,
vectorised over the whole run:

* encoders: 4096 ticks/rev, quantised wheel angles; odometry integrates tick deltas the way
  the OpenCR firmware does (so wheel slip shows up as odometry drift);
* IMU (200 Hz): acceleration and yaw rate with white noise and a constant bias;
* battery (30 Hz, ``sensors.battery_rate_hz``): terminal voltage with noise, and the thesis's
  ACS712 current sensor — noise, then 10-bit ADC quantisation of ``VCC/2 + sensitivity·I``
  (eq. 2.1–2.3). The sensor runs on its own clock, started at a random phase of its period (a
  real one is not synchronised with the controller), and each reading is the mean over the
  ``sensors.battery_average_s`` before it (default: one period, as an integrating battery monitor
  or a filtered ADC reads): an instantaneous sample on the command clock lands on every key
  press's acceleration spike, and a Jackal's log then read 13 % more energy than it drew;
* LDS-01 lidar (5 Hz): exact ray casting, ±15 mm noise, readings outside 0.12–3.5 m → inf.
"""

from __future__ import annotations

import numpy as np

from powerfit.core.robot import RobotDescription
from powerfit.sim.robot import Trace
from powerfit.sim.world import World

__all__ = ["DYNAMIXEL_VELOCITY_UNIT_RADPS", "IMU_RATE_HZ", "adc_counts", "battery", "battery_times", "imu",
           "lidar_scans", "odometry", "sample_times", "window_mean"]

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


def battery_times(p: RobotDescription, trace: Trace, rng: np.random.Generator) -> np.ndarray:
    """The battery sensor's sample times (s, trace clock): its own rate, from a random phase."""
    t = trace["t_s"]
    if t.size == 0:
        return np.zeros(0)
    period = 1.0 / p.sensors.battery_rate_hz
    return np.arange(t[0] + rng.uniform(0.0, period), t[-1] + 1e-9, period)


def window_mean(trace: Trace, field: str, times: np.ndarray, window_s: float) -> np.ndarray:
    """The mean of trace ``field`` over ``(t - window_s, t]`` at each of ``times``, exactly: a
    trace value holds over the physics step that ends at its stamp, so its running integral is
    piecewise linear; a window reaching before the trace starts is cut at its start. A zero
    window reads the value in force at each time. Only the trace under the windows is read, so
    a live reading at the end of an hour's trace costs one window."""
    t_all = trace["t_s"]
    times = np.asarray(times, float)
    if window_s <= 0:
        return np.asarray(trace[field][np.clip(np.searchsorted(t_all, times - 1e-12), 0, t_all.size - 1)], float)
    dt = float(t_all[1] - t_all[0]) if t_all.size > 1 else 1.0
    first = max(int(np.searchsorted(t_all, times.min() - window_s)) - 1, 0) if times.size else 0
    last = int(np.searchsorted(t_all, times.max())) + 1 if times.size else 0
    t, y = t_all[first:last], trace[field][first:last]
    knots = np.concatenate([[t[0] - dt], t])
    integral = np.concatenate([[0.0], np.cumsum(y * dt)])
    hi = np.clip(times, knots[0], t[-1])
    lo = np.maximum(hi - window_s, knots[0])
    return np.asarray((np.interp(hi, knots, integral) - np.interp(lo, knots, integral)) / np.maximum(hi - lo, 1e-12))


def battery(p: RobotDescription, trace: Trace, times: np.ndarray, rng: np.random.Generator) -> dict[str, np.ndarray]:
    """Battery readings at ``times`` (s): voltage (V), ADC counts, sensed current (A, discharge
    positive), and the true values over each reading's window."""
    s = p.sensors
    window = s.battery_window_s
    volt_true = window_mean(trace, "voltage_v", times, window)
    current_true = window_mean(trace, "current_a", times, window)
    volt = volt_true + s.voltage_noise_std_v * rng.standard_normal(times.size)
    counts = adc_counts(p, current_true, rng)
    return {"voltage": volt, "counts": counts, "current": p.sensors.acs712_current(counts),
            "true_current": current_true, "true_power": window_mean(trace, "power_w", times, window),
            "soc": window_mean(trace, "soc", times, 0.0)}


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
