"""One run's role topics as typed streams: read from its logs, cut where its clock jumps back.

:func:`read_run` gathers, for one run (its logs merged), each role's samples as a
:class:`Stream` — stamps in seconds of the chosen time base and named columns on them — into a
:class:`RunStreams`; :func:`split_at_clock_jumps` cuts it into the recordings a log holds when
its clock restarts. The pipeline resamples each piece onto the even grid.
"""

from __future__ import annotations

import difflib
from collections.abc import Sequence
from dataclasses import dataclass, fields
from typing import TYPE_CHECKING

import numpy as np

from powerfit.core.choices import TimeBase
from powerfit.core.errors import IngestError, RoleError
from powerfit.ingest.interfaces import LogFile, Topic
from powerfit.ingest.resample import BACKWARD_JUMP_S
from powerfit.ingest.roles import Role, required_roles, split_field

if TYPE_CHECKING:
    from powerfit.ingest.pipeline import IngestSettings

__all__ = ["CLOCK_OFFSET_S", "RunStreams", "Stream", "read_run", "split_at_clock_jumps"]

#: A topic whose header stamps differ from log time by more than this uses another clock.
CLOCK_OFFSET_S = 1.0


@dataclass(frozen=True, slots=True)
class Stream:
    """Samples of one role: stamps (s) and named columns on them, one row a stamp."""

    t: np.ndarray
    y: dict[str, np.ndarray]

    def cut(self, sl: slice) -> Stream:
        return Stream(self.t[sl], {k: v[sl] for k, v in self.y.items()})


@dataclass(frozen=True)
class RunStreams:
    """One run's role streams (see the module docstring).

    ``power`` holds the battery current (``current``, A, as read) and, where the current comes
    on the battery's own messages, the voltage on the same stamps (``voltage``); a current topic
    of its own has no voltage column — the pipeline puts the battery's voltage on its stamps."""

    where: str
    current_src: str
    battery: Stream                       # voltage, percentage
    power: Stream                         # current [, voltage]
    odom: Stream                          # v, omega
    joints: Stream | None = None          # wheels: (n, 2) left and right joint velocities
    imu: Stream | None = None             # ax
    cmd: Stream | None = None             # v, omega: the commands sent
    power_on_battery: bool = False        # the current rides on the battery's messages: one stream

    def streams(self) -> dict[str, Stream]:
        """Each stream present, by name, in a fixed order (battery, power, odom, then the optional)."""
        return {f.name: v for f in fields(self) if isinstance(v := getattr(self, f.name), Stream)}


#: the streams every run has (their clocks must jump together)
_REQUIRED_STREAMS = ("battery", "power", "odom")
#: how a stream is named in messages
_NAMES = {"battery": "battery", "power": "power", "odom": "odom", "joints": "joint", "imu": "imu", "cmd": "cmd"}


def _times(topic: Topic, base: TimeBase, warnings: list[str], clocks: dict[str, float]) -> np.ndarray:
    """Times (s) of a topic's messages in the chosen base; records the header clock offset."""
    log_s = topic.log_ns.astype(np.float64) / 1e9
    hdr = topic.header_ns()
    if hdr is not None and hdr.size:
        offset = float(np.median(topic.log_ns - hdr)) / 1e9
        clocks[topic.name] = offset
        if abs(offset) > CLOCK_OFFSET_S:
            warnings.append(f"{topic.name}: header stamps sit in another clock than log time "
                            f"(offset {offset:.6g} s, e.g. sim time vs epoch)")
    if base is TimeBase.header:
        if hdr is None:
            warnings.append(f"{topic.name}: has no header; its log time is used")
            return log_s
        return hdr.astype(np.float64) / 1e9
    return log_s


def _field(topic: Topic, paths: Sequence[str], where: str) -> dict[str, np.ndarray]:
    try:
        return topic.fields(list(paths))
    except KeyError as err:
        path = str(err.args[0])
        what = f"has no field {path!r}" if " " not in path else f"field {path}"
        close = difflib.get_close_matches(path, _leaf_paths(topic.first_message()), n=1)
        hint = f"; did you mean {close[0]!r}?" if close and " " not in path else ""
        raise IngestError(f"{where}: topic {topic.name} ({topic.msgtype}) {what}{hint}") from err


