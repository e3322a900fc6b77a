"""The demo: the whole pipeline on the embedded default (a simulated TurtleBot3), with plots.

Simulate teleop and write a ROS 1 bag, ingest it, fit a power model, export it to CasADi,
drive thesis configuration 1 with and without it, and write ``report.md``, which scores the
model against the simulator's true power. ``powerfit demo`` calls :func:`run_demo`.
"""

from __future__ import annotations

from collections.abc import Callable
from contextlib import AbstractContextManager
from pathlib import Path
from typing import Any

import numpy as np

__all__ = ["run_demo"]

#: a progress bar: (description, total) -> a context yielding update(done)
Progress = Callable[[str, float], AbstractContextManager[Callable[[float], None]]]


def run_demo(output: Path, *, minutes: float = 5.0, fit_seconds: float = 30.0, seed: int = 0, force: bool = False,
             say: Callable[[str], None] = print, progress: Progress | None = None) -> None:
    """The demo folder ``output`` (written atomically); ``say`` tells each step, ``progress``
    shows the long ones."""
    from contextlib import nullcontext

    from powerfit.core.outputs import atomic_path
    from powerfit.ingest import IngestSettings, ingest
    from powerfit.ingest.plot import plot_table
    from powerfit.sim import simulate_teleop, write_log

    def bar(what: str, total: float) -> AbstractContextManager[Callable[[float], None]]:
        return progress(what, total) if progress is not None else nullcontext(lambda _d: None)

    with atomic_path(output, force=force) as tmp:
        tmp.mkdir()
        with bar("simulating teleop", minutes * 60) as update:
            run = simulate_teleop(minutes=minutes, seed=seed, progress=update)
        n = write_log(run, tmp / "teleop.bag", "bag")
        say(f"[1/5] simulated {minutes:g} min of teleop: {n} messages -> {output / 'teleop.bag'}")
        table = ingest([tmp / "teleop.bag"], IngestSettings())
        table.write(tmp / "table.parquet")
        plot_table(table, tmp / "table.png")
        say(f"[2/5] ingested {len(table.frame)} rows -> {output / 'table.parquet'}, {output / 'table.png'}")
        doc, f = _fit_and_export(tmp, output, table, fit_seconds, seed, say, bar)
        lines = _model_lines(doc, f, table, run, minutes)
        lines += _drives(tmp, seed)
        (tmp / "report.md").write_text("\n".join(lines) + "\n")
        say(f"[5/5] drove thesis configuration 1 with and without the power term; report -> {output / 'report.md'}")


def _fit_and_export(tmp: Path, output: Path, table: Any, fit_seconds: float, seed: int, say: Callable[[str], None],
                    bar: Callable[[str, float], AbstractContextManager[Callable[[float], None]]]) -> tuple[dict, Any]:
    from powerfit.export import export_model, load_power_function
    from powerfit.fit import FitSettings, fit_model
    from powerfit.fit.plot import plot_fit
    from powerfit.model.modelfile import save_model

    with bar("fitting", fit_seconds) as update:
        doc = fit_model(table, FitSettings(time_limit_s=fit_seconds, seed=seed), source=str(output / "table.parquet"),
                        on_chunk=lambda r: update(r.elapsed_s))
    save_model(doc, tmp / "model.json")
    plot_fit(doc, table, tmp / "fit.png")
    say(f"[3/5] fitted {len(doc['front'])} expressions in {doc['search']['seconds']:.0f} s -> "
        f"{output / 'model.json'}, {output / 'fit.png'}")
    export_model(tmp / "model.json", "casadi", tmp / "power_model.py")
    export_model(tmp / "model.json", "function", tmp / "power.casadi")
    f = load_power_function(tmp / "power.casadi")
    say(f"[4/5] exported to CasADi -> {output / 'power_model.py'} (module), {output / 'power.casadi'} "
        f"(Function file; {f.name()}: {f.n_in()} inputs)")
    return doc, f


