"""A live battery that is no BatteryState: nav over ROS reads TOPIC.FIELD of any message type,
decoded over ROS 1 from the definition its publisher sends (no Python package of the type)."""

from __future__ import annotations

import time
from pathlib import Path

import pytest
from rosbags.typesys import Stores, get_types_from_msg, get_typestore

from powerfit.core.errors import ConfigError
from powerfit.core.robot import load_platform
from powerfit.ros.robot import RosRobotCore, RosTopics, ros1_typestore
from tests.ingest.test_field_roles import STATUS
from tests.ros.ros1 import SKIP, powerfit, spawn

FIELDS = ("/status.measured_battery", "/status.total_current")


def _status_wire(voltage: float, current: float, sec: int) -> tuple[bytes, str]:
    """A jackal_msgs/Status as a ROS 1 publisher puts it on the wire: its bytes and full definition."""
    store = get_typestore(Stores.ROS1_NOETIC)
    store.register(get_types_from_msg(STATUS, "jackal_msgs/msg/Status"))
    T = store.types
    msg = T["jackal_msgs/msg/Status"](T["std_msgs/msg/Header"](0, T["builtin_interfaces/msg/Time"](sec, 0), ""),
                                      "jackal", 1.0, 40.0, 38.0, voltage, 12.0, 5.0, 0.5, 0.3, 1.1, current, False)
    definition, _ = store.generate_msgdef("jackal_msgs/msg/Status")
    return bytes(store.serialize_ros1(msg, "jackal_msgs/msg/Status")), definition


def test_the_battery_from_fields_of_a_decoded_message_integrates_its_energy() -> None:
    core = RosRobotCore(load_platform("jackal"), RosTopics(battery_fields=FIELDS), 1.0, 0.5, (0.0, 0.0, 0.0))
    assert core.topics.battery == "/status"
    keep = core._keep("battery")
    core._stamp_s = lambda msg: float(msg.header.stamp.sec)           # (the ROS 1 robot's, without a node)
    for sec in range(5):
        raw, definition = _status_wire(28.0, 2.5, sec)
        keep(ros1_typestore("jackal_msgs/Status", definition).deserialize_ros1(raw, "jackal_msgs/msg/Status"))
    assert core.energy_j == pytest.approx(28.0 * 2.5 * 4)
    assert core._battery(core._latest["battery"]) == (28.0, 2.5)
    bad = RosRobotCore(load_platform("jackal"), RosTopics(battery_fields=("/status.measured_batery", FIELDS[1])),
                       1.0, 0.5, (0.0, 0.0, 0.0))
    bad._stamp_s = core._stamp_s
    bad._keep("battery")(ros1_typestore("jackal_msgs/Status", definition).deserialize_ros1(raw, "jackal_msgs/msg/Status"))
    assert "battery" not in bad._wall and "no 'measured_batery'" in (bad.battery_error or "")
    assert "measured_battery" in (bad.battery_error or "")


def test_fields_of_two_topics_are_refused() -> None:
    with pytest.raises(ConfigError, match=r"fields \(TOPIC.FIELD\) of one topic"):
        RosTopics(battery_fields=("/status.measured_battery", "/power.current"))


@SKIP
def test_nav_over_ros1_decodes_a_battery_of_any_type_live(ros, tmp_path: Path) -> None:
    """A Vector3Stamped on /status, from rostopic: its fields reach nav through AnyMsg and rosbags."""
    spawn(["rostopic", "pub", "-r", "20", "/status", "geometry_msgs/Vector3Stamped",
           "{header: {stamp: now}, vector: {x: 24.5, y: 3.0, z: 0.0}}"], env=ros)
    time.sleep(1.0)
    wrong = powerfit("nav", "--robot", "ros1", "--wait", "3", "-o", "a", "--battery-voltage", "/status.vector.q",
                     "--battery-current", "/status.vector.y", env=ros, cwd=tmp_path)
    _, err = wrong.communicate(timeout=60)
    assert wrong.returncode == 1 and len(err.strip().splitlines()) == 1, err
    # the message was decoded from its publisher's definition: its fields are named
    assert "/status: battery field 'vector.q': the message has no 'q'" in err and "x, y, z" in err
