"""The simulator's *true* power physics — never fitted, never imported by ``fit``.

Battery-side electrical power of a differential-drive robot, from first principles:

* **Electronics** (SBC, lidar, OpenCR): constant-power loads behind one regulator of
  efficiency ``η_reg``: ``P_e = Σ P_load / η_reg``.
* **Idle servos**: each Dynamixel draws a constant standby current, ``P_idle = 2 · I_idle · V``
  (this is where battery voltage enters at rest).
* **Each wheel** is a DC servo referred to its output shaft. The ground and body demand
  forces ``F_l, F_r`` from the chassis equations::

      m·a            = F_l + F_r                    (linear acceleration)
      I_z·α + M_scrub = (F_r − F_l) · L/2           (yaw; M_scrub = tyre/caster scrub)

  with M_scrub = M·tanh(ω / (ω_s + k·|v|)): saturated within ω_s at rest, building with the
  tyres' lateral slip angle while driving (k = 0: Coulomb at any speed; see ``Drivetrain``),

  plus rolling resistance ``C_rr·m·g/2`` per wheel. Wheel torque
  ``τ_w = R·F + J_w·ω̇_w`` passes the gearbox (÷η_g when driving, ×η_g when back-driven),
  Coulomb and viscous friction are added, the current is ``i = τ/k_t`` and the electrical
  power ``τ·ω + R_w·i²`` (back-EMF work plus copper loss), divided by the driver efficiency;
  a turning motor may also draw a no-load current ``I_nl`` whatever its load (``I_nl·V``).
  There is no regeneration: a wheel never returns power to the battery.

All functions are vectorised over numpy arrays of any (common) shape.
"""

from __future__ import annotations

import numpy as np

from powerfit.core.robot import RobotDescription

__all__ = ["idle_power_w", "true_power_w", "wheel_power_w"]

G_MPS2 = 9.81


def idle_power_w(p: RobotDescription, voltage_v: float | np.ndarray) -> np.ndarray:
    """Power drawn with the robot at rest: electronics plus the servos' standby current."""
    return p.electronics.battery_side_w + 2.0 * p.motor.idle_current_a * np.asarray(voltage_v)


def wheel_power_w(p: RobotDescription, wheel_radps: np.ndarray, wheel_acc_radps2: np.ndarray,
                  force_n: np.ndarray) -> np.ndarray:
    """Battery-side power (W) of one wheel's servo, without its standby draw.

    Args:
        wheel_radps: wheel angular speed, any shape.
        wheel_acc_radps2: wheel angular acceleration, same shape.
        force_n: ground force this wheel must deliver for the chassis (not rolling resistance).
    """
    g, m, d = p.geometry, p.motor, p.drivetrain
    w = np.asarray(wheel_radps, dtype=float)
    roll = d.rolling_resistance * g.mass_kg * G_MPS2 / 2.0 * np.tanh(w / d.smoothing_radps)
    tau_w = g.wheel_radius_m * (force_n + roll) + m.wheel_inertia_kgm2 * wheel_acc_radps2
    driving = tau_w * w >= 0.0
    tau_in = np.where(driving, tau_w / m.gear_efficiency, tau_w * m.gear_efficiency)
    tau = tau_in + m.coulomb_friction_nm * np.tanh(w / d.smoothing_radps) + m.viscous_friction_nms * w
    current = tau / m.torque_constant_nm_per_a
    p_elec = tau * w + m.winding_resistance_ohm * current**2
    return np.maximum(p_elec, 0.0) / m.driver_efficiency


def true_power_w(p: RobotDescription, wheel_left_radps: np.ndarray, wheel_right_radps: np.ndarray,
                 wheel_left_acc: np.ndarray, wheel_right_acc: np.ndarray,
                 voltage_v: float | np.ndarray) -> np.ndarray:
    """Total battery-side power (W) from wheel speeds and accelerations and the pack voltage."""
    g, d = p.geometry, p.drivetrain
    r, half = g.wheel_radius_m, g.wheel_separation_m / 2.0      # the wheels' lever arm (forces)
    wl, wr = np.asarray(wheel_left_radps, float), np.asarray(wheel_right_radps, float)
    omega = r * (wr - wl) / g.track_m                            # the kinematic track (motion)
    speed = np.abs(r * (wr + wl) / 2.0)
    a = r * (wheel_left_acc + wheel_right_acc) / 2.0
    alpha = r * (wheel_right_acc - wheel_left_acc) / g.track_m
    onset = d.smoothing_radps + d.scrub_onset_rad_per_m * speed  # the lateral slip's saturation (see Drivetrain)
    scrub = d.scrub_torque_nm * np.tanh(omega / onset) + d.scrub_viscous_nms * omega
    f_sum = g.mass_kg * a
    f_diff = (g.yaw_inertia_kgm2 * alpha + scrub) / half
    f_r, f_l = 0.5 * (f_sum + f_diff), 0.5 * (f_sum - f_diff)
    motion = wheel_power_w(p, wl, wheel_left_acc, f_l) + wheel_power_w(p, wr, wheel_right_acc, f_r)
    if p.motor.no_load_current_a:            # a turning motor's no-load draw (0 for the TurtleBot3's servos)
        spin = np.abs(np.tanh(wl / d.smoothing_radps)) + np.abs(np.tanh(wr / d.smoothing_radps))
        motion = motion + p.motor.no_load_current_a * np.asarray(voltage_v) * spin
    return idle_power_w(p, voltage_v) + motion
