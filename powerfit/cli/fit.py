"""CLI: ``powerfit fit`` and ``powerfit show``."""

from __future__ import annotations

import signal
import textwrap
from pathlib import Path
from typing import Any

import typer

from powerfit.cli._app import app, cli_errors, interactive
from powerfit.cli._display import fit_width, physics_note, shown, terminal_width, wrap_after
from powerfit.cli._options import old_name, renamed
from powerfit.core import columns as C
from powerfit.core.choices import EngineName, Normalize
from powerfit.core.errors import ConfigError, FitError


def _num(x: Any, width: int, digits: int) -> str:
    """A metric right-aligned in ``width``; a missing (JSON null) or non-finite one as a dash or ±inf."""
    if x is None:
        return f"{'—':>{width}}"
    return f"{float(x):>{width}.{digits}f}"


def front_table(doc: dict[str, Any], width: int | None = None) -> str:
    """The front as Eureqa's solution table (plain text, no line wider than ``width``, default the
    terminal's), the selected member marked, constants to 4 significant digits.

    A member whose expression overflows on the validation rows has non-finite metrics, written
    to the model file as null; it is shown with dashes rather than refused.
    """
    width = width or terminal_width()
    inputs = [i["name"] for i in doc["inputs"]]
    unit = doc["target"].get("unit", "")
    lines = [f"  {'#':>3} {'size':>4} {'val R²':>8} {'MAE ' + unit:>8} {'max ' + unit:>8} {'MAPE %':>7} {'ns/pt':>7} "
             "safe  expression"]

    def cells(v: dict[str, Any], ns: Any) -> str:
        return (f"{_num(v.get('r2'), 8, 4)} {_num(v.get('mae'), 8, 4)} {_num(v.get('max_error'), 8, 3)} "
                f"{_num(v.get('mape'), 7, 2)} {_num(ns, 7, 1)}")

    out = [fit_width(lines[0], width)]
    for k, m in enumerate(doc["front"]):
        mark = "*" if k == doc.get("selected") else " "
        out += wrap_after(f"{mark} {k:>3} {m['complexity']:>4} {cells(m['val'], m.get('eval_ns_per_point'))} "
                          f"{'yes ' if m['safety']['safe'] else 'NO  '}  ", shown(m["expression"], inputs), width)
    for b in doc.get("baselines", []):
        out += wrap_after(f"  {'-':>3} {'-':>4} {cells(b['val'], b.get('eval_ns_per_point'))}  -    ",
                          f"[baseline] {b['name']}", width)
    return "\n".join(out)


