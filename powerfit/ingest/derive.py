"""Derived columns: power with discharge positive, state of charge, accelerations, wheel speeds."""

from __future__ import annotations

import numpy as np

__all__ = ["SOC_TOLERANCE", "SOC_VOLTAGE_RANGES", "derivative", "power_with_sign", "soc_coulomb",
           "soc_coulomb_checked", "soc_from_percentage", "soc_from_voltage", "wheel_speed_unit"]

#: Linear voltage→SoC maps: the thesis's runs (12.3 V full, 11.2 V end) and the ROS 2 node.
SOC_VOLTAGE_RANGES = {"thesis": (11.2, 12.3), "ros2": (10.5, 12.3)}


def power_with_sign(voltage_v: np.ndarray, current_a: np.ndarray) -> tuple[np.ndarray, np.ndarray, str]:
    """``P = V·I`` with discharge positive, whatever the source's sign convention.

    A robot always draws power while logging (electronics never sleep), so the sign of the
    median current tells the convention: ROS's ``BatteryState`` is negative while discharging.
    Returns power, current (discharge positive) and a description of the convention found.
    """
    med = float(np.nanmedian(current_a)) if current_a.size else 0.0
    if med < 0:
        return -voltage_v * current_a, -current_a, "discharge negative (ROS BatteryState convention); flipped"
    return voltage_v * current_a, current_a, "discharge positive; kept"


def soc_from_percentage(pct: np.ndarray, voltage_v: np.ndarray) -> tuple[np.ndarray | None, str]:
    """Use ``BatteryState.percentage`` when it is a real SoC; detect the ROS 1 firmware's V/11.1.

    Returns (soc in 0..1 or None, explanation).
    """
    p = pct[np.isfinite(pct)]
    if p.size == 0:
        return None, "percentage is empty or NaN"
    n = min(pct.size, voltage_v.size)
    ratio = pct[:n] / np.where(voltage_v[:n] != 0, voltage_v[:n], np.nan)
    if np.nanmax(p) > 1.0 and np.nanstd(ratio) < 1e-3 * np.nanmean(np.abs(ratio)):
        return None, (f"percentage is voltage/{1 / np.nanmean(ratio):.3g} (as the TurtleBot3's ROS 1 firmware fills it), "
                      "not a state of charge")
    if np.nanmin(p) >= 0 and np.nanmax(p) <= 1.0 and np.nanstd(p) > 0:
        return np.clip(pct, 0, 1), "percentage (0-1 scale)"
    if np.nanmin(p) >= 0 and np.nanmax(p) <= 100.0 and np.nanmax(p) > 1.0:
        return np.clip(pct / 100.0, 0, 1), "percentage (0-100 scale)"
    return None, f"percentage values {np.nanmin(p):.3g}..{np.nanmax(p):.3g} are not a state of charge"


def soc_from_voltage(voltage_v: np.ndarray, rate_hz: float, vrange: tuple[float, float]) -> np.ndarray:
    """Linear map of the (median-smoothed, 5 s) voltage from ``vrange`` onto 0..1."""
    from scipy.ndimage import median_filter

    size = max(1, int(5 * rate_hz) | 1)
    v = median_filter(voltage_v, size=size, mode="nearest") if voltage_v.size >= size else voltage_v
    lo, hi = vrange
    return np.clip((v - lo) / (hi - lo), 0, 1)


def soc_coulomb(t_s: np.ndarray, current_a: np.ndarray, soc0: float, capacity_ah: float) -> np.ndarray:
    """Coulomb counting: SoC falls by ∫I dt / capacity (current discharge positive)."""
    dq = np.concatenate([[0.0], 0.5 * (current_a[1:] + current_a[:-1]) * np.diff(t_s)])
    return soc0 - np.cumsum(dq) / 3600.0 / capacity_ah


#: How far a coulomb-counted SoC may leave [0, 1] before the capacity is called wrong: a start
#: read off a voltage (an open-circuit curve, or the thesis's map) is good to about this much.
SOC_TOLERANCE = 0.05


def soc_coulomb_checked(t_s: np.ndarray, current_a: np.ndarray, soc0: float, capacity_ah: float,
                        where: str) -> tuple[np.ndarray, tuple[float, float] | None]:
    """:func:`soc_coulomb` clipped to [0, 1], with the range it ran over when it had to be clipped;
    an :class:`IngestError` naming the capacity when it leaves [0, 1] by more than
    :data:`SOC_TOLERANCE` (the pack is not the one given)."""
    from powerfit.core.errors import IngestError

    i = np.nan_to_num(current_a)
    soc = soc_coulomb(t_s, i, soc0, capacity_ah)
    lo, hi = float(soc.min()), float(soc.max())
    if lo < -SOC_TOLERANCE or hi > 1 + SOC_TOLERANCE:
        used = float(np.trapezoid(i, t_s)) / 3600.0
        raise IngestError(f"{where}: coulomb-counted SoC runs {lo:.2f}..{hi:.2f}: the run draws {used:.3g} Ah from a "
                          f"{capacity_ah:g} Ah pack starting at {soc0:.2f}; pass --capacity-ah with the pack's real "
                          "capacity (or --platform / the recipe's battery with the right pack)")
    return np.clip(soc, 0.0, 1.0), ((lo, hi) if lo < 0 or hi > 1 else None)


def derivative(y: np.ndarray, rate_hz: float, window_s: float = 0.5) -> np.ndarray:
    """Smoothed derivative (Savitzky–Golay, quadratic) of an evenly sampled signal."""
    win = max(5, round(window_s * rate_hz) | 1)
    if y.size < win:
        return np.gradient(y, 1.0 / rate_hz) if y.size > 1 else np.zeros_like(y)
    from scipy.signal import savgol_filter  # here, not at import: scipy.signal costs the CLI 1.6 s to load

    return savgol_filter(y, win, 2, deriv=1, delta=1.0 / rate_hz, mode="interp")


def wheel_speed_unit(wheel_mean: np.ndarray, v_mps: np.ndarray, radius_m: float) -> tuple[float, str]:
    """Factor that turns joint_states velocities into rad/s, from agreement with odometry.

    ROS 1 firmware reports rad/s (mean wheel speed ≈ v/R); the ROS 2 node reports m/s at the
    wheel (≈ v). The least-squares slope of wheel mean against v tells which.
    """
    moving = np.abs(v_mps) > 0.02
    if moving.sum() < 10:
        return 1.0, "rad/s (assumed: too little motion to check against odometry)"
    k = float(np.dot(wheel_mean[moving], v_mps[moving]) / np.dot(v_mps[moving], v_mps[moving]))
    if abs(k - 1.0) < abs(k - 1.0 / radius_m):
        return 1.0 / radius_m, f"m/s at the wheel (slope {k:.3g} against odometry; ROS 2 node); converted to rad/s"
    return 1.0, f"rad/s (slope {k:.3g} against odometry ≈ 1/R)"
