"""The simulator as a :class:`~powerfit.core.interfaces.Robot`.

:class:`SimRobot` wraps the simulator: its pose comes from wheel-encoder odometry (so slip
shows as drift, as on the real robot; the heading from the gyro where the robot description's
``sensors.odometry_heading`` says so), hidden obstacles appear only in its lidar, and its
``truth()`` and ``run_truth()`` report the simulator's ground truth for judging a run.
"""

from __future__ import annotations

import numpy as np

from powerfit.core.interfaces import Observation, RunTruth, TruthSample
from powerfit.core.robot import RobotDescription
from powerfit.sim.robot import Simulator, terrain_shares
from powerfit.sim.sensors import IMU_RATE_HZ, adc_counts, lidar_scans, window_mean

__all__ = ["SimRobot"]


class SimRobot:
    """The simulated TurtleBot3 as a :class:`Robot` (faster than real time)."""

    def __init__(self, sim: Simulator, seed: int = 0) -> None:
        self.sim = sim
        self.rng = np.random.default_rng([seed, 11])
        p = sim.p
        self._tick = 2 * np.pi / p.sensors.encoder_ticks_per_rev
        self._ticks = (0, 0)
        self._pose = np.array(sim.pose, float)
        self._twist = (0.0, 0.0)
        self._last_scan_t = -np.inf
        self._scan = np.zeros((0, 2))
        self._scan_pose = (float(self._pose[0]), float(self._pose[1]), float(self._pose[2]))
        self.ranges = np.zeros(0)            # the latest scan's ranges (inf: no return), beam i at 2πi/n
        self.scans = 0                       # scans taken so far
        self._soc = sim.soc
        self._true_theta = sim.theta          # for a gyro-fused heading (sensors.odometry_heading: imu)

    def _odometry(self, dt: float) -> None:
        g = self.sim.p.geometry
        tl, tr = int(np.floor(self.sim.phi_l / self._tick)), int(np.floor(self.sim.phi_r / self._tick))
        dl = (tl - self._ticks[0]) * self._tick * g.wheel_radius_m
        dr = (tr - self._ticks[1]) * self._tick * g.wheel_radius_m
        self._ticks = (tl, tr)
        ds, dth = g.body_motion(dl, dr)
        sn = self.sim.p.sensors
        if sn.odometry_heading == "imu":       # the gyro's yaw rate, integrated: its bias and noise, not the slip
            dth = (self.sim.theta - self._true_theta) + sn.imu_gyro_bias * dt \
                + sn.imu_gyro_noise_std * np.sqrt(max(dt, 0.0) / IMU_RATE_HZ) * float(self.rng.standard_normal())
        self._true_theta = self.sim.theta
        mid = self._pose[2] + dth / 2
        self._pose += (ds * np.cos(mid), ds * np.sin(mid), dth)
        if dt > 0:
            self._twist = (ds / dt, dth / dt)

    def observe(self) -> Observation:
        sim, p = self.sim, self.sim.p
        if sim.t_s - self._last_scan_t >= 1.0 / p.sensors.lidar_rate_hz - 1e-9:
            true = np.array([[sim.x, sim.y, sim.theta]])
            r = self.ranges = lidar_scans(p, sim.world, true, self.rng)[0]
            self.scans += 1
            ang = np.arange(r.size) * 2 * np.pi / r.size + self._pose[2]
            ok = np.isfinite(r)
            self._scan = np.column_stack([self._pose[0] + r[ok] * np.cos(ang[ok]), self._pose[1] + r[ok] * np.sin(ang[ok])])
            self._scan_pose = (float(self._pose[0]), float(self._pose[1]), float(self._pose[2]))
            self._last_scan_t = sim.t_s
        # the battery monitor's reading: the mean current over its window before now
        true_a = window_mean(sim.trace, "current_a", sim.trace["t_s"][-1:], p.sensors.battery_window_s) \
            if len(sim.trace) else np.array([sim.current_a])
        cur = float(p.sensors.acs712_current(adc_counts(p, true_a, self.rng))[0])
        x, y, theta = (float(v) for v in self._pose)
        return Observation(sim.t_s, x, y, theta, self._twist[0], self._twist[1], self._scan, sim.voltage_v, cur, sim.soc,
                           self._scan_pose, self.scans)

    def command(self, v_mps: float, omega_radps: float, duration_s: float) -> None:
        self.sim.step(v_mps, omega_radps, duration_s)
        self._odometry(duration_s)

    def stop(self) -> None:
        self.sim.step(0.0, 0.0, self.sim.dt_s)
        self._odometry(self.sim.dt_s)

    @property
    def description(self) -> RobotDescription:
        return self.sim.p

    @property
    def energy_j(self) -> float:
        return self.sim.energy_j

    @property
    def localization(self) -> str:
        return "odom"                    # its encoders' (and gyro's) dead reckoning

    @property
    def sensor_holds(self) -> int:
        return 0                         # its sensors are never stale

    def truth(self) -> TruthSample:
        sim = self.sim
        return TruthSample(sim.x, sim.y, sim.theta, bool(sim.collisions), sim.step_power_w, sim.energy_j)

    def run_truth(self) -> RunTruth:
        sim, tr = self.sim, self.sim.trace
        xy = np.column_stack([tr["x"], tr["y"]])
        return RunTruth(energy_j=sim.energy_j, collisions=len(sim.collisions), xy=xy,
                        path_length_m=float(np.sum(np.linalg.norm(np.diff(xy, axis=0), axis=1))),
                        min_clearance_m=float(np.min(sim.world.clearance(xy[::10])) - sim.p.geometry.robot_radius_m),
                        terrain=terrain_shares(sim))
