"""Mission energy: what a power model predicts a drive will cost, before and after.

:func:`predict_drive` integrates the model over a driven log (the motion its odometry measured,
else its commands; the accelerations between them, SoC and voltage): the run's predicted energy
beside its measured one.
:func:`predict_path` does the same for a reference path not yet driven: along the path at the
model's least-energy cruise speed (at most the top speed), turning at the rate the path's
curvature asks, with an acceleration from rest and a stop at the end within the robot's limits.
Both return the energy, the time and the SoC at the end for a pack (the robot description's),
with a band from the model's own validation: the largest whole-run energy error it made on
held-out runs, else its validation NMAE. On a terrain map each row is priced on the terrain
under it (the pose the robot believed, or the path's point), and the prediction gives each
terrain's share of the distance and the energy.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np
import pandas as pd

from powerfit.core import columns as C
from powerfit.core.robot import RobotDescription
from powerfit.model.power import PowerCallable, energy_band
from powerfit.nav.powerterm import evaluate_along, evaluate_power

if TYPE_CHECKING:
    from powerfit.core.terrain import TerrainLayer

__all__ = ["EnergyPrediction", "end_soc_words", "energy_band", "measured_motion", "predict_drive", "predict_path"]


@dataclass(frozen=True)
class EnergyPrediction:
    energy_j: float
    time_s: float
    end_soc: float
    band_frac: float               # ± this share of energy_j
    how: str
    #: per terrain: its shares of the distance and the predicted energy (empty: one kind of floor)
    terrain: dict[str, dict[str, float]] = field(default_factory=dict)

    @property
    def low_j(self) -> float:
        return self.energy_j * (1 - self.band_frac)

    @property
    def high_j(self) -> float:
        return self.energy_j * (1 + self.band_frac)

    @property
    def soc_words(self) -> str:
        """The end SoC as a person reads it: below zero the pack does not last the drive."""
        return end_soc_words(self.end_soc)

    def as_dict(self) -> dict[str, Any]:
        out = {"predicted_energy_j": self.energy_j, "predicted_energy_low_j": self.low_j,
               "predicted_energy_high_j": self.high_j, "predicted_time_s": self.time_s,
               "predicted_end_soc": self.end_soc, "prediction_band": self.band_frac, "prediction": self.how}
        if self.terrain:
            out["predicted_terrain"] = self.terrain
        return out


def _ground(terrain: TerrainLayer | None, xy: np.ndarray) -> np.ndarray | None:
    """The terrain name under each point (n × 2), or None without a layer."""
    return None if terrain is None else terrain.name_array(xy)


def terrain_split(ground: np.ndarray | None, distance_m: np.ndarray, energy_j: np.ndarray) -> dict[str, dict[str, float]]:
    """Each terrain's share of the distance and the energy of rows on ``ground`` (names)."""
    if ground is None:
        return {}
    d_all, e_all = float(np.sum(distance_m)), float(np.sum(energy_j))
    out = {}
    for name in dict.fromkeys(ground.tolist()):
        on = ground == name
        d, e = float(np.sum(distance_m[on])), float(np.sum(energy_j[on]))
        out[str(name)] = {"distance_share": d / d_all if d_all > 0 else 0.0,
                          "energy_share": e / e_all if e_all > 0 else 0.0, "distance_m": d, "energy_j": e}
    return out


def end_soc_words(end_soc: float) -> str:
    """``end SoC 0.883``, or, for a drive the pack cannot last (the linear estimate below zero),
    that it runs out and by how much, not a negative charge."""
    if end_soc >= 0:
        return f"end SoC {end_soc:.3f}"
    return f"the pack runs out on the way (the drive needs {-end_soc:.3g} of a full charge more than is left)"


def _end_soc(platform: RobotDescription, energy_j: float, soc0: float) -> float:
    b = platform.battery
    return float(soc0 - energy_j / (b.nominal_v * b.capacity_ah * 3600.0))


