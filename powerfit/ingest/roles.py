"""Which topic plays which role, found by message type (or CSV fields), overridable.

Roles: ``battery`` (voltage, current, percentage), ``odom`` (v, ω), ``joint_states``
(wheel speeds), ``imu`` (acceleration), ``cmd_vel`` (commands), and ``current`` — a
separate current topic (A, or raw ACS712 counts) for robots whose battery message lacks it.

A robot whose battery is no ``sensor_msgs/BatteryState`` (a stock Jackal's ``jackal_msgs/Status``
on ``/status``) names the fields instead: ``battery_voltage=/status.measured_battery`` and
``current=/status.total_current``, a field of any message type, decoded from the log's own
message definitions (a topic name holds no dot, so the first dot starts the field's path).
"""

from __future__ import annotations

import difflib
import re
from collections.abc import Mapping
from enum import StrEnum

from powerfit.core.errors import ConfigError, RoleError
from powerfit.ingest.interfaces import TopicInfo

__all__ = ["FIELD_ROLES", "REQUIRED", "ROLE_TYPES", "Role", "assign_roles", "check_current_topic",
           "parse_topic_overrides", "required_roles", "split_field"]


class Role(StrEnum):
    battery = "battery"
    odom = "odom"
    joint_states = "joint_states"
    imu = "imu"
    cmd_vel = "cmd_vel"
    current = "current"
    battery_voltage = "battery_voltage"


REQUIRED = (Role.battery, Role.odom)


def required_roles(roles: Mapping[Role, object]) -> tuple[Role, ...]:
    """The roles a run must have: the battery (or the field that holds the pack voltage) and odometry."""
    return tuple(Role.battery_voltage if r is Role.battery and Role.battery_voltage in roles else r for r in REQUIRED)

ROLE_TYPES: dict[Role, tuple[str, ...]] = {
    Role.battery: ("sensor_msgs/msg/BatteryState",),
    Role.odom: ("nav_msgs/msg/Odometry",),
    Role.joint_states: ("sensor_msgs/msg/JointState",),
    Role.imu: ("sensor_msgs/msg/Imu",),
    Role.cmd_vel: ("geometry_msgs/msg/Twist", "geometry_msgs/msg/TwistStamped"),
    Role.current: (),
    Role.battery_voltage: (),
}
#: the roles that take a field of any message (TOPIC.FIELD), and the field they read without one
#: (None: one must be named)
FIELD_ROLES: dict[Role, str | None] = {Role.current: "data", Role.battery_voltage: None}
_FIELD_PATH = re.compile(r"[A-Za-z_]\w*(\.[A-Za-z_]\w*)*")


def split_field(value: str) -> tuple[str, str | None]:
    """``/status.measured_battery`` -> (``/status``, ``measured_battery``); a topic alone -> (topic, None)."""
    topic, dot, path = value.partition(".")
    return topic, (path if dot else None)

_KNOWN_TYPES = frozenset(t for types in ROLE_TYPES.values() for t in types)
#: ROS's own message packages: a type from one of them that a role does not list lacks the role's
#: fields (a LaserScan has no twist); a robot's custom types (``my_robot_msgs/...``) pass
_STANDARD_PACKAGES = ("sensor_msgs/", "nav_msgs/", "geometry_msgs/", "std_msgs/", "tf2_msgs/", "diagnostic_msgs/",
                      "visualization_msgs/", "rosgraph_msgs/", "trajectory_msgs/", "stereo_msgs/")

_PREFERRED = {Role.battery: ("battery_state", "battery"), Role.odom: ("odom",),
              Role.joint_states: ("joint_states",), Role.imu: ("imu",), Role.cmd_vel: ("cmd_vel",)}


def _foreign(msgtype: str, wanted: tuple[str, ...]) -> bool:
    """A standard ROS type that is not one the role reads."""
    return msgtype not in wanted and (msgtype in _KNOWN_TYPES or msgtype.startswith(_STANDARD_PACKAGES))


