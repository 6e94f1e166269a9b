"""`uavmon simulate`: the paper's experiment offline: planners × runs over one scenario.

Prints a table (mean ± std over runs), and on request writes the result JSON (DESIGN.md:
a list with one object per planner) and the paper's figures.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path
from typing import Any

from uavmon.cli.knowledge_option import add_knowledge_argument
from uavmon.cli.scenario import (
    add_scenario_arguments,
    build_scenario,
    positive_int,
    scenario_options,
    scenario_parameters,
)
from uavmon.sim.scenario import Scenario


def add_parser(subparsers: argparse._SubParsersAction) -> None:
    p = subparsers.add_parser(
        "simulate", help="run the planners offline and compare VoI, delays and encounters",
        description="Fly the planners over a scenario in the offline simulator (rounds of 60 s) and "
        "report VoI, message delays and animals encountered, mean ± std over runs.")
    add_scenario_arguments(p)
    p.add_argument("--planner", default="all", metavar="LIST",
                   help="comma-separated planners (mdp, greedy, tsp, random, freshness, harvest); all = the "
                        "paper's four (default: all)")
    p.add_argument("--reference", metavar="LIST",
                   help="add references as rows of the table and objects of the JSON: bound (A x events, "
                        "everything collected at once), clairvoyant (CHEATS: knows every buffer), or all")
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
    memory = None if memory_path is None else Memory.open(memory_path, scenario.grid)
    parameters = scenario_parameters(options, scenario) | {"runs": runs, "planners": planners}
    if references:
        parameters["references"] = references
    if "freshness" in planners or "clairvoyant" in references:
        from uavmon.planners.freshness import FreshnessSettings

        parameters["freshness"] = FreshnessSettings().to_dict()
    if "harvest" in planners:
        from uavmon.planners.harvest import HarvestSettings

        parameters["harvest"] = HarvestSettings().to_dict()
    results, delays = [], {}
    for name in planners:
        if memory is None:
            metrics = run_planner(scenario, name, runs, options.seed)
        else:
            metrics = _run_remembering(scenario, name, runs, options.seed, memory)
        results.append(summarise(name, metrics, parameters))
        delays[name] = pooled_delays(metrics)
    results += _reference_results(scenario, references, runs, options.seed, parameters, delays)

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
        write_plots([r for r in results if r["planner"] != "bound"], delays, plots_dir, subtitle)
    return 0


def _run_remembering(scenario: Scenario, name: str, runs: int, seed: int, memory: Any) -> list[Any]:
    """The runs, each from the file's knowledge; then the file holds what the last run knew."""
    from uavmon.sim.batch import run_remembering

    metrics, planner = run_remembering(scenario, name, runs, seed, memory.knowledge)
    memory.keep(planner)
    return metrics


def _references(args: argparse.Namespace) -> list[str]:
    from uavmon.sim.references import parse_reference_list

    if args.with_references:
        return parse_reference_list("all")
    return [] if args.reference is None else parse_reference_list(args.reference)


def _bound(scenario: Scenario) -> float:
    from uavmon.sim.references import voi_bound

    return voi_bound(scenario)


def _reference_results(scenario: Scenario, references: list[str], runs: int, seed: int,
                       parameters: dict[str, Any], delays: dict[str, Any]) -> list[dict[str, Any]]:
    """The result objects of the references asked for (after the planners')."""
    from uavmon.sim.references import bound_summary, clairvoyant_summary

    out = []
    for name in references:
        if name == "bound":
            out.append(bound_summary(scenario, parameters))
        else:
            result, delays[name] = clairvoyant_summary(scenario, runs, seed, parameters)
            out.append(result)
    return out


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
    table = Table(title=escape(title), title_justify="left")
    for column in ("planner", "VoI", "collected / generated", "delay median [q1, q3] min", "encounters",
                   "episodes"):
        table.add_column(escape(column), justify="left" if column == "planner" else "right")
    for i, r in enumerate(results):
        d = r["delay_minutes"]
        delay = "-" if d["median"] is None else f"{d['median']:.0f} [{d['q1']:.0f}, {d['q3']:.0f}]"
        collected = f"{r['events_collected']['mean']:.1f} / {r['events_generated']}"
        label = REFERENCE_LABELS.get(r["planner"], r["planner"]) if r.get("reference") else r["planner"]
        cells = (label, _pm(r["voi_total"], 1), collected, delay,
                 _pm(r["encounters"], 1), _pm(r["encounter_episodes"], 1))
        last_planner = not r.get("reference") and i + 1 < len(results) and results[i + 1].get("reference")
        table.add_row(*(escape(c) for c in cells), end_section=bool(last_planner))
    if bound is not None:
        table.caption = escape(f"bound A × events: {bound:.1f} (every event collected the instant it "
                               "happens)")
        table.caption_justify = "left"
    Console(width=160).print(table)


REFERENCE_LABELS = {"bound": "bound (A × events)", "clairvoyant": "clairvoyant (CHEATS: knows buffers)"}


def _dataset_label(dataset: str) -> str:
    """A file's name (not its whole path) or the built-in dataset's spec, for titles."""
    path = Path(dataset)
    return path.name if path.is_file() else dataset


def _pm(stat: dict[str, float] | None, digits: int) -> str:
    return "-" if stat is None else f"{stat['mean']:.{digits}f} ± {stat['std']:.{digits}f}"
