"""Calibrate the simulated Husky A200's drive against the real Husky's currents (BorealTC).

From ``../shared/realpower/borealtc_husky`` (the drivers' power: 24 V nominal x (left + right
motor-driver current), the computer left out), on ASPHALT and FLOORING, the rows are binned by
speed |v| and yaw rate |omega| (from the wheel speeds, track 0.555 m); every bin with at least
20 rows is an operating point (mean power, mean |v|, mean |omega|): at rest, straight, turning
in place and — where a path follower spends its time — turning while driving.

The simulator's physics (``powerfit/sim/power.py``: wheel-referred DC motors with the
manufacturer's torque constant, resistance and gear efficiency as BorealTC's model states
them, Coulomb friction, a no-load current while turning and a skid-steer scrub moment that
builds with the tyres' lateral slip) is then solved, by scipy's ``least_squares`` on the
relative error of every point weighted by the square root of its rows, for the no-load
current, the Coulomb friction, the scrub moment and the scrub's onset per m/s of speed (the
standby current is the rest points' mean). It prints the points, the fitted parameters, the
simulator's power at each point, and, for comparison, the same with the onset held at 0 (a scrub
that saturates within 0.05 rad/s at any speed) refitted, and the baseline: that scrub calibrated
on four points only (straight and in place), overall and per terrain. The values go into
``powerfit/data/robots/husky_a200.yaml``, whose test (``tests/sim/test_husky.py``) checks them
against the data again.

Then, per terrain (``--terrains``: ASPHALT, FLOORING, ICE, SANDY_LOAM, SNOW; MIXED is left out, its
ground changes within a drive), the parameters the ground changes — a turning motor's no-load
current, the rolling resistance, the scrub moment and its onset — are solved the same way on that
terrain's points alone, the motors' own values held: each terrain's weighted RMS error is printed
beside the joint calibration's on it, and beside the *drive-to-drive floor*: the same error of
each drive's own bin means against the terrain's pooled ones, which no function of speed and yaw
rate alone can beat (snow's depth differs between drives: turning in place there draws 112 W on one
and 674 W on another). Those values are the ``terrain:`` section of ``husky_a200.yaml``.

Run: ``python benchmarks/husky_calibration.py``.
"""

from __future__ import annotations

import sys
from dataclasses import replace
from pathlib import Path
from typing import Any

import numpy as np

from powerfit.core.robot import load_platform
from powerfit.sim.power import true_power_w

REALPOWER = Path(__file__).resolve().parents[2] / "shared" / "realpower" / "borealtc_husky"
TERRAINS = ("ASPHALT", "FLOORING")
#: the terrains solved one by one (the description's terrain: section), by their names there
TERRAIN_NAMES = {"ASPHALT": "asphalt", "FLOORING": "flooring", "ICE": "ice", "SANDY_LOAM": "sandy_loam", "SNOW": "snow"}
VOLT = 24.0
TRACK_M = 0.555                     # the Husky's effective track (its kinematics)
MIN_ROWS = 20
SPEED_BINS = (0.0, 0.05, 0.15, 0.3, 0.45, 0.6, 1.0)
RATE_BINS = (0.0, 0.005, 0.02, 0.04, 0.07, 0.1, 0.15, 0.2, 0.3, 0.5, 1.0, 2.5)


def _rows(terrain: str, root: Path) -> Any:
    import pandas as pd

    d = pd.concat([pd.read_csv(f).assign(drive=f.stem) for f in sorted((root / terrain).glob("pro_*.csv"))],
                  ignore_index=True)
    return pd.DataFrame({"p": VOLT * (d["curL"] + d["curR"]), "v": ((d["velL"] + d["velR"]) / 2).abs(),
                         "w": ((d["velR"] - d["velL"]) / TRACK_M).abs(),
                         "rest": (d["velL"] == 0) & (d["velR"] == 0), "drive": d["drive"]})


def operating_points(terrain: str, root: Path = REALPOWER) -> dict[str, tuple[float, float]]:
    """(mean power W, mean |v| or |omega|) at rest, straight and turning in place, from the raw rows."""
    d = _rows(terrain, root)
    straight = (d["w"] < 0.02) & (d["v"] >= 0.1)
    turn = (d["w"] >= 0.5) & (d["v"] < 0.05)
    return {"rest": (float(d["p"][d["rest"]].mean()), 0.0),
            "straight": (float(d["p"][straight].mean()), float(d["v"][straight].mean())),
            "turn": (float(d["p"][turn].mean()), float(d["w"][turn].mean()))}


