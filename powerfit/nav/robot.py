"""The ``Robot`` seam: what the navigator needs from a robot, simulated or real.

A robot gives an :class:`Observation` (odometry pose and twist, the latest lidar scan,
battery voltage and current) and takes velocity commands; ``stop()`` must always leave it
commanded to zero. :class:`SimRobot` wraps the simulator: its pose comes from wheel-encoder
odometry (so slip shows as drift, as on the real robot) and hidden obstacles appear only in
its lidar.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol

import numpy as np

from powerfit.sim import Simulator
from powerfit.sim.sensors import adc_counts, counts_to_current, lidar_scans

__all__ = ["Observation", "Robot", "SimRobot"]


@dataclass(frozen=True, slots=True)
class Observation:
    t_s: float
    x: float
    y: float
    theta: float
    v_mps: float
    omega_radps: float
    scan_xy: np.ndarray          # (n, 2) lidar returns in the odometry frame (finite ranges only)
    voltage_v: float
    current_a: float             # discharge positive
    soc: float


class Robot(Protocol):
    def observe(self) -> Observation: ...

    def command(self, v_mps: float, omega_radps: float, duration_s: float) -> None: ...

    def stop(self) -> None: ...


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
        self.ranges = np.zeros(0)            # the latest scan's ranges (inf: no return), beam i at 2πi/n
        self.scans = 0                       # scans taken so far
        self._soc = sim.soc

    def _odometry(self, dt: float) -> None:
        g = self.sim.p.geometry
        tl, tr = int(np.floor(self.sim.phi_l / self._tick)), int(np.floor(self.sim.phi_r / self._tick))
        dl = (tl - self._ticks[0]) * self._tick * g.wheel_radius_m
        dr = (tr - self._ticks[1]) * self._tick * g.wheel_radius_m
        self._ticks = (tl, tr)
        ds, dth = (dl + dr) / 2, (dr - dl) / g.wheel_separation_m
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
            self._last_scan_t = sim.t_s
        cur = float(counts_to_current(p, adc_counts(p, np.array([sim.current_a]),
                                                    self.rng))[0])
        return Observation(sim.t_s, *self._pose, *self._twist, self._scan, sim.voltage_v, cur, sim.soc)

    def command(self, v_mps: float, omega_radps: float, duration_s: float) -> None:
        self.sim.step(v_mps, omega_radps, duration_s)
        self._odometry(duration_s)

    def stop(self) -> None:
        self.sim.step(0.0, 0.0, self.sim.dt_s)
        self._odometry(self.sim.dt_s)

    @property
    def energy_j(self) -> float:
        return self.sim.energy_j
