"""Teleoperation programs after thesis section 3.5, driven like a person at a keyboard.

A :class:`TeleopDriver` picks manoeuvres at random (seeded) from the thesis's list —
constant forward speeds 0.01…0.2 m/s and reverse −0.01…−0.06 m/s, spins at ±0.1, ±0.5,
±1 rad/s, constant ω with changing v, circles both ways, figure-eights, speed-up and
slow-down ramps, idle spells — and moves between commands in keyboard steps
(0.01 m/s, 0.1 rad/s per key press, a few presses a second, as ``turtlebot3_teleop_key``).
Before a wall it stops and turns back, as the operator did. Commands are produced at 10 Hz.
"""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass
from typing import Protocol

import numpy as np

from powerfit.core.robot import RobotDescription
from powerfit.sim.robot import Simulator

__all__ = ["CONTROL_PERIOD_S", "Manoeuvre", "TeleopDriver", "drive_teleop"]

CONTROL_PERIOD_S = 0.1
V_STEP, W_STEP = 0.01, 0.1
KEY_PERIOD_S = 0.2                       # a key press every 0.2 s while changing speed
LOOKAHEAD_M = 0.45                       # turn back when the point ahead is this close to a wall
#: The programs were written for the Burger (its firmware's 0.2108 m/s top speed); a faster robot
#: runs them with every speed, speed step and look-ahead scaled so that their fastest set-point
#: (0.2 m/s) becomes its own top speed: a model fitted on the log then covers the speeds a
#: navigator drives at, instead of stopping short of them.
BURGER_V_MAX_MPS = 0.2108
FASTEST_SETPOINT_MPS = 0.2
#: How often a skid-steer's next manoeuvre is drawn from its manoeuvres at speed alone (its cruise
#: arcs, weaves and U-turns; otherwise from the whole library, which holds them too): a navigator
#: drives most of its time near top speed, and a log that spends a tenth there teaches a model
#: little of it.
SKID_STEER_CRUISE_SHARE = 0.5
CRUISE_MANOEUVRES = ("cruise arcs", "weave", "u-turn")


def speed_scale(v_max_mps: float) -> float:
    """The factor a robot's teleop speeds are scaled by (1 for the Burger and anything slower)."""
    return v_max_mps / FASTEST_SETPOINT_MPS if v_max_mps > BURGER_V_MAX_MPS else 1.0


@dataclass(frozen=True, slots=True)
class Manoeuvre:
    """A named list of (v, ω, hold seconds) set-points."""

    name: str
    setpoints: tuple[tuple[float, float, float], ...]


def _library(rng: np.random.Generator, skid_steer: bool = False) -> list[Manoeuvre]:
    fwd = [0.01, 0.02, 0.03, 0.05, 0.07, 0.1, 0.12, 0.15, 0.18, 0.2]
    back = [-0.01, -0.02, -0.03, -0.04, -0.05, -0.06]
    spins = [0.1, 0.5, 1.0, -0.1, -0.5, -1.0]
    lib = [Manoeuvre(f"forward {v:.2f}", ((v, 0.0, float(rng.uniform(6, 14))),)) for v in fwd]
    lib += [Manoeuvre(f"reverse {v:.2f}", ((v, 0.0, float(rng.uniform(4, 8))),)) for v in back]
    lib += [Manoeuvre(f"spin {w:+.1f}", ((0.0, w, float(rng.uniform(4, 10))),)) for w in spins]
    for w in (0.5, -0.5, 1.0, -1.0):
        lib.append(Manoeuvre(f"circle v0.10 w{w:+.1f}", ((0.1, w, 2 * np.pi / abs(w)),)))
        lib.append(Manoeuvre(f"circle v0.05 w{w:+.1f}", ((0.05, w, 2 * np.pi / abs(w)),)))
    lib.append(Manoeuvre("figure eight", ((0.1, 0.6, 2 * np.pi / 0.6), (0.1, -0.6, 2 * np.pi / 0.6))))
    w = float(rng.choice([0.1, -0.1, 0.3, -0.3]))
    lib.append(Manoeuvre(f"constant w{w:+.1f}, changing v",
                         tuple((v, w, 2.0) for v in (0.02, 0.05, 0.08, 0.12, 0.15, 0.1, 0.05))))
    lib.append(Manoeuvre("speed up, slow down",
                         tuple((v, 0.0, 0.6) for v in [*np.arange(0.0, 0.201, 0.01), *np.arange(0.19, -0.001, -0.01)])))
    lib.append(Manoeuvre("angular speed up, slow down",
                         tuple((0.0, w, 0.6) for w in [*np.arange(0.0, 1.01, 0.1), *np.arange(0.9, -0.01, -0.1)])))
    lib.append(Manoeuvre("idle", ((0.0, 0.0, float(rng.uniform(5, 20))),)))
    if skid_steer:
        # A skid-steer base pays its tracks' lateral scrub for any yaw, building with the tyres'
        # slip angle at speed, and a path follower drives at speed all the time: gentle arcs (its
        # corrections, thousandths to tenths of a rad/s, set on a joystick to 0.001 rad/s),
        # weaves through 0.1 to 0.6 rad/s (its bends) and U-turns at speed (its corners). The
        # programs above, written for a differential drive, reach none of these at cruise speed,
        # and a model fitted without them misses a navigator's drives by up to 10 %.
        arcs = (0.003, 0.008, 0.015, 0.03, 0.05, 0.1, 0.2, 0.3)
        for v in (0.2, 0.15, 0.1):
            lib.append(Manoeuvre(f"cruise arcs v{v:.2f}",
                                 tuple((v, sign * w, 2.0) for sign in (1, -1) for w in (*arcs, 0.0))))
            lib.append(Manoeuvre(f"weave v{v:.2f}",
                                 tuple((v, sign * w, 2.0) for w in (0.1, 0.2, 0.3, 0.45, 0.6) for sign in (1, -1))))
            w = float(rng.choice([0.3, 0.45, 0.6])) * float(rng.choice([1, -1]))
            lib.append(Manoeuvre(f"u-turn v{v:.2f}", ((v, 0.0, 1.0), (v, w, np.pi / abs(w)), (v, 0.0, 1.0))))
    return lib