def binned_points(terrain: str, root: Path = REALPOWER, *, per_drive: bool = False) -> Any:
    """Every (|v|, |omega|) bin with at least 20 rows: columns p (W), v, w, n (rows); with
    ``per_drive`` each drive's own bins (and a ``bin`` column naming the pooled bin)."""
    import pandas as pd

    d = _rows(terrain, root)
    d["bin"] = (pd.cut(d["v"], SPEED_BINS, include_lowest=True, labels=False).astype(str) + ","
                + pd.cut(d["w"], RATE_BINS, include_lowest=True, labels=False).astype(str))
    by = ["bin", "drive"] if per_drive else ["bin"]
    g = d.groupby(by, observed=True).agg(p=("p", "mean"), v=("v", "mean"), w=("w", "mean"), n=("p", "size"))
    return g[g["n"] >= MIN_ROWS].reset_index(drop=not per_drive).reset_index(drop=True)


def drive_floor(terrain: str, root: Path = REALPOWER) -> float:
    """The weighted RMS relative error of each drive's bin means against the terrain's pooled
    bin means: what the drives' differences leave to any function of speed and yaw rate alone."""
    each = binned_points(terrain, root, per_drive=True)
    ref = each["bin"].map(_rows_bins(terrain, root))
    keep = ref.notna()
    rel = (each["p"][keep] - ref[keep]) / ref[keep]
    return float(np.sqrt(np.average(rel**2, weights=each["n"][keep])))


def _rows_bins(terrain: str, root: Path) -> Any:
    """The pooled mean power of each bin with at least 20 rows, by bin name."""
    import pandas as pd

    d = _rows(terrain, root)
    d["bin"] = (pd.cut(d["v"], SPEED_BINS, include_lowest=True, labels=False).astype(str) + ","
                + pd.cut(d["w"], RATE_BINS, include_lowest=True, labels=False).astype(str))
    g = d.groupby("bin").agg(p=("p", "mean"), n=("p", "size"))
    return g["p"][g["n"] >= MIN_ROWS]


def drive_power(robot: Any, v: Any, w: Any) -> Any:
    """The simulator's steady drive power (W, electronics left out, as the drivers' currents) at
    speed v and yaw rate w: a float for floats, an array for arrays."""
    g = robot.geometry
    wl, wr = g.wheel_speeds(np.asarray(v, float), np.asarray(w, float))
    p = true_power_w(robot, wl, wr, 0.0 * wl, 0.0 * wr, VOLT) - robot.electronics.battery_side_w
    return float(p) if np.ndim(p) == 0 else p


def weighted_error(robot: Any, points: Any) -> float:
    """The points' RMS relative error, each weighted by its rows."""
    rel = (drive_power(robot, points["v"].to_numpy(), points["w"].to_numpy()) - points["p"].to_numpy()) / points["p"]
    return float(np.sqrt(np.average(rel**2, weights=points["n"])))


#: The baseline: the calibration on four operating points only (straight and turning in place,
#: on both terrains), whose scrub saturates within 0.05 rad/s at any speed.
FOUR_POINT = {"no_load_current_a": 1.7313, "coulomb_friction_nm": 1.1582, "scrub_torque_nm": 115.553}


def four_point_robot() -> Any:
    base = load_platform("husky_a200")
    return replace(base, motor=replace(base.motor, no_load_current_a=FOUR_POINT["no_load_current_a"],
                                       coulomb_friction_nm=FOUR_POINT["coulomb_friction_nm"]),
                   drivetrain=replace(base.drivetrain, scrub_torque_nm=FOUR_POINT["scrub_torque_nm"],
                                      scrub_onset_rad_per_m=0.0))


def solve(points: Any, rest_w: float, *, onset: bool = True) -> tuple[Any, Any]:
    """The calibrated robot and scipy's result; ``onset=False`` holds the scrub's onset at 0."""
    from scipy.optimize import least_squares

    base = load_platform("husky_a200")
    idle = rest_w / (2 * VOLT)
    v, w, p, n = (points[c].to_numpy() for c in ("v", "w", "p", "n"))

    def robot_for(x: np.ndarray) -> Any:
        nl, cf, scrub, k = (*x, 0.0) if len(x) == 3 else x
        return replace(base, motor=replace(base.motor, idle_current_a=idle, no_load_current_a=nl,
                                           coulomb_friction_nm=cf, viscous_friction_nms=0.0),
                       drivetrain=replace(base.drivetrain, scrub_torque_nm=scrub, scrub_viscous_nms=0.0,
                                          scrub_onset_rad_per_m=k))

    def residual(x: np.ndarray) -> np.ndarray:
        return (drive_power(robot_for(x), v, w) - p) / p * np.sqrt(n)

    x0, lo, hi = [1.0, 1.0, 100.0, 0.5], [0.0, 0.0, 0.0, 0.0], [20.0, 200.0, 2000.0, 20.0]
    m = 4 if onset else 3
    fit = least_squares(residual, x0=x0[:m], bounds=(lo[:m], hi[:m]), xtol=1e-12)
    return robot_for(fit.x), fit


