"""``powerfit nav --robot ros2 --serve``: drive to each goal RViz2's "2D Goal Pose" sends.

Nav2's convention: goals arrive on ``/goal_pose`` (``geometry_msgs/PoseStamped``) in the map
frame. The robot is connected once; each goal is one drive (reference path from where the
robot's pose estimate stands, the NMPC along it), written to ``OUTPUT/goal_NNN`` as ``nav -o``
writes a run, and listed in ``OUTPUT/goals.csv``. A goal that arrives while driving replaces
the one being driven (as a new RViz2 goal preempts Nav2's): the drive ends, the robot is
stopped, and the new goal starts from where it stands. A goal in another frame, inside an
obstacle or off the map is refused with one log line, its refusal kept as a run folder, and the
node keeps serving. Ctrl-C or SIGTERM ends serving: the drive under way is stopped and written.
"""

from __future__ import annotations

import dataclasses
import queue
import threading
from collections.abc import Callable
from pathlib import Path
from typing import Any

from powerfit.core.errors import ConfigError, NavRefused, PlanningError
from powerfit.core.outputs import atomic_path, atomic_write_text
from powerfit.core.signals import StopFlag

__all__ = ["GOAL_TOPIC", "serve_goals"]

GOAL_TOPIC = "/goal_pose"
HEADER = "goal,x,y,status,time_s,energy_j,folder\n"


def serve_goals(req: Any, output: Path, *, stop: StopFlag, force: bool, say: Callable[[str], None],
                report: Callable[[Any, Path], None], max_goals: int | None = None) -> int:
    """Serve goals until a signal (or ``max_goals`` goals); the number of goals received."""
    from geometry_msgs.msg import PoseStamped

    from powerfit.mission import _robot
    from powerfit.sim import resolve_world

    w = resolve_world(req.world)
    start = req.start if req.start is not None else (float(w.start[0]), float(w.start[1]), float(w.start[2]))
    with atomic_path(output, force=force) as tmp:       # claimed before the robot is: nothing else may write here
        tmp.mkdir()
        (tmp / "goals.csv").write_text(HEADER, encoding="utf-8")
    server = _Server(req, output, _robot(req, w, start), start, stop, say, report)
    server.robot.ros.node.create_subscription(PoseStamped, GOAL_TOPIC, server.receive, 10)
    say(f"serving: waiting for goals on {GOAL_TOPIC} (geometry_msgs/PoseStamped in the map frame); Ctrl-C ends")
    try:
        while not stop.raised and (max_goals is None or server.count < max_goals):
            try:
                msg = server.goals.get(timeout=0.1)
            except queue.Empty:
                continue
            while not server.goals.empty():     # goals sent while driving: the latest one counts
                msg = server.goals.get()
            server.drive(msg)
    except KeyboardInterrupt:                   # a signal while waiting or planning: serving ends
        if not stop.raised:
            raise
    finally:
        server.robot.stop()
        server.save()
    return server.count


class _Server:
    """One connected robot, the goals received and the table of what became of each."""

    def __init__(self, req: Any, output: Path, robot: Any, start: tuple[float, float, float], stop: StopFlag,
                 say: Callable[[str], None], report: Callable[[Any, Path], None]) -> None:
        self.req, self.output, self.robot, self.start, self.stop = req, output, robot, start, stop
        self.say, self.report = say, report
        self.goals: queue.Queue[Any] = queue.Queue()
        self.preempt = _Preempt(stop)
        self.rows = [HEADER.strip()]
        self.count = 0

    def receive(self, msg: Any) -> None:        # (rclpy's executor thread)
        self.goals.put(msg)
        self.preempt.set()

    def save(self) -> None:
        atomic_write_text(self.output / "goals.csv", "\n".join(self.rows) + "\n", force=True)

    def drive(self, msg: Any) -> None:
        from powerfit.mission import navigate
        from powerfit.runfolder import write_refusal, write_run

        self.preempt.clear()
        self.count = n = self.count + 1
        x, y = float(msg.pose.position.x), float(msg.pose.position.y)
        folder = self.output / f"goal_{n:03d}"
        frame = msg.header.frame_id.strip("/")
        if frame != "map":
            self._refused(n, x, y, "wrong_frame", f"its frame is {frame or 'empty'!r}, not 'map'; send goals in the "
                                                   "map frame (RViz2's fixed frame)")
            return
        try:
            out = navigate(dataclasses.replace(self.req, goal=(x, y), start=self.start), stop=self.preempt.flag,
                           robot=self.robot)
        except NavRefused as err:
            write_refusal(err, folder)
            self._refused(n, x, y, str(err.summary["status"]), str(err).splitlines()[0], folder.name)
            return
        except (ConfigError, PlanningError) as err:
            self._refused(n, x, y, "refused", str(err).splitlines()[0])
            return
        s = out.summary
        if self.preempt.preempted and not self.stop.raised:
            s["status"] = "preempted"
        with self.stop.deferred():
            write_run(out, folder)
        self.report(out, folder)
        self.rows.append(f"{n},{x:g},{y:g},{s['status']},{s['time_s']:.1f},{s.get('energy_j', 0.0):.0f},{folder.name}")
        self.save()
        log = out.result.log
        if len(log):                            # the next goal starts where the pose estimate stands
            last = log.iloc[-1]
            self.start = (float(last["x"]), float(last["y"]), float(last["theta"]))

    def _refused(self, n: int, x: float, y: float, status: str, why: str, folder: str = "") -> None:
        self.say(f"goal {n} ({x:g}, {y:g}) refused: {why}; still serving")
        self.rows.append(f"{n},{x:g},{y:g},{status},0,0,{folder}")
        self.save()


class _Preempt:
    """The stop flag a drive runs under: set by a signal (the caller's flag) or by a new goal."""

    def __init__(self, outer: StopFlag) -> None:
        self.flag, self.preempted = _Linked(outer), False
        self._lock = threading.Lock()

    def set(self) -> None:
        with self._lock:
            self.preempted = True
            self.flag.goal = True

    def clear(self) -> None:
        with self._lock:
            self.preempted = False
            self.flag.goal = False


class _Linked(StopFlag):
    """Raised when the outer flag is (a signal) or a new goal came; deferring defers the outer
    flag's signal (its handler is the one that reads it)."""

    def __init__(self, outer: StopFlag) -> None:
        super().__init__()
        self.outer, self.goal = outer, False

    @property
    def raised(self) -> bool:
        return self.outer.raised or self.goal

    def deferred(self) -> Any:
        return self.outer.deferred()
