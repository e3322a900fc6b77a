"""The simulated robot: differential drive, wheel limits, battery, and its true power.

:class:`Simulator` advances in control periods (``step(v, omega, duration_s)``); inside one
period the physics runs at ``dt_s`` (200 Hz by default) fully vectorised: the wheel speed
ramps toward its target at the servo's acceleration limit, the pose is integrated with the
midpoint heading, collisions are checked at every substep, and the battery is discharged
by the true power of :mod:`powerfit.sim.power`. Everything is kept in a :class:`Trace` at
``dt_s`` from which sensors (:mod:`powerfit.sim.sensors`) and logs are produced.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from powerfit.core.errors import SimulationError
from powerfit.core.robot import Drive, RobotDescription
from powerfit.sim.power import true_power_w
from powerfit.sim.world import World

__all__ = ["TRACE_FIELDS", "Collision", "Simulator", "Trace", "terrain_shares", "wheel_targets"]

TRACE_FIELDS = ("t_s", "x", "y", "theta", "wl", "wr", "acc_l", "acc_r", "v", "omega", "a",
                "alpha", "phi_l", "phi_r", "power_w", "voltage_v", "current_a", "soc",
                "cmd_v", "cmd_omega", "terrain")
#: what the trace's ``terrain`` holds where the world has no terrain layer
NO_TERRAIN = -1.0


def wheel_targets(p: RobotDescription, v_mps: float, omega_radps: float,
                  voltage_v: float) -> tuple[float, float]:
    """Wheel speed targets (rad/s) for a command, as the firmware computes them.

    The command is clamped to the firmware limits (a car's turn rate also to its speed over its
    tightest turn's radius: it cannot turn in place), turned into wheel speeds by thesis
    eq. 3.5–3.6 (a car's driven rear wheels, through its differential), and each wheel is clamped to the servo's limit at the present supply voltage
    (thesis table 3.7) — which is why, at high commands, the robot falls short of them.
    """
    lim, g = p.limits, p.geometry
    v = float(np.clip(v_mps, -lim.v_max_mps, lim.v_max_mps))
    w = float(g.steerable(v, np.clip(omega_radps, -lim.omega_max_radps, lim.omega_max_radps)))  # a car: its turn radius
    wl, wr = g.wheel_speeds(v, w)
    cap = float(lim.wheel_limit(voltage_v))
    return float(np.clip(wl, -cap, cap)), float(np.clip(wr, -cap, cap))


def terrain_shares(sim: Simulator) -> dict[str, dict[str, float]]:
    """Per terrain the simulator's robot crossed, its share of the true distance and energy."""
    layer, tr = sim.world.terrain, sim.trace
    if layer is None or not len(tr):
        return {}
    ground = tr["terrain"].astype(int)
    step = np.abs(tr["v"]) * sim.dt_s
    energy = tr["power_w"] * sim.dt_s
    dist_total, energy_total = float(step.sum()), float(energy.sum())
    out = {}
    for k in np.unique(ground):
        on = ground == k
        out[layer.classes[k]] = {"distance_share": float(step[on].sum() / dist_total) if dist_total > 0 else 0.0,
                                 "energy_share": float(energy[on].sum() / energy_total) if energy_total > 0 else 0.0,
                                 "distance_m": float(step[on].sum()), "energy_j": float(energy[on].sum())}
    return out


@dataclass(frozen=True, slots=True)
class Collision:
    t_s: float
    x: float
    y: float


class Trace:
    """The simulator's ground truth at every physics substep.

    Stored in buffers that double when full, so appending a step is amortised O(step) and
    reading a field is a read-only view — the ROS node reads it every 20 ms tick for hours, and
    joining every chunk on each read grew with the length of the run.
    """

    def __init__(self) -> None:
        self._buf: dict[str, np.ndarray] = {k: np.zeros(0) for k in TRACE_FIELDS}
        self._n = 0

    def append(self, **arrays: np.ndarray) -> None:
        m = len(arrays["t_s"])
        if self._n + m > len(self._buf["t_s"]):
            cap = max(1024, 2 * len(self._buf["t_s"]), self._n + m)
            for k, b in self._buf.items():
                grown = np.empty(cap)
                grown[:self._n] = b[:self._n]
                self._buf[k] = grown
        for k in TRACE_FIELDS:
            self._buf[k][self._n:self._n + m] = arrays[k]
        self._n += m

    def arrays(self) -> dict[str, np.ndarray]:
        return {k: self[k] for k in TRACE_FIELDS}

    def __getitem__(self, key: str) -> np.ndarray:
        view = self._buf[key][:self._n]
        view.flags.writeable = False
        return view

    def __len__(self) -> int:
        return self._n


class Simulator:
    """A TurtleBot3-like robot in a world.

    Args:
        params: robot parameters (the Burger by default).
        world: where it drives.
        start: initial pose (x, y, θ); the world's start when omitted.
        voltage0_v: initial open-circuit pack voltage (default: 12.3 V as the thesis's runs for a
            3S LiPo, the pack's voltage at 90 % charge otherwise).
        seed: seeds slip noise (and the sensors built on the trace).
        dt_s: physics step (≥ 100 Hz).
    """

    def __init__(self, params: RobotDescription, world: World, *, start: tuple[float, float, float] | None = None,
                 voltage0_v: float | None = None, seed: int = 0, dt_s: float = 0.005) -> None:
        if not 0 < dt_s <= 0.01:
            raise SimulationError(f"dt_s = {dt_s}: the physics must run at 100 Hz or faster")
        self.p, self.world, self.dt_s = params, world, dt_s
        layer = world.terrain
        if layer is not None:
            layer.check(params)
        #: the description on each of the world's terrain classes (its drive parameters there)
        self._on_terrain = [params.on_terrain(name) for name in layer.classes] if layer is not None else []
        self.rng = np.random.default_rng(seed)
        x, y, th = start if start is not None else world.start
        if float(world.clearance(np.array([x, y]))) < params.geometry.robot_radius_m:
            raise SimulationError(f"start ({x}, {y}) is within {params.geometry.robot_radius_m} m of an obstacle")
        self.t_s, self.x, self.y, self.theta = 0.0, float(x), float(y), float(th)
        self.wl = self.wr = 0.0
        self._curve = 0.0                    # a car's steering: its rear wheels' spread over their sum
        self.phi_l = self.phi_r = 0.0
        if voltage0_v is None:              # the thesis's 12.3 V for a 3S LiPo; 90 % charge for any other pack
            b = params.battery
            voltage0_v = 12.3 if b.thesis_pack else float(b.ocv(0.9))
        self.soc = params.battery.soc_at_ocv(voltage0_v)
        self.voltage_v = float(params.battery.ocv(self.soc))
        self._slip = np.zeros(2)
        self.collisions: list[Collision] = []
        self.depleted = False
        self.trace = Trace()
        # the last step at a glance, for the control loop and the sensors
        self._clear_at = (np.nan, np.nan, np.nan)   # (x, y, clearance there)
        self.current_a = 0.5                 # pack current at the end of the last step (A); idle before any
        self.step_power_w = float("nan")     # mean terminal power over the last step (W)

    # -- physics -----------------------------------------------------------------------
    def step(self, v_mps: float, omega_radps: float, duration_s: float) -> None:
        """Hold the command (v, ω) for ``duration_s`` and advance the physics."""
        n = max(1, round(duration_s / self.dt_s))
        p, dt = self.p, self.dt_s
        g, bat = p.geometry, p.battery
        if self.depleted:
            v_mps = omega_radps = 0.0
        tl, tr = wheel_targets(p, v_mps, omega_radps, self.voltage_v)
        k = np.arange(1, n + 1) * (p.limits.wheel_accel_max_radps2 * dt)
        if g.drive is Drive.ackermann:
            # a car: the drive motor ramps the rear axle's speed, the steering holds the curvature
            # (each wheel ramping on its own would pivot the car tighter than it can steer)
            r0, rt = (self.wl + self.wr) / 2, (tl + tr) / 2
            if abs(rt) > 1e-9:
                self._curve = (tr - tl) / (tr + tl)          # the rear wheels' spread over their sum
            axle = r0 + np.clip(rt - r0, -k, k)
            wl, wr = axle * (1 - self._curve), axle * (1 + self._curve)
        else:
            wl = self.wl + np.clip(tl - self.wl, -k, k)
            wr = self.wr + np.clip(tr - self.wr, -k, k)
        acc_l = np.diff(wl, prepend=self.wl) / dt
        acc_r = np.diff(wr, prepend=self.wr) / dt
        # slip: slowly varying ground-speed error per wheel (odometry does not see it)
        self._slip = 0.98 * self._slip + 0.2 * p.sensors.slip_std * self.rng.standard_normal(2)
        r = g.wheel_radius_m
        gl, gr = wl * r * (1 + self._slip[0]), wr * r * (1 + self._slip[1])
        v, omega = g.body_motion(gl, gr)
        theta = self.theta + np.cumsum(omega) * dt
        mid = theta - omega * dt / 2
        x = self.x + np.cumsum(v * np.cos(mid)) * dt
        y = self.y + np.cumsum(v * np.sin(mid)) * dt
        # collisions: a substep that brings the body closer to an obstacle than its radius
        clear = self.world.clearance(np.stack([x, y], axis=-1))
        prev = np.concatenate([[self._clearance_here()], clear[:-1]])
        bad = np.flatnonzero((clear < g.robot_radius_m) & (clear < prev - 1e-12))
        if bad.size:
            i = int(bad[0])
            keep_x = x[i - 1] if i else self.x
            keep_y = y[i - 1] if i else self.y
            keep_th = theta[i - 1] if i else self.theta
            x[i:], y[i:], theta[i:] = keep_x, keep_y, keep_th
            v[i:] = omega[i:] = 0.0
            wl[i:] = wr[i:] = 0.0
            acc_l[i:] = acc_r[i:] = 0.0    # the obstacle stops the wheels: the motors do not pay for the blow
            self.collisions.append(Collision(self.t_s + (i + 1) * dt, float(keep_x), float(keep_y)))
        # battery: power at the terminals, current from the pack's Thevenin model
        ocv = float(bat.ocv(self.soc))
        power, ground = self._true_power(x, y, wl, wr, acc_l, acc_r)
        rint = bat.internal_resistance_ohm
        disc = ocv * ocv - 4 * rint * power
        if np.any(disc < 0):
            raise SimulationError(f"the {self.p.name}'s battery cannot deliver {power.max():.3g} W at {ocv:.2f} V (its "
                                  f"{rint:g} Ω internal resistance allows at most {ocv * ocv / (4 * rint):.3g} W): "
                                  "check the description's battery, motor and electronics values")
        current = (ocv - np.sqrt(disc)) / (2 * rint) if rint > 0 else power / ocv
        voltage = ocv - current * rint
        soc = self.soc - np.cumsum(current) * dt / 3600.0 / bat.capacity_ah
        t = self.t_s + np.arange(1, n + 1) * dt
        phi_l = self.phi_l + np.cumsum(wl) * dt
        phi_r = self.phi_r + np.cumsum(wr) * dt
        a = r * (acc_l + acc_r) / 2
        alpha = r * (acc_r - acc_l) / g.track_m
        self.trace.append(t_s=t, x=x, y=y, theta=theta, wl=wl, wr=wr, acc_l=acc_l, acc_r=acc_r,
                          v=v, omega=omega, a=a, alpha=alpha, phi_l=phi_l, phi_r=phi_r,
                          power_w=power, voltage_v=voltage, current_a=current, soc=soc,
                          cmd_v=np.full(n, v_mps), cmd_omega=np.full(n, omega_radps), terrain=ground)
        self.t_s = float(t[-1])
        self.x, self.y, self.theta = float(x[-1]), float(y[-1]), float(theta[-1])
        if not bad.size:                     # the next step starts here: its clearance is known
            self._clear_at = (self.x, self.y, float(clear[-1]))
        self.wl, self.wr = float(wl[-1]), float(wr[-1])
        self.phi_l, self.phi_r = float(phi_l[-1]), float(phi_r[-1])
        self.soc, self.voltage_v = float(soc[-1]), float(voltage[-1])
        self.current_a, self.step_power_w = float(current[-1]), float(np.mean(power))
        if self.voltage_v <= bat.cutoff_v:
            self.depleted = True

    def _true_power(self, x: np.ndarray, y: np.ndarray, wl: np.ndarray, wr: np.ndarray, acc_l: np.ndarray,
                    acc_r: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The true power at each substep, on the terrain under the robot's true position there,
        and that terrain's class index (``NO_TERRAIN`` without a layer)."""
        layer = self.world.terrain
        if layer is None:
            return true_power_w(self.p, wl, wr, acc_l, acc_r, self.voltage_v), np.full(len(x), NO_TERRAIN)
        ground = layer.at(np.stack([x, y], axis=-1))
        power = np.empty(len(x))
        for k in np.unique(ground):
            on = ground == k
            power[on] = true_power_w(self._on_terrain[k], wl[on], wr[on], acc_l[on], acc_r[on], self.voltage_v)
        return power, ground.astype(float)

    def _clearance_here(self) -> float:
        """Clearance at the present position (kept from the step that ended here)."""
        if self._clear_at[:2] != (self.x, self.y):
            self._clear_at = (self.x, self.y, float(self.world.clearance(np.array([self.x, self.y]))))
        return self._clear_at[2]

    # -- conveniences ---------------------------------------------------------------------
    @property
    def pose(self) -> tuple[float, float, float]:
        return self.x, self.y, self.theta

    @property
    def energy_j(self) -> float:
        """True electrical energy drawn so far (J)."""
        pw = self.trace["power_w"]
        return float(pw.sum() * self.dt_s) if pw.size else 0.0

    def clearance_ahead(self, distance_m: float) -> float:
        """Clearance of the point ``distance_m`` ahead of the robot along its heading."""
        px = self.x + distance_m * np.cos(self.theta)
        py = self.y + distance_m * np.sin(self.theta)
        return float(self.world.clearance(np.array([px, py])))
