"""Terrain layers: a vector world's polygons and a map's class image become one grid of classes,
checked against the robot's terrains; per-terrain physics replace the description's own."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import yaml
from PIL import Image

from powerfit.core.errors import ConfigError
from powerfit.core.maps import load_map, save_map
from powerfit.core.robot import load_platform, robot_from_dict
from powerfit.core.terrain import terrain_from_spec

HUSKY = load_platform("husky_a200")
BOUNDS = (0.0, 0.0, 10.0, 6.0)


def _spec(*regions: dict) -> dict:
    return {"default": "asphalt", "regions": list(regions)}


def test_regions_are_rasterised_later_over_earlier_and_the_default_lies_outside() -> None:
    layer = terrain_from_spec(_spec({"class": "snow", "polygon": [[2, 1], [6, 1], [6, 5], [2, 5]]},
                                    {"class": "ice", "polygon": [[4, 2], [5, 2], [5, 3], [4, 3], [4, 2]]}),  # closed ring
                              "w.yaml", BOUNDS)
    assert layer.classes == ("asphalt", "snow", "ice")
    pts = np.array([[1.0, 1.0], [3.0, 4.0], [4.5, 2.5], [5.9, 4.9], [50.0, 50.0], [-3.0, 2.0]])
    assert layer.names_at(pts) == ["asphalt", "snow", "ice", "snow", "asphalt", "asphalt"]
    # area: 16 m² of snow less the 1 m² pond, at 0.05 m cells
    assert np.count_nonzero(layer.cells == 1) * 0.05**2 == pytest.approx(15.0, rel=0.02)
    layer.check(HUSKY)


@pytest.mark.parametrize(("polygon", "says"), [
    ([[0, 0], [1, 1]], "does not close around an area"),
    ([[0, 0], [1, 1], [2, 2]], "does not close around an area"),          # collinear: no area
    ([[0, 0], [2, 2], [2, 0], [0, 2]], "crosses itself"),
    ([[0, 0], [1, "a"], [2, 2]], "a list of [x, y] points"),
])
def test_a_polygon_that_does_not_enclose_a_region_is_refused(polygon: list, says: str) -> None:
    with pytest.raises(ConfigError, match=r"w\.yaml: terrain\.regions\[0\]\.polygon") as err:
        terrain_from_spec(_spec({"class": "snow", "polygon": polygon}), "w.yaml", BOUNDS)
    assert says in str(err.value)


def test_unknown_class_names_the_platform_and_a_near_name() -> None:
    layer = terrain_from_spec(_spec({"class": "snwo", "polygon": [[0, 0], [1, 0], [1, 1]]}), "w.yaml", BOUNDS)
    with pytest.raises(ConfigError, match=r"w\.yaml: terrain class 'snwo' has no physics in the husky_a200's "
                                          r"description .*did you mean 'snow'"):
        layer.check(HUSKY)
    with pytest.raises(ConfigError, match="turtlebot3_burger's description has no terrain: section"):
        layer.check(load_platform("turtlebot3_burger"))


def test_bad_sections_are_refused_in_one_line() -> None:
    with pytest.raises(ConfigError, match="a mapping with default"):
        terrain_from_spec(["snow"], "w.yaml", BOUNDS)
    with pytest.raises(ConfigError, match="unknown keys"):
        terrain_from_spec({"default": "snow", "colour": 1}, "w.yaml", BOUNDS)
    with pytest.raises(ConfigError, match=r"regions\[0\] .*a mapping of class and polygon"):
        terrain_from_spec(_spec({"class": "snow"}), "w.yaml", BOUNDS)


def _map(tmp_path: Path, terrain: dict | None, image: np.ndarray | None, *, mode: str = "L") -> Path:
    from powerfit.core.maps import OccupancyMap

    path = tmp_path / "site.yaml"
    save_map(OccupancyMap(np.zeros((20, 30)), 0.1, (-1.0, -1.0)), path)
    if image is not None:
        Image.fromarray(image.astype(np.uint8), mode=mode).save(tmp_path / "ground.png")
    if terrain is not None:
        meta = yaml.safe_load(path.read_text())
        meta["terrain"] = terrain
        path.write_text(yaml.safe_dump(meta))
    return path


def test_a_map_takes_a_class_image_on_its_own_grid(tmp_path: Path) -> None:
    img = np.zeros((20, 30), np.uint8)
    img[:10, 15:] = 1                        # the image's top rows are the map's top: y from 0 to 1 m
    m = load_map(_map(tmp_path, {"image": "ground.png", "classes": {0: "asphalt", 1: "snow"}}, img))
    assert m.terrain is not None and m.terrain.classes == ("asphalt", "snow")
    assert m.terrain.names_at(np.array([[1.0, 0.5], [1.0, -0.5], [-0.5, 0.5], [9.0, 9.0]])) == \
        ["snow", "asphalt", "asphalt", "asphalt"]


def test_a_class_image_with_its_own_resolution_and_origin(tmp_path: Path) -> None:
    img = np.ones((4, 4), np.uint8)
    m = load_map(_map(tmp_path, {"image": "ground.png", "classes": {0: "asphalt", 1: "ice"}, "resolution": 0.5,
                                 "origin": [0.0, 0.0], "default": "asphalt"}, img))
    assert m.terrain is not None
    assert m.terrain.names_at(np.array([[1.0, 1.0], [2.5, 1.0]])) == ["ice", "asphalt"]


@pytest.mark.parametrize(("terrain", "image", "says"), [
    ({"image": "ground.png", "classes": {0: "asphalt"}}, np.zeros((10, 30)), "is 30x10 pixels, the map 30x20"),
    ({"image": "ground.png", "classes": {0: "asphalt"}}, np.full((20, 30), 3), "has pixel value 3, which "
                                                                                 "terrain.classes does not name"),
    ({"image": "nothing.png", "classes": {0: "asphalt"}}, None, "terrain image .*nothing.png not found"),
    ({"image": "site.yaml", "classes": {0: "asphalt"}}, None, "is not an image Pillow reads"),
    ({"image": "ground.png", "classes": {"zero": "asphalt"}}, np.zeros((20, 30)), "a mapping of pixel values"),
    ({"image": "ground.png"}, None, "a mapping with image"),
])
def test_a_bad_class_image_is_refused_naming_the_map(tmp_path: Path, terrain: dict, image: np.ndarray | None,
                                                     says: str) -> None:
    with pytest.raises(ConfigError, match=r"site\.yaml: ") as err:
        load_map(_map(tmp_path, terrain, image))
    assert len(str(err.value).splitlines()) == 1
    assert __import__("re").search(says, str(err.value)), str(err.value)


def test_per_terrain_physics_replace_the_descriptions_own() -> None:
    snow = HUSKY.on_terrain("snow")
    assert snow.motor.no_load_current_a == HUSKY.terrain["snow"].no_load_current_a
    assert snow.drivetrain.scrub_torque_nm == HUSKY.terrain["snow"].scrub_torque_nm
    assert snow.motor.torque_constant_nm_per_a == HUSKY.motor.torque_constant_nm_per_a
    assert HUSKY.on_terrain(None) is HUSKY
    with pytest.raises(ConfigError, match="terrain 'sand': the husky_a200's description knows asphalt, flooring"):
        HUSKY.on_terrain("sand")
    assert load_platform(None).terrain == {}
    again = robot_from_dict(yaml.safe_load(HUSKY.dump()))
    assert again == HUSKY and again.digest() == HUSKY.digest()


def test_a_description_without_terrain_keeps_its_digest() -> None:
    """Descriptions without a terrain section read and hash as before the section existed: the
    bundled TurtleBot3 model still records its robot's digest."""
    import json
    from importlib import resources

    doc = json.loads(resources.files("powerfit").joinpath("data", "models", "burger_power.json").read_text())
    assert doc["platform"]["sha256"] == load_platform("turtlebot3_burger").digest()
    assert "terrain" not in load_platform("turtlebot3_burger").plain()


@pytest.mark.parametrize(("section", "says"), [
    ({"Snow": {}}, "terrain name 'Snow': lower-case letters"),
    ({"snow": {"rolling_resistance": -1}}, r"terrain\.snow\.rolling_resistance = -1: must be 0 to 1"),
    ({"snow": {"grip": 1}}, "unknown key 'grip' in section 'terrain.snow'"),
    (["snow"], "section 'terrain' must map terrain names"),
])
def test_a_bad_terrain_section_is_refused(section: object, says: str) -> None:
    with pytest.raises(ConfigError, match=says):
        robot_from_dict({"name": "r", "terrain": section}, "r.yaml")