def parse_topic_overrides(items: list[str]) -> dict[Role, str]:
    """Parse ``--topic ROLE=NAME`` items."""
    out: dict[Role, str] = {}
    names = [r.value for r in Role]
    for item in items:
        role, sep, topic = item.partition("=")
        if not sep or not topic:
            raise ConfigError(f"--topic {item!r}: expected ROLE=NAME, e.g. --topic odom=/wheel_odom")
        if role not in names:
            hint = difflib.get_close_matches(role, names, n=1)
            more = f"; did you mean '{hint[0]}'?" if hint else f"; roles: {', '.join(names)}"
            raise ConfigError(f"--topic {item!r}: unknown role '{role}'{more}")
        name, path = split_field(topic)
        r = Role(role)
        if path is not None and r not in FIELD_ROLES:
            raise ConfigError(f"--topic {item!r}: the {role} role reads its message type's own fields; only "
                              f"{' and '.join(x.value for x in FIELD_ROLES)} take TOPIC.FIELD")
        if path is not None and not _FIELD_PATH.fullmatch(path):
            raise ConfigError(f"--topic {item!r}: {path!r} is no field path (names joined by dots, e.g. "
                              "/status.measured_battery)")
        if r in FIELD_ROLES and FIELD_ROLES[r] is None and path is None:
            raise ConfigError(f"--topic {item!r}: name the field that holds the pack voltage, e.g. "
                              f"--topic {role}={name}.measured_battery")
        out[r] = topic
    return out


def _describe(topics: Mapping[str, TopicInfo]) -> str:
    return ", ".join(f"{t.name} ({t.msgtype})" for t in sorted(topics.values(), key=lambda t: t.name)) or "none"


def assign_roles(topics: Mapping[str, TopicInfo], overrides: Mapping[Role, str] | None = None,
                 *, source: str = "logs", tables: bool = False) -> dict[Role, str]:
    """Map each role to a topic; raise :class:`RoleError` naming what is present when a
    required role has no topic (``tables``: the logs are a robot's own tables, not topic exports)."""
    given = dict(overrides or {})
    roles: dict[Role, str] = {}
    for role, topic in ((r, split_field(v)[0]) for r, v in given.items()):
        if topic not in topics:
            alt = [n.lstrip("/") for n in topics]
            hint = difflib.get_close_matches(topic.lstrip("/"), alt, n=1)
            more = f"; did you mean '/{hint[0]}'?" if hint else ""
            raise RoleError(f"{source}: --topic {role.value}={topic}: no such topic{more} "
                            f"(topics: {_describe(topics)})")
        got = topics[topic].msgtype
        want = ROLE_TYPES[role]
        if role is Role.current and split_field(given[role])[1] is None:
            check_current_topic(topics, topic, source=source, option=f"--topic current={topic}")
        elif role in FIELD_ROLES:        # a field of any message type
            pass
        elif want and _foreign(got, want):          # a topic of another kind (custom types pass)
            raise RoleError(f"{source}: --topic {role.value}={topic}: {topic} carries {got}, the {role.value} role "
                            f"needs {' or '.join(want)}")
        roles[role] = topic
    for role, types in ROLE_TYPES.items():
        if role in roles or not types:
            continue
        cands = [t.name for t in topics.values() if t.msgtype in types and t.count > 0]
        if not cands:
            continue
        pref = [c for c in cands if c.strip("/").split("/")[-1] in _PREFERRED.get(role, ())]
        roles[role] = sorted(pref or cands, key=lambda n: (-topics[n].count if role is Role.odom else 0, n))[0]
    missing = [r for r in required_roles(roles) if r not in roles]
    if missing and topics and (tables or all(t.msgtype.endswith("/unknown") for t in topics.values())):
        # a plain table (columns, not ROS messages): a recipe says what its columns are
        raise RoleError(f"{source}: a table of columns, not ROS messages; run `powerfit inspect {source} "
                        "--recipe-out RECIPE.yaml` for a guessed recipe, check it, then `powerfit ingest "
                        f"{source} --recipe RECIPE.yaml`")
    if missing:
        need = " and ".join(f"{r.value} ({' or '.join(ROLE_TYPES[r])})" for r in missing)
        raise RoleError(f"{source}: no topic for {need}; topics present: {_describe(topics)}; "
                        f"name one with --topic {missing[0].value}=TOPIC")
    return roles


def check_current_topic(topics: Mapping[str, TopicInfo], name: str, *, source: str = "logs",
                        option: str | None = None) -> None:
    """``--current-topic`` names a topic of plain numbers (std_msgs, a ``data`` field)."""
    got = topics[name].msgtype
    if _foreign(got, ()) and not got.startswith("std_msgs/"):
        raise RoleError(f"{source}: {option or '--current-topic ' + name} carries {got}; it needs a std_msgs number "
                        "(Float32, Float64, Int16, UInt16 ...) with the current or the ADC counts in 'data'")
