"""Every loader reads YAML through one budget: an alias bomb is refused at once, naming the file."""

from __future__ import annotations

from pathlib import Path

import pytest

from powerfit.core.errors import ConfigError
from powerfit.core.yamlio import load_yaml


def _bomb(levels: int = 9) -> str:
    lines = ['a0: &a0 ["lol", "lol", "lol", "lol", "lol", "lol", "lol", "lol", "lol"]']
    for k in range(1, levels):
        lines.append(f"a{k}: &a{k} [" + ", ".join([f"*a{k - 1}"] * 9) + "]")
    return "\n".join(lines) + "\n"


def test_small_aliases_load_and_a_bomb_is_refused() -> None:
    assert load_yaml("a: &x [1, 2]\nb: *x\n", "f.yaml") == {"a": [1, 2], "b": [1, 2]}
    assert load_yaml("", "f.yaml") is None
    with pytest.raises(ConfigError, match=r"f\.yaml: its aliases expand it to 4\.9e\+08 nodes \(at most 1e\+06\)"):
        load_yaml(_bomb(), "f.yaml")


@pytest.mark.timeout(30)                # (expanded, the bomb would run for minutes to "out of memory")
@pytest.mark.parametrize("kind", ["robot", "recipe", "params", "world", "map"])
def test_every_loader_refuses_a_bomb_naming_the_file(tmp_path: Path, kind: str) -> None:
    from powerfit.core.maps import load_map
    from powerfit.core.robot import load_platform
    from powerfit.ingest.recipe import load_recipe
    from powerfit.nav.params import load_params
    from powerfit.sim.world import load_world

    path = tmp_path / f"{kind}.yaml"
    path.write_text(_bomb())
    load = {"robot": load_platform, "recipe": load_recipe, "params": load_params, "world": load_world,
            "map": load_map}[kind]
    with pytest.raises(ConfigError, match=f"{kind}.yaml: its aliases expand it"):
        load(str(path) if kind == "recipe" else path)


def test_numbers_read_as_yaml_1_2_reads_them() -> None:
    """PyYAML (YAML 1.1) reads 1e9 and 1.0e-9 as text: a parameter of 1.0e-9 s was refused as "must be
    a number", and a recipe's nominal 1.0e308 V as "must be a positive number", hiding the real range."""
    got = load_yaml("a: 1.0e9\nb: 1e-9\nc: 12\nd: 1_000\ne: .inf\nf: v1e9\ng: '1e9'\nh: 0.5\n", "f.yaml")
    assert got == {"a": 1e9, "b": 1e-9, "c": 12, "d": 1000, "e": float("inf"), "f": "v1e9", "g": "1e9", "h": 0.5}
    assert isinstance(got["c"], int)