@app.command("fit")
@cli_errors
def fit_cmd(
    tables: list[Path] = typer.Argument(..., help="Training tables (Parquet from `powerfit ingest`, or any Parquet/CSV with the columns); several of one robot are fitted together, each run kept a run."),
    output: Path = typer.Option(..., "-o", "--output", help="Model JSON to write."),
    target: str = typer.Option(C.POWER, "--target", help="Column to model."),
    features: str = typer.Option(None, "--features", help="Comma-separated input columns (default: the thesis's inputs that are present)."),
    operators: str = typer.Option(None, "--operators", help="Building blocks, comma-separated (default add,sub,mul,div,square,abs,tanh,exp); aq, the analytic quotient a/sqrt(1+b^2), divides without poles (Operon only)."),
    engine: EngineName = typer.Option(EngineName.operon, "--engine", help="Symbolic-regression engine."),
    budget: float = typer.Option(None, "--budget", help="Wall-clock budget in seconds for the whole fit (default 60; as plan's --budget: the computer's time, where --time-limit is the robot's)."),
    time_limit: float = old_name("--time-limit"),
    max_complexity: int = typer.Option(40, "--max-complexity", help="Largest expression size (nodes)."),
    max_evaluations: int = typer.Option(None, "--max-evaluations", help="Evaluation budget; with it, the same seed and threads give the same front."),
    threads: int = typer.Option(2, "--threads", help="Search threads."),
    seed: int = typer.Option(0, "--seed", min=0, help="Random seed."),
    normalize: Normalize = typer.Option(Normalize.minmax, "--normalize", help="Scale inputs and target to 0..1 before the search (as the thesis)."),
    search_rows: int = typer.Option(10_000, "--search-rows", help="Training rows the search runs on, drawn evenly over every run and power level (constants are polished and scores taken on all rows); 0: every row."),
    mirror: bool = typer.Option(False, "--mirror", help="The robot is left-right symmetric: also train on every row turned the other way (turn rate and angular acceleration negated, wheel speeds swapped), so that the expression is even in the turn."),
    baselines: bool = typer.Option(True, "--baselines/--no-baselines", help="Also fit linear, polynomial, MLP and boosting baselines."),
    plot: Path = typer.Option(None, "--plot", help="Draw the Pareto front, predicted vs measured and residuals to this PNG."),
    force: bool = typer.Option(False, "--force", help="Overwrite existing outputs."),
) -> None:
    """Fit a power model by symbolic regression: a Pareto front, scored, safety-checked, one selected."""
    from powerfit.core.outputs import all_or_nothing, check_outputs, distinct_inputs, sha256_of
    from powerfit.core.signals import stop_on_signals
    from powerfit.core.table import combine_tables, read_table
    from powerfit.fit.engines import parse_operators
    from powerfit.fit.search import ChunkReport, FitSettings, fit_model
    from powerfit.model.modelfile import save_model

    check_outputs([output, plot], force=force, inputs=tables)
    feats = tuple(x.strip() for x in features.split(",") if x.strip()) if features else None
    if features is not None and not feats:
        raise ConfigError("--features: give at least one column")
    settings = FitSettings(target=target, features=feats, operators=parse_operators(operators), engine=engine,
                           time_limit_s=renamed(budget, time_limit, "--budget", "--time-limit", 60.0), max_complexity=max_complexity, max_evaluations=max_evaluations,
                           threads=threads, seed=seed, normalize=normalize, baselines=baselines,
                           search_rows=search_rows or None, mirror=mirror)
    distinct_inputs(tables, "table")
    names = [str(t) for t in tables]
    tbl = combine_tables([read_table(t) for t in tables], names, needed=(target, *(feats or C.THESIS_FEATURES)))
    source, sha = " + ".join(names), ",".join(sha256_of(t) for t in tables)      # (one digest per table)
    live = _LiveFront() if interactive() else None

    def on_chunk(r: ChunkReport) -> None:
        if live is not None:
            live.update(r)
        else:
            best = max(r.front, key=lambda x: x[1]) if r.front else (0, float("nan"), "")
            typer.echo(f"chunk {r.chunk}: {r.elapsed_s:.0f}/{r.budget_s:.0f} s, front of {len(r.front)}, "
                       f"best val R² {best[1]:.4f} (size {best[0]})")

    with stop_on_signals() as stop, all_or_nothing([output, plot]):   # a signal ends the search, keeping its front
        try:
            doc = fit_model(tbl, settings, source=source, on_chunk=on_chunk, sha256=sha, stop=stop)
        finally:
            if live is not None:
                live.stop()
        with stop.deferred():          # the front is found: a signal now is noted, and the model and plot still written
            save_model(doc, output, force=force)
            if plot is not None:
                from powerfit.fit.plot import plot_fit

                plot_fit(doc, tbl, plot, force=force)
    typer.echo(front_table(doc))
    s = doc["search"]
    note = " (interrupted: the front so far was saved)" if s["interrupted"] else ""
    typer.echo(f"wrote {output}{' and ' + str(plot) if plot else ''}: {len(doc['front'])} expressions, "
               f"{s['chunks']} chunks in {s['seconds']:.1f} s{note}")
    if stop.raised:
        typer.echo(f"powerfit: interrupted by {signal.Signals(stop.signum or signal.SIGINT).name}; the front found "
                   f"so far is in {output}", err=True)
        raise typer.Exit(stop.exit_code)
    runs = doc.get("validation_runs", [])
    if len(runs) > 1:
        typer.echo(fit_width(f"held-out runs ({len(runs)}): " + ", ".join(
            f"{'/'.join(Path(r['source']).parts[-2:]) if r['source'] else 'run ' + str(r['run'])} R² {r['r2']:.3f} "
            f"NMAE {r['nmae'] * 100:.1f} %" for r in runs[:8]) + (" …" if len(runs) > 8 else ""), terminal_width()))
    by = doc.get("validation_terrains") or {}
    if by:
        best = max(doc.get("baselines", []), key=lambda b: b["val"]["r2"], default=None)
        typer.echo(fit_width("held-out by terrain: " + ", ".join(
            f"{t} ({v['rows']} rows) R² {v['r2']:.3f} NMAE {v['nmae'] * 100:.1f} %"
            + (f" [{best['name']}: R² {best['val_by'][t]['r2']:.3f}]" if best and t in best.get("val_by", {}) else "")
            for t, v in by.items()), terminal_width()))
    for w in _coverage(doc)[1]:
        typer.echo(w, err=True)
    if doc["selected"] is None:
        raise FitError(f"{output}: no expression on the front is safe for a controller (see the 'safe' column); "
                       "the front was saved — try other --operators (e.g. without div) or pick one with "
                       "`powerfit show --pick K --allow-unsafe`")
    typer.echo("\n".join(wrap_after(f"selected #{doc['selected']}: {doc['target']['name']} = ",
                                    shown(doc["expression"], [i["name"] for i in doc["inputs"]]), terminal_width())))
    if not tbl.meta.get("recipe"):           # a real robot's own logs learn its physics, not the description's
        physics_note(platform=doc.get("platform"))


def _coverage(doc: dict[str, Any]) -> tuple[list[dict[str, Any]], list[str]]:
    """The model's regimes (checked when the file was loaded; none from an older fit) and the
    warnings they give, each wrapped to the terminal."""
    from powerfit.fit.coverage import coverage_warnings

    regimes = doc.get("coverage", {}).get("regimes", [])
    return regimes, [textwrap.fill(w, terminal_width(), initial_indent="warning: ", subsequent_indent="  ")
                     for w in coverage_warnings(regimes)]