def measured_motion(log: pd.DataFrame, period_s: float) -> tuple[np.ndarray, np.ndarray, np.ndarray, int]:
    """Each row's speed and turn rate as the wheels drove them over the time it was held, with
    each row's held time: the odometry's twist observed at the next row (``odom_v_mps``,
    ``odom_omega_radps``; on the simulator the encoders' motion over the interval, on a ROS robot
    its odometry topic's twist, in the base frame either way, so a localization correction of the
    map pose is no motion). Rows without a next twist (the last, or a log without the columns)
    keep their command; the count says how many rows were measured.

    The motion, not the command, is what the motors paid for: a command the wheels did not
    follow at once (an acceleration limit, a steering correction their inertia smoothed) costs
    nothing, and over the commands even the simulator's own physics misses a Husky's drives by
    several per cent (the README's energy experiment gives the figures)."""
    v, w = log[C.V].to_numpy(float).copy(), log[C.OMEGA].to_numpy(float).copy()
    if "t_s" in log and len(v):
        t = log["t_s"].to_numpy(float)
        held = np.diff(t, append=t[-1] + period_s)
    else:
        held = np.full(v.shape, period_s)
    if not {"odom_v_mps", "odom_omega_radps"} <= set(log.columns) or len(v) < 2:
        return v, w, held, 0
    tv, tw = log["odom_v_mps"].to_numpy(float), log["odom_omega_radps"].to_numpy(float)
    ok = np.isfinite(tv[1:]) & np.isfinite(tw[1:])
    v[:-1] = np.where(ok, tv[1:], v[:-1])
    w[:-1] = np.where(ok, tw[1:], w[:-1])
    return v, w, held, int(np.count_nonzero(ok))


def predict_drive(power: PowerCallable, platform: RobotDescription, log: pd.DataFrame, *, period_s: float,
                  band: tuple[float, str] = (0.1, ""), terrain: TerrainLayer | None = None) -> EnergyPrediction:
    """The model's energy over a driven log: one row per command, each held until the next row's
    time (the last for ``period_s``), so a stall recovery's reversing and the waits while a path is
    replanned count for as long as they lasted. The motion is the odometry's where the log has
    it (see :func:`measured_motion`), and the accelerations are between the rows' motions."""
    v, w, held, measured = measured_motion(log, period_s)
    if measured:                                          # (so the log has at least two rows)
        span = np.maximum(held, 1e-3)                     # (a repeated stamp holds a row for no time)
        centre = np.cumsum(span) - span / 2               # each row's motion is the mean over its held time
        acc, alpha = np.gradient(v, centre), np.gradient(w, centre)
    else:
        acc = np.diff(v, prepend=0.0) / period_s
        alpha = np.diff(w, prepend=0.0) / period_s
    soc = log[C.SOC].to_numpy(float) if C.SOC in log else np.full(v.shape, 0.9)
    volt = log[C.VOLTAGE].to_numpy(float) if C.VOLTAGE in log else np.full(v.shape, platform.battery.nominal_v)
    ground = _ground(terrain, log[["x", "y"]].to_numpy(float)) if terrain is not None else None
    p = evaluate_along(power, platform.geometry, v, w, acc, alpha, np.nan_to_num(soc, nan=0.9),
                       np.nan_to_num(volt, nan=platform.battery.nominal_v), ground)
    energy = float(np.sum(p * held))
    soc0 = float(soc[0]) if len(soc) and np.isfinite(soc[0]) else 1.0
    if measured:
        what = f"{measured} of {len(v)} rows' motion as the odometry measured it, the rest as commanded"
    else:
        what = f"{len(v)} commands driven"
    return EnergyPrediction(energy, float(np.sum(held)), _end_soc(platform, energy, soc0), band[0],
                            f"the model over the {what}; band {band[1]}",
                            terrain_split(ground, np.abs(v) * held, p * held))