def solve_terrain(points: Any, joint: Any) -> tuple[dict[str, float], Any]:
    """The parameters one terrain's points set (no-load current, rolling resistance, scrub moment
    and onset), the jointly calibrated robot's motors otherwise held; and the robot with them."""
    from scipy.optimize import least_squares

    v, w, p, n = (points[c].to_numpy() for c in ("v", "w", "p", "n"))
    names = ("no_load_current_a", "rolling_resistance", "scrub_torque_nm", "scrub_onset_rad_per_m")

    def robot_for(x: np.ndarray) -> Any:
        nl, crr, scrub, k = x
        return replace(joint, motor=replace(joint.motor, no_load_current_a=nl),
                       drivetrain=replace(joint.drivetrain, rolling_resistance=crr, scrub_torque_nm=scrub,
                                          scrub_onset_rad_per_m=k))

    def residual(x: np.ndarray) -> np.ndarray:
        return (drive_power(robot_for(x), v, w) - p) / p * np.sqrt(n)

    fit = least_squares(residual, x0=[1.4, 0.02, 130.0, 0.7], bounds=([0, 0, 0, 0], [20, 1, 2000, 20]), xtol=1e-12)
    return dict(zip(names, (float(x) for x in fit.x), strict=True)), robot_for(fit.x)


def per_terrain(joint: Any, root: Path = REALPOWER) -> Any:
    """Per terrain: the solved parameters, its weighted RMS error, the joint calibration's on the
    same points and the drive-to-drive floor (one row each)."""
    import pandas as pd

    rows = []
    for folder, name in TERRAIN_NAMES.items():
        points = binned_points(folder, root)
        values, robot = solve_terrain(points, joint)
        rows.append({"terrain": name, "points": len(points), "rows": int(points["n"].sum()), **values,
                     "error": weighted_error(robot, points), "joint_error": weighted_error(joint, points),
                     "drive_floor": drive_floor(folder, root)})
    return pd.DataFrame(rows)


def main() -> int:
    import pandas as pd

    if not REALPOWER.is_dir():
        print(f"{REALPOWER} is not on this machine (the BorealTC recordings are needed)")
        return 1
    ops = {t: operating_points(t) for t in TERRAINS}
    points = pd.concat([binned_points(t).assign(terrain=t) for t in TERRAINS], ignore_index=True)
    rest = float(np.mean([pt["rest"][0] for pt in ops.values()]))
    robot, fit = solve(points, rest)
    coulomb_only, _ = solve(points, rest, onset=False)
    m, d = robot.motor, robot.drivetrain
    print(f"{len(points)} operating points ({int(points['n'].sum())} rows) on {', '.join(TERRAINS)}")
    print(f"fitted: idle_current_a {m.idle_current_a:.4f}, no_load_current_a {m.no_load_current_a:.4f}, "
          f"coulomb_friction_nm {m.coulomb_friction_nm:.4f}, scrub_torque_nm {d.scrub_torque_nm:.3f}, "
          f"scrub_onset_rad_per_m {d.scrub_onset_rad_per_m:.4f} (cost {fit.cost:.3g})")
    four = four_point_robot()
    print(f"RMS relative error over the points, weighted by rows: fitted {weighted_error(robot, points) * 100:.1f} %; "
          f"onset held at 0 {weighted_error(coulomb_only, points) * 100:.1f} %; "
          f"the four-point calibration (baseline) {weighted_error(four, points) * 100:.1f} %")
    for t in TERRAINS:
        on = points[points["terrain"] == t]
        print(f"  {t}: fitted {weighted_error(robot, on) * 100:.1f} %, baseline {weighted_error(four, on) * 100:.1f} % "
              f"({len(on)} points, {int(on['n'].sum())} rows)")
    points["simulated"] = drive_power(robot, points["v"].to_numpy(), points["w"].to_numpy())
    points["onset_0"] = drive_power(coulomb_only, points["v"].to_numpy(), points["w"].to_numpy())
    print(points.round(3).to_string(index=False))
    print("\nper terrain (the description's terrain: section), the motors' values held:")
    print(per_terrain(load_platform("husky_a200")).round(4).to_string(index=False))
    return 0


if __name__ == "__main__":
    sys.exit(main())
