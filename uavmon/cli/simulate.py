"""`uavmon simulate`: the paper's experiment offline: planners × runs over one scenario.

Prints a table (mean ± std over runs), and on request writes the result JSON (DESIGN.md:
a list with one object per planner) and the paper's figures.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from typing import Any

from uavmon.cli.knowledge_option import add_knowledge_argument
from uavmon.cli.scenario_arguments import add_scenario_arguments
from uavmon.model.vehicle import VehicleProfile
from uavmon.option_values import positive_int
from uavmon.sim.scenario import Scenario
from uavmon.sim.scenario_options import build_scenario, scenario_options, scenario_parameters


def add_parser(subparsers: argparse._SubParsersAction) -> None:
    p = subparsers.add_parser(
        "simulate", help="run the planners offline and compare VoI, delays and encounters",
        description="Fly the planners over a scenario in the offline simulator (rounds of 60 s) and "
        "report VoI, message delays and animals encountered, mean ± std over runs.")
    add_scenario_arguments(p)
    p.add_argument("--planner", default="all", metavar="LIST",
                   help="comma-separated planners (mdp, greedy, greedy-stay, tsp, random, freshness, "
                        "harvest, rendezvous); all = the paper's four (default: all)")
    p.add_argument("--reference", metavar="LIST",
                   help="add references as rows of the table and objects of the JSON: bound (A x events, "
                        "everything collected at once), clairvoyant (CHEATS: knows every buffer), informed "
                        "(CHEATS less: knows every buffer now, not the future), relaxation "
                        "(an upper bound tighter than A x events), optimum (the exact best flight; small "
                        "instances only), or all")
    p.add_argument("--with-references", action="store_true", help="the same as --reference all")
    p.add_argument("--runs", default="10", metavar="N", help="independent runs per planner (default: 10)")
    p.add_argument("--json", metavar="OUT.json", help="write the results as JSON (atomically)")
    p.add_argument("--plots", metavar="DIR", help="write the paper's figures as PNGs into DIR")
    add_knowledge_argument(p)
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from uavmon.atomic import check_output_dir, check_output_file
    from uavmon.cli.knowledge_option import Memory, knowledge_path
    from uavmon.planners import parse_planner_list
    from uavmon.sim.batch import run_planner
    from uavmon.sim.summary import pooled_delays, summarise

    options = scenario_options(args)
    planners = parse_planner_list(args.planner)
    runs = positive_int("--runs", args.runs, maximum=100_000)
    references = _references(args)
    json_path = None if args.json is None else check_output_file(args.json, "--json")
    plots_dir = None if args.plots is None else check_output_dir(args.plots, "--plots")
    memory_path = knowledge_path(args, planners)

    scenario = build_scenario(options)
    if _named(args.reference, "optimum"):
        _check_optimum_size(scenario)
    memory = None if memory_path is None else Memory.open(memory_path, scenario.grid)
    parameters = scenario_parameters(options, scenario) | {"runs": runs, "planners": planners}
    if references:
        parameters["references"] = references
    if "freshness" in planners or {"clairvoyant", "informed"} & set(references):
        from uavmon.planners.freshness import FreshnessSettings

        parameters["freshness"] = FreshnessSettings().to_dict()
    if "harvest" in planners:
        from uavmon.planners.harvest import HarvestSettings

        parameters["harvest"] = HarvestSettings().to_dict()
    results, delays = [], {}
    for name in planners:
        if memory is None:
            metrics = run_planner(scenario, name, runs, options.seed, options.vehicle)
        else:
            metrics = _run_remembering(scenario, name, runs, options.seed, memory, options.vehicle)
        results.append(summarise(name, metrics, parameters))
        delays[name] = pooled_delays(metrics)
    results += _reference_results(scenario, references, runs, options.seed, parameters, delays, results,
                                  optimum_asked=_named(args.reference, "optimum"), vehicle=options.vehicle)

    print_table(results, parameters, _bound(scenario))
    if json_path is not None:
        from uavmon.atomic import write_text

        write_text(json_path, json.dumps(results, indent=1, allow_nan=False) + "\n")
    if plots_dir is not None:
        from uavmon.sim.plots import write_plots

        grid = parameters["grid"].replace("x", "×")
        subtitle = (f"{_dataset_label(options.dataset)}, {grid} grid, ε = {options.epsilon:g}, "
                    f"{parameters['hours']:g} h, {runs} runs")
        # The bound is left out of the figures: it has no flight, and its curve dwarfs the rest.
        from uavmon.sim.references import FLIGHTLESS

        write_plots([r for r in results if r["planner"] not in FLIGHTLESS], delays, plots_dir, subtitle)
    return 0


def _run_remembering(scenario: Scenario, name: str, runs: int, seed: int, memory: Any,
                     vehicle: VehicleProfile | None = None) -> list[Any]:
    """The runs, each from the file's knowledge; then the file holds what the last run knew."""
    from uavmon.sim.batch import run_remembering

    metrics, planner = run_remembering(scenario, name, runs, seed, memory.knowledge, vehicle)
    memory.keep(planner)
    return metrics


def _references(args: argparse.Namespace) -> list[str]:
    from uavmon.sim.references import parse_reference_list

    if args.with_references:
        return parse_reference_list("all")
    return [] if args.reference is None else parse_reference_list(args.reference)


def _check_optimum_size(scenario: Scenario) -> None:
    """Refuse an optimum asked for by name before any planner flies, when it cannot be solved."""
    from uavmon.sim.optimum import TooLarge, check_size

    try:
        check_size(scenario)
    except TooLarge as exc:
        raise _optimum_refused(exc) from None