class _LiveFront:
    """A rich live table of the current front, refreshed after each chunk."""

    def __init__(self) -> None:
        from rich.console import Console
        from rich.live import Live

        self._live = Live(console=Console(stderr=True), auto_refresh=False, transient=True)
        self._live.start()

    def update(self, r: Any) -> None:
        from rich.table import Table

        t = Table(title=f"chunk {r.chunk}: {r.elapsed_s:.0f} of {r.budget_s:.0f} s  (Ctrl-C stops and keeps this front)",
                  width=min(terminal_width(), 160))
        t.add_column("size", justify="right", no_wrap=True)
        t.add_column("val R² (normalised)", justify="right", no_wrap=True)
        t.add_column("expression (normalised units)", no_wrap=True, overflow="ellipsis", ratio=1)
        for comp, r2, text in r.front[-15:]:
            t.add_row(str(comp), f"{r2:.4f}", text)
        self._live.update(t, refresh=True)

    def stop(self) -> None:
        self._live.stop()


@app.command("show")
@cli_errors
def show_cmd(
    model: Path = typer.Argument(..., help="Model JSON written by `powerfit fit`."),
    pick: int = typer.Option(None, "--pick", help="Select front member K instead (needs -o)."),
    output: Path = typer.Option(None, "-o", "--output", help="Where to write the model with the new selection."),
    allow_unsafe: bool = typer.Option(False, "--allow-unsafe", help="Allow picking a member that failed the safety check."),
    force: bool = typer.Option(False, "--force", help="Overwrite an existing output."),
) -> None:
    """Show the front as Eureqa's solution table; --pick K -o OUT selects another member."""
    import copy

    import numpy as np

    from powerfit.core.outputs import check_outputs
    from powerfit.model.expr import depth, evaluate
    from powerfit.model.modelfile import MAX_DEPTH, load_model, save_model

    m = load_model(model)
    doc = m.doc
    if pick is None:
        if output is not None:
            raise ConfigError("-o needs --pick K (which member to select)")
        typer.echo(fit_width(f"{model}: {doc['target']['name']} from {', '.join(m.inputs)}; engine "
                             f"{doc['engine']['name']} {doc['engine']['version']}, {doc['data']['rows']} rows",
                             terminal_width()))
        typer.echo(front_table(doc))
        regimes, warnings = _coverage(doc)
        if regimes:
            typer.echo(textwrap.fill("regimes, training / held-out rows: " + ", ".join(
                f"{r['regime']} {r['train_share']:.1%} / {r['val_share']:.1%}" for r in regimes), terminal_width(),
                subsequent_indent="  "))
        for w in warnings:
            typer.echo(w)
        sel = doc.get("selected")
        typer.echo(f"selected: #{sel}" if sel is not None else "selected: none")
        physics_note(platform=doc.get("platform"))
        return
    if output is None:
        raise ConfigError("--pick needs -o OUT.json (the original file is never modified)")
    check_outputs([output], force=force, inputs=[model])
    if not 0 <= pick < len(doc["front"]):
        raise ConfigError(f"--pick {pick}: the front has members 0..{len(doc['front']) - 1}")
    member = doc["front"][pick]
    node = m.member_node(pick)
    if (levels := depth(node)) > MAX_DEPTH:           # what load_model refuses, never written
        raise FitError(f"{model}: member #{pick} is nested {levels} levels deep (at most {MAX_DEPTH}); pick another")
    rep = m.safety(node)                              # afresh: the file's own flag is only what it says
    if not (rep.safe and member["safety"]["safe"]) and not allow_unsafe:
        reasons = rep.reasons or member["safety"]["reasons"]
        raise FitError(f"{model}: member #{pick} is unsafe for a controller ({'; '.join(reasons)[:300]}); "
                       "pass --allow-unsafe to pick it anyway")
    if doc["target"]["name"] == C.POWER:              # at rest (every input at 0, within the envelope)
        rest = {k: np.array([min(max(0.0, lo), hi)]) for k, (lo, hi) in m.envelope.items()}
        idle = float(np.broadcast_to(evaluate(node, rest), (1,))[0])
        if not idle > 0:
            raise FitError(f"{model}: member #{pick} predicts {idle:.4g} W standing still; no robot draws that at "
                           "rest (nav and predict refuse it): pick another")
    new = copy.deepcopy(doc)
    new["selected"] = pick
    new["expression"] = member["expression"]
    new["expression_normalized"] = member["expression_normalized"]
    new["selection"] = {**doc.get("selection", {}), "picked_by_user": True}
    save_model(new, output, force=force)
    typer.echo(fit_width(f"wrote {output}: selected #{pick} ({member['complexity']}): "
                         f"{shown(member['expression'], m.inputs)}", terminal_width()))
