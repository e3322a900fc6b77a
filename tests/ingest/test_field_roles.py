"""A battery that is no BatteryState: roles read a field of any message type, decoded from the
bag's own definitions (a stock Jackal publishes ``jackal_msgs/Status`` on ``/status``)."""

from __future__ import annotations

from pathlib import Path

import pytest
from rosbags.highlevel import AnyReader
from rosbags.rosbag1 import Writer
from rosbags.typesys import Stores, get_types_from_msg, get_typestore

from powerfit.core.errors import ConfigError, IngestError, RoleError
from powerfit.core.robot import load_platform
from powerfit.ingest.pipeline import ingest_logs
from powerfit.ingest.roles import parse_topic_overrides
from powerfit.sim import simulate_teleop, write_log

#: jackal_msgs/Status as Clearpath defines it (the fields a battery role reads, and their neighbours)
STATUS = """std_msgs/Header header
string hardware_id
float64 mcu_uptime
float32 pcb_temperature
float32 mcu_temperature
float32 measured_battery
float32 measured_12v
float32 measured_5v
float32 drive_current
float32 body_current
float32 computer_current
float32 total_current
bool charging
"""


@pytest.fixture(scope="module")
def jackal_bags(tmp_path_factory) -> tuple[Path, Path, float]:
    """A simulated Jackal session as its stock topics: the battery on /status, not /battery_state."""
    root = tmp_path_factory.mktemp("jackal")
    run = simulate_teleop(robot=load_platform("jackal"), minutes=1.0, seed=3, epoch_s=1.7e9)
    plain = root / "plain.bag"
    write_log(run, plain, "bag")
    store = get_typestore(Stores.ROS1_NOETIC)
    store.register(get_types_from_msg(STATUS, "jackal_msgs/msg/Status"))
    Status = store.types["jackal_msgs/msg/Status"]
    Header = store.types["std_msgs/msg/Header"]
    Time = store.types["builtin_interfaces/msg/Time"]
    stock = root / "stock.bag"
    with AnyReader([plain], default_typestore=store) as reader, Writer(stock) as writer:
        conns = {}
        for c in reader.connections:
            if c.topic not in ("/battery_state", "/battery_current_raw"):
                conns[c.topic] = writer.add_connection(c.topic, c.msgtype, msgdef=c.msgdef.data, md5sum=c.digest)
        status = writer.add_connection("/status", "jackal_msgs/msg/Status", typestore=store)
        for c, t, raw in reader.messages():
            if c.topic == "/battery_state":
                m = reader.deserialize(raw, c.msgtype)
                msg = Status(Header(0, Time(m.header.stamp.sec, m.header.stamp.nanosec), "base_link"), "jackal",
                             12.5, 41.0, 38.0, m.voltage, 12.1, 5.02, 0.5, 0.3, 1.1, -m.current, False)
                writer.write(status, t, store.serialize_ros1(msg, "jackal_msgs/msg/Status"))
            elif c.topic in conns:
                writer.write(conns[c.topic], t, raw)
    return plain, stock, run.sim.energy_j


def test_the_pack_voltage_and_current_from_fields_of_a_custom_message(jackal_bags) -> None:
    plain, stock, truth = jackal_bags
    topics = parse_topic_overrides(["battery_voltage=/status.measured_battery", "current=/status.total_current"])
    table = ingest_logs(stock, platform="jackal", topics=topics)
    frame = table.frame
    energy = float(frame["power_w"].sum() / table.meta["rate_hz"])
    assert energy == pytest.approx(truth, rel=0.01)
    same = ingest_logs(plain, platform="jackal").frame                   # the BatteryState log: the same power
    assert frame["power_w"].mean() == pytest.approx(same["power_w"].mean(), rel=0.005)
    assert table.meta["topics"]["battery_voltage"] == "/status.measured_battery"
    assert table.meta["topics"]["current"] == "/status.total_current"


def test_a_field_the_message_lacks_is_one_line(jackal_bags) -> None:
    _, stock, _ = jackal_bags
    topics = parse_topic_overrides(["battery_voltage=/status.measured_batery", "current=/status.total_current"])
    with pytest.raises(IngestError, match=r"topic /status \(jackal_msgs/msg/Status\) has no field 'measured_batery'; did you mean 'measured_battery'\?"):
        ingest_logs(stock, platform="jackal", topics=topics)


def test_a_stock_jackal_without_field_roles_says_how_to_name_them(jackal_bags) -> None:
    _, stock, _ = jackal_bags
    with pytest.raises(RoleError, match=r"no topic for battery .*--topic battery"):
        ingest_logs(stock, platform="jackal")
    topics = parse_topic_overrides(["battery_voltage=/status.measured_battery"])
    with pytest.raises(RoleError, match=r"name the current's field too, e.g. --topic current=/status.total_current"):
        ingest_logs(stock, platform="jackal", topics=topics)


@pytest.mark.parametrize(("item", "said"), [
    ("battery_voltage=/status", "name the field that holds the pack voltage"),
    ("odom=/odom.twist", "only current and battery_voltage take TOPIC.FIELD"),
    ("current=/status.9x", "is no field path")])
def test_field_roles_refuse_what_cannot_be_read(item: str, said: str) -> None:
    with pytest.raises(ConfigError, match=said):
        parse_topic_overrides([item])


def test_the_current_named_twice_is_refused(jackal_bags) -> None:
    _, stock, _ = jackal_bags
    with pytest.raises(ConfigError, match="both name the current"):
        ingest_logs(stock, platform="jackal", topics=parse_topic_overrides(["current=/status.total_current"]),
                    current_topic="/status")