def _optimum_refused(exc: Exception) -> Exception:
    """The one line that says the optimum cannot be solved here, and what to do."""
    from uavmon.errors import BadInput

    return BadInput(f"--reference optimum: {exc}; solve a shorter --hours or a smaller --grid "
                    "(see docs/planning.md)")


def _named(listed: str | None, name: str) -> bool:
    """Whether `name` is in a --reference list by name (not through `all`)."""
    return listed is not None and name in [r.strip() for r in listed.split(",")]


def _bound(scenario: Scenario) -> float:
    from uavmon.sim.references import voi_bound

    return voi_bound(scenario)


def _reference_results(scenario: Scenario, references: list[str], runs: int, seed: int,
                       parameters: dict[str, Any], delays: dict[str, Any],
                       planner_results: list[dict[str, Any]],
                       optimum_asked: bool = True,
                       vehicle: VehicleProfile | None = None) -> list[dict[str, Any]]:
    """The result objects of the references asked for (after the planners'), in the order asked.

    The optimum only solves small instances: asked for by name on a bigger one it is bad input;
    as part of `all` it is left out with a note. The relaxation bound is computed last, so its
    steps can aim at the best VoI the others reached."""
    from uavmon.sim.optimum import TooLarge
    from uavmon.sim.references import (
        bound_summary,
        clairvoyant_summary,
        optimum_summary,
        relaxation_summary,
    )

    done: dict[str, dict[str, Any]] = {}
    for name in references:
        if name == "bound":
            done[name] = bound_summary(scenario, parameters)
        elif name in ("clairvoyant", "informed"):
            done[name], delays[name] = clairvoyant_summary(scenario, runs, seed, parameters,
                                                           vehicle=vehicle, name=name)
        elif name == "optimum":
            try:
                done[name], delays[name] = optimum_summary(scenario, parameters)
            except TooLarge as exc:
                if optimum_asked:
                    raise _optimum_refused(exc) from None
                print(f"note: optimum left out: {exc} (see docs/planning.md)", file=sys.stderr)
    if "relaxation" in references:
        flown = [r["voi_total"]["mean"] for r in [*planner_results, *done.values()]
                 if r["planner"] != "bound"]
        done["relaxation"] = relaxation_summary(scenario, parameters, lower=max(flown, default=None))
    return [done[name] for name in references if name in done]


def print_table(results: list[dict[str, Any]], parameters: dict[str, Any],
                bound: float | None = None) -> None:
    """The terminal summary: one row per planner, mean ± std over runs, references last;
    the caption gives the bound A × events whether or not it is a row."""
    from rich.console import Console
    from rich.markup import escape
    from rich.table import Table

    title = (f"{_dataset_label(parameters['dataset'])}: {parameters['hours']:g} h, "
             f"{parameters['grid']} grid over "
             f"{parameters['area_km'][0]:g}×{parameters['area_km'][1]:g} km, ε = {parameters['epsilon']:g}, "
             f"γ = {parameters['gamma']:g}, {parameters['runs']} runs, seed {parameters['seed']}")
    on_battery = any("flights" in r for r in results)
    if on_battery:
        title += f", vehicle {parameters['vehicle']['name']}"
    table = Table(title=escape(title), title_justify="left")
    for column in ("planner", "VoI", "collected / generated", "delay median [q1, q3] min", "encounters",
                   "episodes", *(BATTERY_COLUMNS if on_battery else ())):
        table.add_column(escape(column), justify="left" if column == "planner" else "right")
    for i, r in enumerate(results):
        d = r["delay_minutes"]
        delay = "-" if d["median"] is None else f"{d['median']:.0f} [{d['q1']:.0f}, {d['q3']:.0f}]"
        got = r["events_collected"]
        collected = "-" if got is None else f"{got['mean']:.1f} / {r['events_generated']}"
        if got is not None and r["planner"] == "relaxation":
            collected = "≤ " + collected  # the most any flight collects
        label = REFERENCE_LABELS.get(r["planner"], r["planner"]) if r.get("reference") else r["planner"]
        cells = (label, _pm(r["voi_total"], 1), collected, delay,
                 _pm(r["encounters"], 1), _pm(r["encounter_episodes"], 1))
        if on_battery:
            cells += tuple(_pm(r.get(key), 1) for key in ("flights", "ground_hours", "energy_wh"))
        last_planner = not r.get("reference") and i + 1 < len(results) and results[i + 1].get("reference")
        table.add_row(*(escape(c) for c in cells), end_section=bool(last_planner))
    if bound is not None:
        table.caption = escape(f"bound A × events: {bound:.1f} (every event collected the instant it "
                               "happens)")
        table.caption_justify = "left"
    Console(width=160).print(table)


BATTERY_COLUMNS = ("flights", "hours on the ground", "energy Wh")
REFERENCE_LABELS = {"bound": "bound (A × events)", "clairvoyant": "clairvoyant (CHEATS: knows buffers)",
                    "informed": "informed (CHEATS: knows buffers now)",
                    "relaxation": "upper bound (relaxation)", "optimum": "optimum (exact, knows events)"}


def _dataset_label(dataset: str) -> str:
    """A file's name (not its whole path) or the built-in dataset's spec, for titles."""
    path = Path(dataset)
    return path.name if path.is_file() else dataset


def _pm(stat: dict[str, float] | None, digits: int) -> str:
    return "-" if stat is None else f"{stat['mean']:.{digits}f} ± {stat['std']:.{digits}f}"
