"""`powerfit experiment thesis` on a LocalCluster and on an existing scheduler: same rows, report, tables."""

from __future__ import annotations

from pathlib import Path

import pandas as pd
import pytest

from powerfit.experiment.runner import ExperimentSettings, plan_specs
from tests.clirun import here as cli
from tests.clirun import process

COLUMNS = {"scenario", "profile", "mode", "avoid", "seed", "success", "collisions", "time_s", "energy_j", "compute_s",
           "lower_bound_j", "reference_bound_j"}


def test_specs_cover_every_combination() -> None:
    specs = plan_specs(ExperimentSettings(runs=2))
    assert len(specs) == 5 * 2 * 3 * 2 + 2 * 2 * 2
    assert {(s.profile, s.mode) for s in specs if s.avoid == "potential"} == \
        {(p, m) for p in ("thesis", "fast") for m in ("no_power", "power", "energy")}
    assert {s.scenario for s in specs if s.avoid == "replan"} == {1, 3}


@pytest.mark.slow
@pytest.mark.filterwarnings("ignore")          # dask's own shutdown warnings from the in-test LocalCluster
def test_experiment_local_cluster_and_scheduler_agree(tmp_path: Path) -> None:
    from dask.distributed import LocalCluster

    args = ["--runs", "1", "--configs", "1", "--profile", "fast"]
    # in processes of their own, as a user runs them: the runs are spread over the workers differently
    r = process("experiment", "thesis", "-o", "local", "--workers", "2", *args, cwd=tmp_path, timeout=600)
    assert r.returncode == 0, r.stderr
    with LocalCluster(n_workers=1, threads_per_worker=1, processes=True, dashboard_address=":0") as cluster:
        r2 = process("experiment", "thesis", "-o", "remote", "--scheduler", cluster.scheduler_address, *args,
                     cwd=tmp_path, timeout=600)
    assert r2.returncode == 0, r2.stderr
    a, b = (pd.read_csv(tmp_path / d / "results.csv") for d in ("local", "remote"))
    assert COLUMNS <= set(a.columns) and len(a) == 4               # 3 modes + replan
    keys = ["scenario", "profile", "mode", "avoid", "seed"]
    pd.testing.assert_frame_equal(a[keys], b[keys])
    pot = a["avoid"] == "potential"        # reference paths by an iteration budget: the same runs, to the bit
    pd.testing.assert_frame_equal(a.loc[pot, ["energy_j", "time_s"]], b.loc[pot, ["energy_j", "time_s"]])
    # replanning makes the robot wait for RRT*'s real (wall-clock) planning time: close, not to the bit
    assert (abs(a.loc[~pot, "energy_j"] - b.loc[~pot, "energy_j"]) / a.loc[~pot, "energy_j"] < 0.15).all()
    assert a["success"].all() and (a["collisions"] == 0).all()
    assert (a["energy_j"] > a["lower_bound_j"]).all()              # nobody beats the least energy of the path
    report = (tmp_path / "local" / "report.md").read_text()
    first = report.splitlines()[2]
    assert report.startswith("# powerfit experiment thesis") and ("**met**" in first or "**MISSED**" in first)
    assert "Differences from the thesis" in report and "Table 4.3" in report
    for name in ("table_4_2.md", "table_4_3.csv", "modes.md", "energy_vs_bound.png"):
        assert (tmp_path / "local" / name).exists(), name
    assert (tmp_path / "local" / "figures" / "config1_fast_power_potential" / "path.png").exists()


def test_experiment_refuses_bad_input(tmp_path: Path) -> None:
    for bad, word, code in ((["--configs", "7"], "7", 1), (["--profile", "turbo"], "turbo", 2),
                            (["--runs", "0"], "--runs", 1), (["--model", "missing.json"], "missing.json", 1),
                            (["--scheduler", "tcp://127.0.0.1:9"], "nothing answers", 1),     # a closed port
                            (["--scheduler", "127.0.0.1:x"], "not an address", 1),
                            (["--scheduler", "nohost.invalid:8786"], "cannot resolve", 1)):
        r = cli("experiment", "thesis", "-o", "rep", *bad, cwd=tmp_path)
        assert r.returncode == code and word in r.stderr and "Traceback" not in r.stderr, r.stderr
        assert not (tmp_path / "rep").exists()


@pytest.mark.slow
def test_ctrl_c_keeps_the_finished_runs_as_a_partial_report(tmp_path: Path) -> None:
    """Ctrl-C at a terminal reaches the whole process group, workers included: the experiment
    exits 130 with one line saying how many runs finished and where they are; the report folder
    holds them and says it is partial; no worker prints a traceback or outlives it."""
    import os
    import re
    import signal
    import subprocess
    import sys
    import time

    p = subprocess.Popen([sys.executable, "-m", "powerfit", "experiment", "thesis", "-o", "rep", "--runs", "3",
                          "--profile", "fast", "--workers", "1"], cwd=tmp_path, stdout=subprocess.PIPE,
                         stderr=subprocess.PIPE, text=True, start_new_session=True)
    assert p.stdout is not None and "runs on a LocalCluster" in p.stdout.readline()     # the runs begin
    time.sleep(10)                        # (51 runs of about 1.5 s each: some are done, most are not)
    assert p.poll() is None, p.communicate()
    os.killpg(p.pid, signal.SIGINT)
    _, err = p.communicate(timeout=120)
    assert p.returncode == 130 and "Traceback" not in err and len(err.strip().splitlines()) == 1, err
    done = re.search(r"interrupted; (\d+) of 51 runs had finished; they are in rep \(a partial report\)", err)
    assert done and int(done.group(1)) >= 1, err
    rows = pd.read_csv(tmp_path / "rep" / "results.csv")
    assert len(rows) == int(done.group(1)) and rows["success"].all()
    assert (tmp_path / "rep" / "report.md").read_text().startswith(f"# PARTIAL: {len(rows)} of 51 runs")
    deadline = time.monotonic() + 20
    while True:                           # the workers went with it
        try:
            os.killpg(p.pid, 0)
        except ProcessLookupError:
            break
        assert time.monotonic() < deadline, "a worker outlived the experiment"
        time.sleep(0.2)
