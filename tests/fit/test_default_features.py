"""A fit's default inputs follow the table: its recipe's features, the onset terms of a skid-steer,
the SoC only along one pack's discharge, never the supply voltage."""

from __future__ import annotations

import numpy as np
import pandas as pd

from powerfit.core import columns as C
from powerfit.core.table import Table
from powerfit.fit.search import default_features

MOTION = [C.V, C.OMEGA, C.WHEEL_L, C.WHEEL_R, C.ACC, C.ALPHA]


def _frame(*extra: str) -> pd.DataFrame:
    rng = np.random.default_rng(0)
    cols = [*MOTION, C.MOVING, C.TURNING, C.SOC, C.VOLTAGE, C.CURRENT, C.POWER, *extra]
    return pd.DataFrame({c: rng.random(50) for c in cols})


def test_a_borealtc_table_takes_its_terrains_and_the_skid_steers_onset_terms() -> None:
    frame = _frame("terrain", "terrain_asphalt", "terrain_snow")
    meta = {"platform": "husky_a200", "recipe": {"name": "borealtc_husky", "features": {"terrain": "folder"}}}
    got = default_features(Table(frame, meta), C.POWER)
    assert got == [*MOTION, "terrain_asphalt", "terrain_snow", C.MOVING, C.TURNING]


def test_a_drones_table_takes_its_recipes_features_and_not_its_packs_soc() -> None:
    frame = _frame("payload_g", "airspeed_mps").drop(columns=[C.WHEEL_L, C.WHEEL_R])
    meta = {"platform": "turtlebot3_burger", "recipe": {"features": {"payload_g": "lookup", "airspeed_mps": "column"}}}
    got = default_features(Table(frame, meta), C.POWER)
    assert got == [C.V, C.OMEGA, C.ACC, C.ALPHA, "payload_g", "airspeed_mps"]


def test_a_ros_log_of_one_pack_keeps_the_thesiss_inputs() -> None:
    got = default_features(Table(_frame(), {"platform": "turtlebot3_burger"}), C.POWER)
    assert got == [*MOTION, C.SOC] and C.VOLTAGE not in got and C.MOVING not in got