def _leaf_paths(msg: object, prefix: str = "", depth: int = 3) -> list[str]:
    """The dotted paths of a message's fields, nested messages opened ``depth`` levels."""
    out: list[str] = []
    for name in getattr(msg, "__dataclass_fields__", {}):
        value = getattr(msg, name)
        if hasattr(value, "__dataclass_fields__") and depth > 1:
            out += _leaf_paths(value, f"{prefix}{name}.", depth - 1)
        else:
            out.append(prefix + name)
    return out


def _wheel_order(topic: Topic) -> tuple[int, int]:
    names = topic.joint_names()
    li = next((i for i, n in enumerate(names) if "left" in n.lower()), 0)
    ri = next((i for i, n in enumerate(names) if "right" in n.lower()), 1)
    return li, ri


class _Reader:
    """The role topics of one run's logs, read once, concatenated per role."""

    def __init__(self, logs: list[LogFile], want: dict[Role, str], s: IngestSettings, warnings: list[str],
                 clocks: dict[str, float]) -> None:
        self.data: dict[Role, list[Topic]] = {}
        for lf in logs:
            got = lf.read([n for n in want.values() if n in lf.topics])
            for role, name in want.items():
                if name in got:
                    self.data.setdefault(role, []).append(got[name])
        self.where = ", ".join(str(lf.path) for lf in logs)
        self.s, self.warnings, self.clocks = s, warnings, clocks

    def series(self, role: Role, paths: Sequence[str], optional: Sequence[str] = ()) -> tuple[np.ndarray,
                                                                                              dict[str, np.ndarray]]:
        ts: list[np.ndarray] = []
        cols: dict[str, list[np.ndarray]] = {p: [] for p in [*paths, *optional]}
        for topic in self.data[role]:
            t = _times(topic, self.s.time, self.warnings, self.clocks)
            ts.append(t)
            f = _field(topic, paths, self.where)
            for p in optional:                  # fields a CSV export may lack: NaN when absent
                try:
                    f.update(topic.fields([p]))
                except KeyError:
                    f[p] = np.full(t.size, np.nan)
            for p in cols:
                cols[p].append(f[p])
        return np.concatenate(ts), {p: np.concatenate(v) for p, v in cols.items()}