def predict_path(power: PowerCallable, platform: RobotDescription, path: np.ndarray, *, v_max_mps: float,
                 omega_max_radps: float, accel_mps2: float = 0.3, soc0: float = 1.0,
                 band: tuple[float, str] = (0.1, ""), dt_s: float = 0.1,
                 terrain: TerrainLayer | None = None) -> EnergyPrediction:
    """The model's energy to drive ``path`` (n × 2, metres) from rest to rest, on ``terrain``'s
    ground where a layer is given (the cruise speed is the least-energy one of the start's)."""
    start_on = None if terrain is None else terrain.names_at(np.asarray(path[0], float))[0]
    v_c = _least_energy_speed(power, platform, v_max_mps, soc0, start_on)
    seg = np.diff(path, axis=0)
    ds = np.hypot(seg[:, 0], seg[:, 1])
    keep = ds > 1e-9
    seg, ds = seg[keep], ds[keep]
    if ds.size == 0:
        return EnergyPrediction(0.0, 0.0, soc0, band[0], "an empty path")
    heading = np.unwrap(np.arctan2(seg[:, 1], seg[:, 0]))
    s = np.concatenate([[0.0], np.cumsum(ds)])
    length = float(s[-1])
    # a trapezoidal speed profile: accelerate at accel_mps2 to the cruise speed, decelerate to stop
    t_acc = v_c / accel_mps2
    d_acc = min(0.5 * v_c * t_acc, length / 2)
    n = max(2, int(np.ceil((length / v_c + 2 * t_acc) / dt_s)) + 1)
    t = np.arange(n) * dt_s
    pos = np.empty(n)
    vel = np.empty(n)
    v_peak = min(v_c, np.sqrt(2 * accel_mps2 * d_acc)) if d_acc > 0 else 0.0
    ta = v_peak / accel_mps2 if accel_mps2 > 0 else 0.0
    tc = max(0.0, (length - 2 * (0.5 * v_peak * ta)) / v_peak) if v_peak > 0 else 0.0
    total = 2 * ta + tc
    for k, tk in enumerate(t):
        if tk <= ta:
            vel[k], pos[k] = accel_mps2 * tk, 0.5 * accel_mps2 * tk * tk
        elif tk <= ta + tc:
            vel[k], pos[k] = v_peak, 0.5 * v_peak * ta + v_peak * (tk - ta)
        elif tk <= total:
            r = tk - ta - tc
            vel[k], pos[k] = v_peak - accel_mps2 * r, 0.5 * v_peak * ta + v_peak * tc + v_peak * r - 0.5 * accel_mps2 * r * r
        else:
            vel[k], pos[k] = 0.0, length
    th = np.interp(pos, s[:-1] + ds / 2, heading)
    w = np.clip(np.gradient(th, dt_s), -omega_max_radps, omega_max_radps)
    acc, alpha = np.gradient(vel, dt_s), np.gradient(w, dt_s)
    soc = np.full(n, soc0)
    volt = np.full(n, float(platform.battery.ocv(soc0)))
    xy = np.column_stack([np.interp(pos, s, path[np.r_[True, keep], 0]), np.interp(pos, s, path[np.r_[True, keep], 1])])
    ground = _ground(terrain, xy)
    p = evaluate_along(power, platform.geometry, vel, w, acc, alpha, soc, volt, ground)
    keep_t = t <= total + dt_s
    energy = float(np.sum(p[keep_t]) * dt_s)
    return EnergyPrediction(energy, float(total), _end_soc(platform, energy, soc0), band[0],
                            f"the model along the path at {v_c:.3g} m/s (its least-energy speed up to "
                            f"{v_max_mps:g}), from rest to rest at {accel_mps2:g} m/s²; band {band[1]}",
                            terrain_split(None if ground is None else ground[keep_t], (vel * dt_s)[keep_t],
                                          (p * dt_s)[keep_t]))


def _least_energy_speed(power: PowerCallable, platform: RobotDescription, v_max_mps: float, soc: float,
                        terrain: str | None) -> float:
    """The speed of least energy per metre, driving straight, up to ``v_max_mps``."""
    v = np.linspace(v_max_mps / 64, v_max_mps, 64)
    p = evaluate_power(power, platform.geometry, v, 0.0 * v, soc=soc, voltage_v=float(platform.battery.ocv(soc)),
                       terrain=terrain)
    return float(v[np.argmin(p / v)])
