"""The typed power function: one value built once from a model file, knowing its robot."""

from __future__ import annotations

import numpy as np
import pytest

from powerfit.core.errors import ExportError
from powerfit.core.outputs import sha256_of
from powerfit.export import export_model, load_power
from powerfit.model.modelfile import bundled_model
from powerfit.model.power import energy_band
from powerfit.nav.powerterm import evaluate_power
from powerfit.sim import default_platform


@pytest.mark.parametrize("platform", ["turtlebot3_burger", "husky_a200"])
def test_a_bundled_model_knows_its_robot_and_its_band(platform: str) -> None:
    path = bundled_model(platform)
    pf = load_power(path)
    assert pf.platform == platform and pf.sha256 == sha256_of(path) and pf.source == path
    assert pf.inputs == tuple(pf.function.name_in()) == tuple(pf.controller.name_in())
    assert set(pf.envelope) <= set(pf.inputs) and all(lo <= hi for lo, hi in pf.envelope.values())
    import json

    assert pf.band == energy_band(json.loads(path.read_text()))
    assert 0 < pf.band_frac < 1


def test_the_controller_copy_differs_from_the_exact_one_by_the_smoothing_alone() -> None:
    pf = load_power(bundled_model("turtlebot3_burger"))
    geo = default_platform().geometry
    v, w = np.meshgrid(np.linspace(0.0, 0.2, 9), np.linspace(-1.0, 1.0, 9))
    exact = evaluate_power(pf.function, geo, v.ravel(), w.ravel())
    smooth = evaluate_power(pf.controller, geo, v.ravel(), w.ravel())
    assert np.max(np.abs(exact - smooth)) < 0.1                # at most eps per |.| term


def test_a_function_file_is_a_power_function_of_no_known_robot(tmp_path) -> None:
    out = tmp_path / "p.casadi"
    export_model(bundled_model("turtlebot3_burger"), "function", out)
    pf = load_power(out)
    assert pf.platform is None and pf.envelope == {} and pf.band_frac == 0.1 and pf.function is pf.controller
    with pytest.raises(ExportError, match="is code and is never loaded"):
        load_power(tmp_path / "power.py")


def test_a_drive_takes_its_robots_own_bundled_model_or_refuses() -> None:
    from powerfit.core.errors import ConfigError
    from powerfit.core.robot import load_platform
    from powerfit.mission import NavRequest, model_of, navigate

    assert model_of(NavRequest(platform=load_platform("husky_a200"))) == bundled_model("husky_a200")
    assert model_of(NavRequest()) == bundled_model("turtlebot3_burger")
    jackal = NavRequest(platform=load_platform("jackal"))
    assert model_of(jackal) is None
    with pytest.raises(ConfigError, match=r"no bundled power model of 'jackal'.*--model MODEL.json"):
        navigate(jackal)


def test_a_model_knows_the_robot_it_was_fitted_for_and_another_robots_is_refused() -> None:
    """The table's robot (name and description digest) goes into the model file; loading it, the
    power function knows it; nav, plan, predict and the experiments refuse it for another robot
    in one line naming both, unless told to insist (then they say so)."""
    import pandas as pd

    from powerfit.core import columns as C
    from powerfit.core.errors import ConfigError
    from powerfit.core.robot import load_platform
    from powerfit.core.table import Table
    from powerfit.fit import FitSettings, fit_model
    from powerfit.model.modelfile import save_model
    from powerfit.routes import check_model

    jackal, burger = load_platform("jackal"), load_platform("turtlebot3_burger")
    rng = np.random.default_rng(0)
    v, w = rng.uniform(0, 1, 600), rng.uniform(-1, 1, 600)
    frame = pd.DataFrame({C.V: v, C.OMEGA: w, C.POWER: 30 + 20 * v**2 + 5 * w**2,
                          C.SPLIT: np.where(np.arange(600) % 10 < 7, "train", "val")})
    doc = fit_model(Table(frame, {"platform": "jackal", "platform_sha256": jackal.digest()}),
                    FitSettings(features=(C.V, C.OMEGA), time_limit_s=30, max_evaluations=50_000, baselines=False))
    assert doc["platform"] == {"name": "jackal", "sha256": jackal.digest()}
    import tempfile
    from pathlib import Path

    with tempfile.TemporaryDirectory() as d:
        path = Path(d) / "jackal.json"
        save_model(doc, path)
        pf = load_power(path)
    assert pf.platform == "jackal" and pf.platform_sha256 == jackal.digest()
    assert check_model(pf, jackal) is None
    with pytest.raises(ConfigError) as err:
        check_model(pf, burger)
    msg = str(err.value)
    assert "fitted for the jackal, not the turtlebot3_burger" in msg and "--allow-other-model" in msg and "\n" not in msg
    assert "another robot" in (check_model(pf, burger, allow_other=True) or "")
    from dataclasses import replace

    heavier = replace(jackal, battery=replace(jackal.battery, capacity_ah=2 * jackal.battery.capacity_ah))
    assert "values differ" in (check_model(pf, heavier) or "")        # the same name, another description


def test_a_description_round_trips_and_its_digest_tells_robots_apart(tmp_path) -> None:
    from powerfit.core.robot import load_platform

    for name in ("turtlebot3_burger", "husky_a200", "jackal"):
        r = load_platform(name)
        (tmp_path / f"{name}.yaml").write_text(r.dump())
        assert load_platform(tmp_path / f"{name}.yaml") == r
        assert load_platform(tmp_path / f"{name}.yaml").digest() == r.digest()
    assert load_platform("jackal").digest() != load_platform("husky_a200").digest()