def _model_lines(doc: dict, f: Any, table: Any, run: Any, minutes: float) -> list[str]:
    """The report's first part: the session, the fit, and the model against the true power."""
    from powerfit.core import columns as C
    from powerfit.fit.metrics import metrics
    from powerfit.ingest.resample import Series, resample_mean

    seg = table.meta["segments"][0]
    grid = table.frame[C.T].to_numpy() + seg["epoch_start_s"] - seg["start_s"] - run.epoch_ns / 1e9
    tr = run.sim.trace
    truth = resample_mean(Series(tr["t_s"], tr["power_w"]), grid, table.meta["rate_hz"])
    cols = {i["name"]: table.frame[i["name"]].to_numpy() for i in doc["inputs"]}
    sel = doc["selected"]
    lines = ["# powerfit demo", "",
             f"A simulated TurtleBot3 Burger drove {minutes:g} minutes of the thesis's teleop programs; powerfit "
             "ingested the ROS 1 bag it wrote, fitted a power model by symbolic regression and exported it to CasADi.",
             "", "![training table](table.png)", "", "![fit](fit.png)", "",
             f"- true energy (simulator physics) {run.sim.energy_j:.0f} J; measured (ACS712) energy in the table "
             f"{table.frame[C.POWER].sum() / table.meta['rate_hz']:.0f} J"]
    if sel is not None:
        from powerfit.model.modelfile import model_from_dict

        pred = model_from_dict(doc).predict(cols)
        used = [f.name_in(i) for i in range(f.n_in())]
        m = metrics(truth, pred)
        lines += [f"- selected expression (complexity {doc['front'][sel]['complexity']}): "
                  f"`{doc['target']['name']} = {doc['expression']}`",
                  f"- against the simulator's true power on every row: MAPE {m['mape']:.2f} %, R² {m['r2']:.3f} "
                  "(the thesis's Eureqa model: about 10 %)",
                  f"- CasADi: `power_model.py` (`power_function()`, inputs {', '.join(used)}: the variables the "
                  f"expression uses); at the session's median inputs it predicts "
                  f"{float(f(*[float(np.median(cols[n])) for n in used])):.2f} W"]
    return lines


def _drives(tmp: Path, seed: int) -> list[str]:
    """The report's second part: thesis configuration 1 with and without the power term."""
    lines = ["", "## Thesis configuration 1, with and without the power term", "",
             "| run | result | time [s] | energy [J] | min clearance [m] | NMPC solve, median [ms] |",
             "|---|---|---|---|---|---|"]
    note = None
    for label, use_power in (("power", True), ("no_power", False)):
        summary = _drive_config1(tmp / f"nav_{label}", tmp / "model.json" if use_power else None, seed)
        lines.append(f"| {label} | {summary['status']} | {summary['time_s']:.1f} | {summary['energy_j']:.0f} | "
                     f"{summary['min_clearance_m']:.3f} | {summary['solve_ms_median']:.2f} |")
        note = note or (summary.get("power_leverage") or {}).get("note")
    if note:                          # why the two runs cost the same (or the power run more)
        lines += ["", f"Why the power term changes so little here: {note}. Its small weight still nudges each "
                  "solve, so the two drives differ by a few joules either way; it cannot make either cheaper."]
    return [*lines, "", "![driven path with the power term](nav_power/path.png)", "",
                    "The thesis's chapter-4 comparison over five configurations, every profile and mode, against the "
                    "least energy each path allows: `powerfit experiment thesis -o report`."]


def _drive_config1(out: Path, model_json: Path | None, seed: int) -> dict:
    """One navigation run of thesis configuration 1, with its log, summary and plots in ``out``."""
    from powerfit.mission import NavRequest, navigate
    from powerfit.runfolder import write_run

    res = navigate(NavRequest(world="thesis_config1", model=model_json, power_term=model_json is not None, seed=seed))
    write_run(res, out)
    return res.summary
