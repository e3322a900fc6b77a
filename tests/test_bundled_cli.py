"""`powerfit platform|world|recipe|params list|show|copy`: the bundled files, read and copied whole."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

from powerfit.cli.bundled import KINDS, bundled, text_of
from powerfit.core.robot import bundled_platforms, load_platform


def _run(*args: str, cwd: Path) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, "-m", "powerfit", *args], cwd=cwd, capture_output=True, text=True,
                          timeout=120, env={"COLUMNS": "100", "PATH": "/usr/bin:/bin"})


def test_every_kind_lists_what_ships() -> None:
    assert bundled("platform") == sorted(bundled_platforms())
    assert {"thesis", "fast"} <= set(bundled("params")) and "borealtc_husky" in bundled("recipe")
    assert {"open_room", "thesis_config1"} <= set(bundled("world"))


def test_list_show_and_copy_a_description_that_loads_back(tmp_path: Path) -> None:
    r = _run("platform", "list", cwd=tmp_path)
    assert r.returncode == 0 and all(name in r.stdout for name in bundled_platforms())
    assert max(len(line) for line in r.stdout.splitlines()) <= 100
    r = _run("platform", "show", "jackal", cwd=tmp_path)
    assert r.returncode == 0 and r.stdout == text_of("platform", "jackal") and "provenance:" in r.stdout
    r = _run("platform", "copy", "jackal", "mine.yaml", cwd=tmp_path)
    assert r.returncode == 0 and "--platform mine.yaml" in r.stdout
    assert load_platform(tmp_path / "mine.yaml") == load_platform("jackal")
    (tmp_path / "mine.yaml").write_text("kept")
    r = _run("platform", "copy", "jackal", "mine.yaml", cwd=tmp_path)
    assert r.returncode == 1 and "--force" in r.stderr and (tmp_path / "mine.yaml").read_text() == "kept"


@pytest.mark.parametrize("kind", list(KINDS))
def test_an_unknown_name_is_one_line_with_a_did_you_mean(kind: str, tmp_path: Path) -> None:
    from powerfit.core.errors import ConfigError

    name = bundled(kind)[0]
    with pytest.raises(ConfigError, match=f"did you mean {name!r}") as err:
        text_of(kind, name[:-1] + "x")
    assert "\n" not in str(err.value)


def test_the_commands_refuse_and_copy_into_a_folder(tmp_path: Path) -> None:
    r = _run("world", "show", "open_roam", cwd=tmp_path)
    assert r.returncode == 1 and r.stderr.count("\n") == 1 and "did you mean 'open_room'" in r.stderr, r.stderr
    r = _run("params", "copy", "fast", str(tmp_path), cwd=tmp_path)           # into a folder: NAME.yaml there
    assert r.returncode == 0 and (tmp_path / "fast.yaml").read_text() == text_of("params", "fast")
