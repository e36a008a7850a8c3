"""``dcm-walk compare-engines``: the same controller on Drake and on MuJoCo, scenario by
scenario, one table (:mod:`dcm_drake.experiments.engine_comparison`)."""

from __future__ import annotations

from pathlib import Path

from dcm_drake.cli.common import EXIT_FELL, EXIT_OK, _add_common, _Output, _overrides, add_command, check_outputs
from dcm_drake.core.settings import ENGINES
from dcm_drake.experiments.engine_comparison import (
    Entry,
    compare_engines,
    markdown_table,
    write_comparison,
)


def add_compare_engines_parser(sub) -> None:
    p = add_command(
        sub, "compare-engines", "each scenario on both physics engines (Drake SAP, MuJoCo): one table", (
            "Walk each scenario with simulation.engine: drake and with mujoco (pip install\n"
            "'dcm_drake[mujoco]') and print one markdown table, the engines side by side: walked,\n"
            "steps, DCM error, foothold error, QP failures, largest one-tick change of a vertical\n"
            "foot force, wall time.\n\n"
            "SCENARIO: NAME[@ROBOT][,KEY=VALUE...], e.g. flat, stairs, flat@talos,\n"
            "'flat,plan.n_steps=0,simulation.duration=5' (standing 5 s; values without commas).\n"
            "Exit status 0: every run walked; 1: a run fell or missed a step; 2: bad input."), cmd_compare_engines)
    p.add_argument("scenarios", nargs="+", metavar="SCENARIO", help="scenarios to compare (see above)")
    p.add_argument("--engine", action="append", dest="engines", choices=ENGINES, metavar="ENGINE",
                   help=f"only these engines (repeatable; default: {' and '.join(ENGINES)})")
    p.add_argument("--set", action="append", default=[], metavar="KEY=VALUE", dest="overrides",
                   help="override a scenario key in every scenario (repeatable)")
    _add_common(p, plots=None, log=None, out="write DIR/compare_engines.json and compare_engines.md",
                quiet="no progress notes (the table is still printed)")


def cmd_compare_engines(args) -> int:
    out = _Output(args.quiet)
    check_outputs(args)
    entries = [Entry.parse(text) for text in args.scenarios]
    comparison = compare_engines(entries, engines=tuple(args.engines or ENGINES), overrides=_overrides(args),
                                 progress=out.note)
    out.finish(markdown_table(comparison).rstrip(), write_comparison(comparison, args.out) if args.out else ())
    return EXIT_OK if all(row["walked"] for row in comparison["rows"]) else EXIT_FELL
