"""Ingest teleoperation logs into one resampled, normalised training table.

``ingest(paths, settings) -> Table``: read ROS 1 bags, ROS 2 bags (sqlite3, MCAP), bare
``.db3``/``.mcap`` (ros1 or ros2 profile) and per-topic CSV exports; find the battery,
odometry, joint-state, IMU and command topics; resample onto one even grid (integral-
preserving, segments at gaps); derive power (discharge positive), SoC, accelerations, wheel
speeds and the onset terms ``moving`` and ``turning`` (see
:meth:`~powerfit.core.robot.Geometry.onset`); split train/validation; record min–max scaling
and provenance.
"""

from __future__ import annotations

from powerfit.core.table import Split, Table, read_table
from powerfit.ingest._formats import open_log
from powerfit.ingest.inspect import TopicReport, inspect_log
from powerfit.ingest.interfaces import LogFile, LogReader, Topic, TopicInfo
from powerfit.ingest.pipeline import IngestSettings, SocMethod, TimeBase, ingest, ingest_logs
from powerfit.ingest.roles import Role, assign_roles, parse_topic_overrides

__all__ = ["IngestSettings", "LogFile", "LogReader", "Role", "SocMethod", "Split", "Table", "TimeBase", "Topic", "TopicInfo",
           "TopicReport", "assign_roles", "ingest", "ingest_logs", "inspect_log", "open_log", "parse_topic_overrides",
           "read_table"]
