"""High-level simulator entry points used by the CLI and later stages."""

from __future__ import annotations

import time
from collections.abc import Callable
from pathlib import Path

import numpy as np

from powerfit.core.errors import ConfigError
from powerfit.core.maps import MAP_RESOLUTION_M, MAX_CELLS, OccupancyMap
from powerfit.core.robot import RobotDescription, default_platform
from powerfit.sim.logs import SimRun
from powerfit.sim.robot import Simulator
from powerfit.sim.teleop import BURGER_V_MAX_MPS, drive_teleop
from powerfit.sim.world import BUNDLED_WORLDS, GridWorld, VectorWorld, World, bundled_world, load_world

__all__ = ["FULL_DISCHARGE_V", "known_map", "render_map", "resolve_world", "simulate_teleop"]

#: The thesis's runs went from 12.3 V down to 11.2 V (section 3.5).
FULL_DISCHARGE_V = (12.3, 11.2)


def resolve_world(world: str | Path | None, default: str = "open_room") -> World:
    """A bundled world by name, or a world/map YAML by path."""
    if world is None:
        return bundled_world(default)
    if str(world) in BUNDLED_WORLDS:
        return bundled_world(str(world))
    path = Path(world)
    if not path.exists():
        raise ConfigError(f"{world}: no such world file, and not a bundled world "
                          f"({', '.join(BUNDLED_WORLDS)})")
    if path.suffix.lower() in (".pgm", ".png", ".bmp", ".jpg", ".jpeg"):
        beside = next((p for p in sorted(path.parent.glob("*.yaml")) if path.name in p.read_text(errors="replace")),
                      None)
        hint = f" ({beside})" if beside is not None else ""
        raise ConfigError(f"{world}: a map's image, not its description; pass the map_server YAML that names it{hint}")
    return load_world(path)


def teleop_world(robot: RobotDescription) -> str:
    """The bundled world a robot is teleoperated in by default: the 5 x 5 m ``open_room`` for a
    TurtleBot3-sized robot; the 40 x 40 m ``open_field`` for one whose look-ahead (scaled with its
    top speed, :data:`powerfit.sim.teleop.BURGER_V_MAX_MPS`) would keep it turning back from the
    room's walls (a Husky in the room never passes 0.06 m/s)."""
    return "open_field" if robot.limits.v_max_mps > 2 * BURGER_V_MAX_MPS else "open_room"


#: the latest session start a ROS 1 bag can stamp (its header times are signed 32-bit seconds),
#: less a day of the longest session
MAX_EPOCH_S = 2**31 - 1 - 86_400


def simulate_teleop(*, robot: RobotDescription | None = None, world: World | None = None,
                    minutes: float | None = None, full_discharge: bool = False, seed: int = 0,
                    start: tuple[float, float, float] | None = None, epoch_s: float | None = None,
                    progress: Callable[[float], None] | None = None) -> SimRun:
    """Drive the robot by the teleop programs for ``minutes``, or from 12.3 V to 11.2 V (the
    thesis's 3S LiPo; another pack from 90 % charge to its cut-off voltage).

    ``epoch_s`` stamps the session's start (default: the wall clock when it starts, as a robot's
    logs are stamped), so sessions simulated one after another never share a clock."""
    if full_discharge == (minutes is not None):
        raise ConfigError("give either --minutes M or --full-discharge")
    if minutes is not None and not minutes > 0:
        raise ConfigError(f"--minutes {minutes}: must be > 0")
    if epoch_s is not None and not (np.isfinite(epoch_s) and 0 <= epoch_s <= MAX_EPOCH_S):
        raise ConfigError(f"session start (epoch, --start-time) {epoch_s}: must be seconds since 1970 from 0 to {MAX_EPOCH_S} "
                          "(a day before 2038-01-19, where a ROS 1 bag's signed 32-bit seconds end)")
    epoch_ns = time.time_ns() // 10**6 * 10**6 if epoch_s is None else round(epoch_s * 1e9)
    robot = robot or default_platform()
    world = world or bundled_world(teleop_world(robot))
    thesis_pack = robot.battery.thesis_pack
    sim = Simulator(robot, world, start=start, voltage0_v=FULL_DISCHARGE_V[0] if thesis_pack else None, seed=seed)
    if full_discharge:                 # the thesis's 12.3 -> 11.2 V; another pack down to its cut-off
        stop_v = FULL_DISCHARGE_V[1] if thesis_pack else robot.battery.cutoff_v
        drive_teleop(sim, stop_voltage_v=stop_v, seed=seed, progress=progress)
    else:
        drive_teleop(sim, duration_s=float(minutes) * 60.0, seed=seed, progress=progress)  # type: ignore[arg-type]
    return SimRun(sim, seed, sim.world.start if start is None else start, epoch_ns)


def render_map(world: World, resolution_m: float = MAP_RESOLUTION_M, margin_m: float = 0.1) -> OccupancyMap:
    """Rasterise a world into an occupancy map (a cell is occupied when an obstacle touches it)."""
    if not (np.isfinite(resolution_m) and resolution_m > 0):
        raise ConfigError(f"resolution {resolution_m}: must be a finite number of metres > 0")
    if isinstance(world, GridWorld):
        return OccupancyMap(world.occupied.astype(float), world.resolution_m, world.origin, terrain=world.terrain)
    assert isinstance(world, VectorWorld)
    x0, y0, x1, y1 = world.bounds
    x0, y0 = np.floor((x0 - margin_m) / resolution_m) * resolution_m, np.floor((y0 - margin_m) / resolution_m) * resolution_m
    cols = int(np.ceil((x1 + margin_m - x0) / resolution_m))
    rows = int(np.ceil((y1 + margin_m - y0) / resolution_m))
    if rows * cols > MAX_CELLS:
        where = getattr(world, "source", "") or world.name
        raise ConfigError(f"{where}: spans {x1 - x0:.3g} x {y1 - y0:.3g} m, {rows}x{cols} cells at {resolution_m} m; "
                          f"a map has at most {MAX_CELLS} (check the world's coordinates are in metres, or map it "
                          "coarser with `map build --resolution`)")
    xs = x0 + (np.arange(cols) + 0.5) * resolution_m
    ys = y0 + (np.arange(rows) + 0.5) * resolution_m
    occ = world.touched(xs, ys, resolution_m / 2)   # a cell whose centre lies within half a cell of a solid
    return OccupancyMap(occ.astype(float), resolution_m, (float(x0), float(y0)), terrain=world.terrain)


def known_map(world: World) -> OccupancyMap:
    """The map the robot is given: the world without its hidden obstacles (those only the lidar
    finds), rasterised at the thesis's resolution."""
    return render_map(world.without(hidden=True) if isinstance(world, VectorWorld) else world)