class TeleopView(Protocol):
    """What the operator sees of the robot: the time, the free distance ahead, the robot."""

    t_s: float
    p: RobotDescription

    def clearance_ahead(self, distance_m: float) -> float: ...


class TeleopDriver:
    """Closed-loop keyboard operator: ``command(sim)`` gives the next (v, ω) every 0.1 s."""

    def __init__(self, seed: int = 0, speed_scale: float = 1.0, skid_steer: bool = False) -> None:
        self.rng = np.random.default_rng(seed)
        self.scale = speed_scale
        self.skid_steer = skid_steer
        self._wdec = 3 if skid_steer else 1      # turn-rate set-points: 0.1 rad/s keys, or a joystick's 0.001
        self.v = self.w = 0.0
        self._targets: Iterator[tuple[float, float, float]] = iter(())
        self._target: tuple[float, float] = (0.0, 0.0)
        self._hold_s = 0.0
        self._key_s = 0.0
        self._turning_back = 0.0
        self.log: list[tuple[float, str]] = []

    def _next_target(self, t_s: float) -> None:
        try:
            v, w, hold = next(self._targets)
        except StopIteration:
            lib = _library(self.rng, self.skid_steer)
            if self.skid_steer and self.rng.random() < SKID_STEER_CRUISE_SHARE:
                lib = [m for m in lib if m.name.startswith(CRUISE_MANOEUVRES)]
            m = lib[int(self.rng.integers(len(lib)))]
            self.log.append((t_s, m.name))
            self._targets = iter(m.setpoints)
            v, w, hold = next(self._targets)
        self._target, self._hold_s = (round(v * self.scale, 2), round(w, self._wdec)), hold

    def command(self, sim: TeleopView) -> tuple[float, float]:
        dt = CONTROL_PERIOD_S
        blocked = sim.clearance_ahead(LOOKAHEAD_M * self.scale * np.sign(self.v or 1.0)) < sim.p.geometry.robot_radius_m
        if self._turning_back > 0:
            self._turning_back -= dt
            self.v, self.w = 0.0, 1.0
            if self._turning_back <= 0:
                self._target, self._hold_s = (0.0, 0.0), 0.5
            return self.v, self.w
        if blocked and abs(self.v) > 0:
            self.log.append((sim.t_s, "turn back before wall"))
            self.v, self.w = 0.0, 0.0
            self._turning_back = float(self.rng.uniform(2.0, 3.6))
            self._targets = iter(())
            return self.v, self.w
        tv, tw = self._target
        if (round(self.v, 2), round(self.w, self._wdec)) == (tv, tw):
            self._hold_s -= dt
            if self._hold_s <= 0:
                self._next_target(sim.t_s)
        else:
            self._key_s -= dt
            if self._key_s <= 0:
                self._key_s = KEY_PERIOD_S
                if abs(tv - self.v) > 1e-9:
                    step = V_STEP * self.scale
                    self.v = round(self.v + np.clip(tv - self.v, -step, step), 2)
                if abs(tw - self.w) > 1e-9:
                    self.w = round(self.w + np.clip(tw - self.w, -W_STEP, W_STEP), self._wdec)
        return self.v, self.w


def drive_teleop(sim: Simulator, *, duration_s: float | None = None, stop_voltage_v: float | None = None,
                 seed: int = 0, progress: object | None = None) -> TeleopDriver:
    """Drive ``sim`` with a :class:`TeleopDriver` for ``duration_s`` or until the loaded voltage
    falls to ``stop_voltage_v`` (``--full-discharge``: 12.3 → 11.2 V). ``progress`` is called with
    the simulated seconds after each second."""
    if (duration_s is None) == (stop_voltage_v is None):
        raise ValueError("give exactly one of duration_s and stop_voltage_v")
    driver = TeleopDriver(seed, speed_scale=speed_scale(sim.p.limits.v_max_mps),
                          skid_steer=sim.p.geometry.drive == "skid_steer")
    volt_avg = sim.voltage_v
    next_report = 1.0
    while True:
        if duration_s is not None and sim.t_s >= duration_s - 1e-9:
            break
        if stop_voltage_v is not None and (volt_avg <= stop_voltage_v or sim.depleted):
            break
        v, w = driver.command(sim)
        sim.step(v, w, CONTROL_PERIOD_S)
        volt_avg += (sim.voltage_v - volt_avg) * 0.01
        if progress is not None and sim.t_s >= next_report:
            progress(sim.t_s)  # type: ignore[operator]
            next_report += 1.0
    sim.step(0.0, 0.0, CONTROL_PERIOD_S)
    return driver