def read_run(logs: list[LogFile], roles: dict[Role, str], s: IngestSettings, warnings: list[str],
             clocks: dict[str, float]) -> RunStreams:
    """Gather each role's series for one run (its logs merged)."""
    want = dict(roles)
    if s.current_topic:
        want[Role.current] = s.current_topic
    r = _Reader(logs, want, s, warnings, clocks)
    where = r.where
    voltage_role = Role.battery_voltage if Role.battery_voltage in roles else Role.battery
    for role in required_roles(roles):
        if role not in r.data:
            raise RoleError(f"{where}: no {role.value} topic ({roles[role]}) in this run")
    if voltage_role is Role.battery_voltage:       # the pack voltage from a field of any message
        path = split_field(s.topics[Role.battery_voltage])[1] or ""
        t, f = r.series(Role.battery_voltage, [path])
        battery = Stream(t, {"voltage": f[path], "percentage": np.full(t.size, np.nan)})
        current = np.full(t.size, np.nan)
    else:
        t, f = r.series(Role.battery, ["voltage"], optional=["current", "percentage"])
        battery = Stream(t, {"voltage": f["voltage"], "percentage": f["percentage"]})
        current = f["current"]
    if Role.current in want:
        if Role.current not in r.data:
            raise RoleError(f"{where}: the current topic {want[Role.current]} is not in this run")
        path = s.current_field or "data"
        ct, cf = r.series(Role.current, [path])
        cur = s.robot.sensors.acs712_current(cf[path]) if s.current_raw else cf[path]
        src = (f"{want[Role.current]}{'.' + s.current_field if s.current_field else ''} "
               f"({'ACS712 counts, thesis eq. 2.1-2.3' if s.current_raw else 'A'})")
        # raw here: cleaned (and the voltage put on the current's stamps) once split at clock jumps
        power, shared = Stream(ct, {"current": cur}), False
    elif voltage_role is Role.battery_voltage:
        raise RoleError(f"{where}: the pack voltage comes from {s.topics[Role.battery_voltage]}; name the current's "
                        "field too, e.g. --topic current=/status.total_current")
    else:
        usable = np.isfinite(current) & (current != 0)
        if usable.mean() < 0.5:
            cands = [n for lf in logs for n in lf.topics if "current" in n.lower() and n != roles[Role.battery]]
            hint = (f" (candidate: {cands[0]}" + (" — raw ADC counts? add --current-raw)" if "raw" in cands[0] else ")")
                    if cands else "")
            raise RoleError(f"{where}: no topic carries battery current: {roles[Role.battery]}.current is "
                            f"{'NaN' if not np.isfinite(current).any() else 'zero'} in {100 * (1 - usable.mean()):.0f}% "
                            "of messages; stock TurtleBot3 firmware does not publish it — pass "
                            f"--current-topic NAME (amperes, or --current-raw for ACS712 ADC counts){hint}")
        src = f"{roles[Role.battery]}.current"
        power, shared = Stream(t, {"current": current, "voltage": f["voltage"]}), True
    t, f = r.series(Role.odom, ["twist.twist.linear.x", "twist.twist.angular.z"])
    odom = Stream(t, {"v": f["twist.twist.linear.x"], "omega": f["twist.twist.angular.z"]})
    joints = imu = cmd = None
    if Role.joint_states in r.data:
        t, f = r.series(Role.joint_states, ["velocity"])
        vel = f["velocity"]
        if vel.ndim == 2 and vel.shape[1] >= 2:
            li, ri = _wheel_order(r.data[Role.joint_states][0])
            joints = Stream(t, {"wheels": vel[:, [li, ri]]})
        else:
            warnings.append(f"{roles[Role.joint_states]}: velocity has fewer than two joints; wheel speeds from v, omega")
    if Role.imu in r.data:
        t, f = r.series(Role.imu, ["linear_acceleration.x"])
        imu = Stream(t, {"ax": f["linear_acceleration.x"]})
    if Role.cmd_vel in r.data:
        pre = "twist." if r.data[Role.cmd_vel][0].msgtype.endswith("TwistStamped") else ""
        t, f = r.series(Role.cmd_vel, [pre + "linear.x", pre + "angular.z"])
        cmd = Stream(t, {"v": f[pre + "linear.x"], "omega": f[pre + "angular.z"]})
    return RunStreams(where, src, battery, power, odom, joints, imu, cmd, power_on_battery=shared)


def split_at_clock_jumps(run: RunStreams, warnings: list[str]) -> list[RunStreams]:
    """One run's data cut where the clock jumps back by more than :data:`BACKWARD_JUMP_S`: each
    piece is a recording of its own (a log that restarted its clock), resampled as its own run.
    Every role topic must jump the same number of times, else the pieces cannot be paired."""
    streams = run.streams()
    cuts = {k: np.flatnonzero(np.diff(st.t) < -BACKWARD_JUMP_S) + 1 for k, st in streams.items()}
    counts = {k: c.size for k, c in cuts.items()}
    if not any(counts.values()):
        return [run]
    required = {counts[k] for k in _REQUIRED_STREAMS}
    if len(required) > 1:
        detail = ", ".join(f"{_NAMES[k]} {n}" for k, n in counts.items())
        raise IngestError(f"{run.where}: the clock jumps back a different number of times per topic ({detail}): "
                          "the recordings in this log cannot be told apart — split it into one file per recording")
    (n_jumps,) = required
    for k in [k for k in streams if counts[k] != n_jumps]:      # an optional topic not in every recording
        warnings.append(f"{run.where}: {_NAMES[k]} jumps back {counts[k]} times, the battery and "
                        f"odometry {n_jumps}: left out of the split recordings")
        del streams[k]
    t = run.battery.t
    where = ", ".join(f"{t[c - 1]:.3f} -> {t[c]:.3f} s" for c in cuts["battery"])
    warnings.append(f"{run.where}: the clock jumps back ({where}): {n_jumps + 1} recordings, kept as separate runs")
    pieces = []
    for j in range(n_jumps + 1):
        parts = {}
        for k, st in streams.items():
            edges = np.r_[0, cuts[k], st.t.size]
            parts[k] = st.cut(slice(edges[j], edges[j + 1]))
        pieces.append(RunStreams(run.where, run.current_src, parts["battery"], parts["power"], parts["odom"],
                                 parts.get("joints"), parts.get("imu"), parts.get("cmd"), run.power_on_battery))
    return pieces
