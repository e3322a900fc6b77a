"""The output contract: checked before the work, complete or absent, --force only over powerfit's own."""

from __future__ import annotations

import errno
from pathlib import Path

import pytest

from powerfit.core.errors import ConfigError, OutputExistsError
from powerfit.core.outputs import MARKER, all_or_nothing, atomic_path, check_outputs
from tests.clirun import here as _cli


def test_folders_powerfit_wrote_are_marked_and_only_they_are_replaced(tmp_path: Path) -> None:
    out = tmp_path / "run"
    with atomic_path(out) as tmp:
        tmp.mkdir()
        (tmp / "a.txt").write_text("1")
    assert (out / MARKER).exists()
    with atomic_path(out, force=True) as tmp:                 # our own folder: replaced
        tmp.mkdir()
    assert not (out / "a.txt").exists()
    mine = tmp_path / "photos"
    (mine / "2026").mkdir(parents=True)
    with pytest.raises(ConfigError, match="did not write"):
        check_outputs([mine], force=True)
    assert (mine / "2026").is_dir()


def test_outputs_that_are_inputs_or_each_other_are_refused(tmp_path: Path) -> None:
    log = tmp_path / "s.bag"
    log.write_text("x")
    with pytest.raises(ConfigError, match="is an input"):
        check_outputs([tmp_path / "s.bag"], force=True, inputs=[log])
    with pytest.raises(ConfigError, match="two outputs"):
        check_outputs([tmp_path / "x.png", tmp_path / "x.png"], force=True)
    with pytest.raises(OutputExistsError, match="--force"):
        check_outputs([log], force=False)
    run = tmp_path / "demo"                        # a powerfit folder holding the input: never replaced
    run.mkdir()
    (run / MARKER).touch()
    (run / "teleop.bag").write_text("x")
    with pytest.raises(ConfigError, match="holds the input"):
        check_outputs([run], force=True, inputs=[run / "teleop.bag"])
    assert (run / "teleop.bag").exists()


def test_outputs_under_a_file_or_through_a_link_are_refused(tmp_path: Path) -> None:
    (tmp_path / "f").write_text("x")
    with pytest.raises(ConfigError, match="is a file, not a folder"):
        check_outputs([tmp_path / "f" / "out.json"], force=False)
    (tmp_path / "link").symlink_to(tmp_path / "f")
    with pytest.raises(ConfigError, match="symbolic link"):
        check_outputs([tmp_path / "link"], force=True)


def test_a_failed_command_leaves_nothing_new(tmp_path: Path) -> None:
    old, new = tmp_path / "old.txt", tmp_path / "table.parquet"
    old.write_text("kept")
    with pytest.raises(RuntimeError), all_or_nothing([old, new, None]):
        new.write_text("written first")
        raise RuntimeError("then the plot failed")
    assert not new.exists() and old.read_text() == "kept"


def test_commands_refuse_clobbering_before_any_work(tmp_path: Path) -> None:
    (tmp_path / "keep").mkdir()
    (tmp_path / "keep" / "thesis.pdf").write_text("precious")
    for args, needle in ((["nav", "-o", "keep", "--force"], "did not write"),
                         (["map", "build", "thesis_config1", "-o", "f/m.yaml"], "not a folder"),
                         (["plan", "thesis_config1", "--start", "0,0", "--goal", "1.8,1.8", "-o", "p.png"],
                          "two outputs")):
        (tmp_path / "f").write_text("a file")
        r = _cli(*args, cwd=tmp_path)
        assert r.returncode == 1 and needle in r.stderr and "Traceback" not in r.stderr, r.stderr
    assert (tmp_path / "keep" / "thesis.pdf").read_text() == "precious"
    (tmp_path / "m.yaml").write_text("image: m.pgm\n")
    r = _cli("map", "build", "thesis_config1", "-o", "m.yaml", cwd=tmp_path)
    assert r.returncode == 1 and not (tmp_path / "m.pgm").exists()          # neither half is written


def test_force_never_deletes_a_file_someone_else_put_in_a_powerfit_folder(tmp_path: Path) -> None:
    out = tmp_path / "run"
    with atomic_path(out) as tmp:
        tmp.mkdir()
        (tmp / "log.parquet").write_text("1")
        (tmp / "plots").mkdir()
        (tmp / "plots" / "a.png").write_text("2")
    assert sorted((out / MARKER).read_text().split()) == ["log.parquet", "plots/a.png"]
    check_outputs([out], force=True)                                   # only its own files: replaceable
    (out / "notes.txt").write_text("mine")
    with pytest.raises(ConfigError, match=r"holds notes.txt, which powerfit did not write"):
        check_outputs([out], force=True)
    assert (out / "notes.txt").read_text() == "mine"
    # an empty marker (a hand-made one, or a folder whose output held no file) guards every file in it
    (out / MARKER).write_text("")
    (out / "notes.txt").unlink()
    with pytest.raises(ConfigError, match=r"holds log.parquet \(and 1 more\), which powerfit did not write"):
        check_outputs([out], force=True)
    assert (out / "log.parquet").exists()


def test_a_failed_command_puts_back_what_force_replaced(tmp_path: Path) -> None:
    table, run = tmp_path / "t.parquet", tmp_path / "run"
    table.write_text("old table")
    with atomic_path(run) as tmp:
        tmp.mkdir()
        (tmp / "summary.json").write_text("old run")
    with pytest.raises(RuntimeError), all_or_nothing([table, run, tmp_path / "t.png"]):
        with atomic_path(table, force=True) as tmp:
            tmp.write_text("new table")
        with atomic_path(run, force=True) as tmp:
            tmp.mkdir()
            (tmp / "summary.json").write_text("new run")
        raise RuntimeError("the plot failed")
    assert table.read_text() == "old table" and (run / "summary.json").read_text() == "old run"
    assert not (tmp_path / "t.png").exists() and sorted(p.name for p in tmp_path.iterdir()) == ["run", "t.parquet"]


def test_a_device_or_a_pipe_is_never_replaced(tmp_path: Path) -> None:
    import os

    fifo = tmp_path / "pipe"
    os.mkfifo(fifo)
    for force in (False, True):
        with pytest.raises(ConfigError, match="not a regular file or folder"):
            check_outputs([fifo], force=force)
    assert fifo.is_fifo()
    with pytest.raises(ConfigError, match="not a regular file or folder"):
        check_outputs([Path("/dev/null")], force=True)


def test_a_full_disk_names_the_output_not_a_temporary(tmp_path: Path) -> None:
    with pytest.raises(OSError) as info, atomic_path(tmp_path / "m.json") as tmp:
        tmp.write_text("{")
        raise OSError(errno.ENOSPC, "No space left on device")      # as a write() to a full disk raises it
    assert info.value.filename == str(tmp_path / "m.json") and info.value.errno == errno.ENOSPC
    assert not list(tmp_path.iterdir())                                 # the temporary is gone too
