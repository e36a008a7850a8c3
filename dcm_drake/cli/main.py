"""``dcm-walk``: every demo of dcm_drake from the command line, results as pictures.

    dcm-walk walk flat --plots out/flat --record out/flat.html
    dcm-walk walk stairs --generator ht --log out/stairs.csv
    dcm-walk walk --scenario my_walk.yaml --set controller.k_xi=3 --meshcat
    dcm-walk walk flat --robot talos --record out/talos.html
    dcm-walk robot init my_robot.urdf --srdf my_robot.srdf --out my_robot.yaml
    dcm-walk pip --plots out/pip
    dcm-walk fig9 --plots out/fig9
    dcm-walk robustness --plots out/robustness
    dcm-walk robustness --humanoid --out out/humanoid_robustness
    dcm-walk bench --out out/bench
    dcm-walk sweep pushes --model pip --runs 200 --jobs 2 --out out/sweep_pip
    dcm-walk compare-engines flat stairs flat@talos --out out/engines

Exit status: 0 success, 1 the robot fell (the summary is printed), 2 bad input (one
message naming the file or option, the key and the bound; ``--debug`` adds the
traceback), 3 an internal error (a bug: the traceback is printed), 130 interrupted.
Everything is validated before any simulation starts.
"""


from __future__ import annotations

import argparse
import sys
import traceback
from importlib.metadata import version
from pathlib import Path

from dcm_drake.cli import experiments
from dcm_drake.cli.common import (
    EXIT_BAD_INPUT,
    EXIT_INTERNAL,
    EXIT_INTERRUPTED,
    PROG,
    REPO_DIR,
    _add_common,
    _Formatter,
    _Parser,
    add_command,
)
from dcm_drake.cli.compare_engines import add_compare_engines_parser
from dcm_drake.cli.robot import add_robot_command
from dcm_drake.cli.sweep import add_sweep_parser
from dcm_drake.cli.walk import WALK_CSV_VECTORS, cmd_walk, walk_csv_columns
from dcm_drake.core.generators import GENERATORS
from dcm_drake.errors import InvalidInputError
from dcm_drake.scenario.files import SCENARIO_DIR, shipped_scenarios


def build_parser() -> argparse.ArgumentParser:
    shipped = [n for n in shipped_scenarios() if n != "pip"]
    parser = _Parser(prog=PROG, description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--version", action="version", version=f"%(prog)s {_version()}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    sub.required = True

    # ---- walk ------------------------------------------------------------------------------
    p = add_command(
        sub, "walk", "the torque-controlled humanoid walks a scenario (flat, stairs, rough, ... or a file)", (
            "Simulate the humanoid walking a scenario: a shipped one by name or a scenario YAML file\n"
            "(schema: dcm_drake/scenario/schema.py; print a scenario with every key: --print-scenario).\n"
            f"Shipped scenarios: {', '.join(shipped)} (files in {_shipped_dir()}).\n\n"
            "The run ends with the walk summary (the walk_summary.json figures) and the paths of\n"
            "what it wrote. Exit status 0: walked; 1: the robot fell; 2: bad input."), cmd_walk)
    p.add_argument("name", nargs="?", metavar="SCENARIO",
                   help=f"a shipped scenario ({', '.join(shipped)}) or a scenario file (default: flat)")
    g = p.add_argument_group("scenario")
    g.add_argument("--scenario", metavar="FILE.yaml", help="the scenario file (or a shipped name); the same as "
                   "SCENARIO")
    g.add_argument("--generator", choices=tuple(GENERATORS),
                   help="DCM trajectory generator: disc(ontinuous), cds (continuous double support), "
                   "ht (heel-to-toe) (default: the scenario's controller.generator)")
    g.add_argument("--duration", type=float, metavar="S",
                   help="simulated time [s] (default: the scenario's simulation.duration, else the plan plus "
                   "simulation.settle)")
    g.add_argument("--seed", type=int, metavar="N",
                   help="random seed of the scenario: the block heights of a !BlockField terrain (rough); "
                   "scenarios without a random element ignore it")
    g.add_argument("--robot", metavar="NAME|FILE.yaml",
                   help="walk this robot: humanoid (the default), talos, g1 (PAL Talos, Unitree G1: pip install "
                   "'dcm_drake[robots]') or a robot config file; its scenario_defaults (timing, step sizes, ...) "
                   "replace the scenario's")
    g.add_argument("--set", action="append", default=[], metavar="KEY=VALUE", dest="overrides",
                   help="override a scenario key (VALUE in YAML), repeatable; e.g. --set controller.k_xi=3 "
                   "--set 'perturbations.pushes=[{t_start: 2, duration: 0.1, force: [0, 100, 0]}]'")
    g.add_argument("--print-scenario", action="store_true",
                   help="print the scenario with every key (after the options above) and exit")
    g = p.add_argument_group("viewer")
    g.add_argument("--record", type=Path, metavar="FILE.html",
                   help="write a self-contained Meshcat recording of the walk (open it in a browser)")
    g.add_argument("--meshcat", action="store_true",
                   help="show the walk live in Meshcat (prints its URL); afterwards the recording can be "
                   "replayed there; serves until Ctrl-C")
    g.add_argument("--steer", action="store_true",
                   help="steer the robot live: Meshcat sliders for the forward, sideways and yaw-rate commands "
                   "and a 'Stop walking' button; the plan is extended online from the command (the scenario's "
                   "timing, controller and robot; not its plan); stands still at zero command; runs until the "
                   "button, Ctrl-C or --duration")
    _add_common(p, plots="write <name>_tracking.png (desired vs actual DCM and eCMP), <name>_foot_forces.png "
                "and, on a terrain, <name>_3d.png",
                log="write the logged signals: .npz (every log, arrays by name, plus 'time') or .csv "
                "(one row per logged tick: " + ", ".join(walk_csv_columns()[:3]) + ", then x, y, z of "
                + ", ".join(WALK_CSV_VECTORS) + ", then the left and right foot forces x, y, z [N]; "
                "phase: 0 stance, 1 initial transfer, 2 single support, 3 double support)",
                out="write walk_summary.json (the summary) and scenario.yaml (the scenario as run)",
                quiet="no progress display and no notes (the summary and written paths are still printed); "
                "progress is shown only on a terminal anyway")

    # ---- pip -------------------------------------------------------------------------------
    p = add_command(
        sub, "pip", "Section VIII-A: the point-mass walker with step adjustment under perturbations", (
            "The prismatic inverted pendulum walks over 3-D terrain with eCMP projection and step\n"
            "adjustment under the paper's unknown force and pushes (Figs. 13-15), with and without\n"
            "step adjustment. Scenario file: scenarios/pip.yaml (keys: the fields of\n"
            "dcm_drake.experiments.pip.PipScenarioParams under 'pip:').\n\n"
            "Exit status 0: the walk with step adjustment (or the only walk run) did not fall;\n"
            "1: it fell; 2: bad input."), experiments.cmd_pip)
    g = p.add_argument_group("scenario")
    g.add_argument("--scenario", metavar="FILE.yaml", help="a PIP scenario file (default: the paper's values, "
                   "scenarios/pip.yaml)")
    g.add_argument("--set", action="append", default=[], metavar="KEY=VALUE", dest="overrides",
                   help="override a field, e.g. --set pip.force_N=80 (repeatable)")
    g.add_argument("--k-xi", type=float, metavar="K", help="DCM gain [1/s] (default: the scenario's, 5)")
    g.add_argument("--n-steps", type=int, metavar="N", help="steps in the plan (default: the scenario's, 24)")
    g.add_argument("--step-adjustment", choices=("on", "off", "both"), default="both",
                   help="walk with step adjustment, without it, or both (the comparison; default)")
    g.add_argument("--sweeps", action="store_true",
                   help="also run the robustness sweeps (largest force and push survived; slow: minutes)")
    g.add_argument("--jobs", type=int, default=2, metavar="N", help="processes for the sweeps (default 2)")
    g.add_argument("--seed", type=int, metavar="N",
                   help="recorded in the summary (the PIP model has no random element)")
    g.add_argument("--print-scenario", action="store_true", help="print the parameters and exit")
    g = p.add_argument_group("viewer")
    g.add_argument("--record", type=Path, metavar="FILE.html",
                   help="write a self-contained Meshcat recording of the walk with step adjustment (of the "
                   "only walk with --step-adjustment off)")
    _add_common(p, plots="write fig14_<run>.png (desired vs real DCM and eCMP) and fig15.png (3-D view)",
                log="write the logs of the walk with step adjustment (the only walk with --step-adjustment "
                "off): .npz (arrays by name, plus 'time') or .csv (one row per logged tick: t, then every "
                "log's components)",
                out="write pip_summary.json (and pip_sweeps.json with --sweeps)",
                quiet="no notes (the summary and written paths are still printed)")

    # ---- fig9 ------------------------------------------------------------------------------
    p = add_command(
        sub, "fig9", "Fig. 9, Fig. 10 and the table of Section IV-D: the three DCM generators compared", (
            "The discontinuous, continuous double support and heel-to-toe generators on the plan of\n"
            "Fig. 9 (reference trajectories, no simulation): prints the table of Section IV-D.\n"
            "To walk this plan with the humanoid: dcm-walk walk fig9 --generator ht."), experiments.cmd_fig9)
    _add_common(p, plots="write fig9.png (DCM, VRP, CoM, force over time) and fig10.png (top view)",
                log="write the sampled references: .csv (t, generator, dcm, dcm_vel, vrp, com, com_vel, "
                "f_ext; the format of fig9_samples.csv) or .npz (one array per generator and column)",
                out="write fig9_table.json", quiet="print only the table and the written paths")

    # ---- robustness ------------------------------------------------------------------------
    p = add_command(
        sub, "robustness", "Section VI: stability and robustness of DCM tracking (Figs. 11, 12)", (
            "Linearizes and simulates the DCM tracking loop with Drake for each gain k_xi and\n"
            "compares with the closed forms of Section VI (eqs. 33, 40, 43, 45-52)."), experiments.cmd_robustness)
    g = p.add_argument_group("parameters")
    g.add_argument("--k-xi", type=float, action="append", dest="k_xi", metavar="K",
                   help="DCM gain [1/s], repeatable (default: 1 2 3 5 10)")
    g.add_argument("--fig11-k-xi", type=float, metavar="K",
                   help="the gain of Fig. 11 left/mid; one of the --k-xi gains (default 3 if given, else the first)")
    g.add_argument("--humanoid", action="store_true",
                   help="linearize the whole-body loop instead (the humanoid standing in double support; default "
                   "gains 2 4 8): its modes against (33), k_f,crit,stab against (46), the equilibrium shifts (40), "
                   "(43), growth rates simulated for one stable and one unstable k_f; writes "
                   "humanoid_robustness.json (--out) and humanoid_fig11.png (--plots, else --out); about a minute "
                   "of CPU")
    g.add_argument("--robot", type=Path, metavar="FILE",
                   help="with --humanoid: the robot config YAML (default: the shipped humanoid)")
    _add_common(p, plots="write fig11.png (eigenvalues over k_f, critical k_f over k_xi) and fig12.png "
                "(eigenvalues over the mass error)", log=None, out="write robustness.json",
                quiet="print only the table and the written paths")

    # ---- bench -----------------------------------------------------------------------------
    sections = list(experiments.bench_sections())
    p = add_command(
        sub, "bench", "performance figures next to peers measured in the same run", (
            "Runs the benchmark sections of dcm_drake.experiments.benchmark (the same as\n"
            f"diagrams/benchmark.py): {', '.join(sections)}."), experiments.cmd_bench)
    p.add_argument("--only", choices=sections, action="append", metavar="SECTION",
                   help=f"run only this section (repeatable; one of {', '.join(sections)})")
    _add_common(p, plots=None, log=None, out="write DIR/bench.json", quiet="print only the written paths")

    # ---- sweep -----------------------------------------------------------------------------
    add_sweep_parser(sub)

    # ---- compare-engines -------------------------------------------------------------------
    add_compare_engines_parser(sub)

    # ---- robot -----------------------------------------------------------------------------
    add_robot_command(sub, parser_class=_Parser, formatter_class=_Formatter)
    return parser


def _version() -> str:
    try:
        return version("dcm_drake")
    except Exception:  # not installed
        return "unknown"


def _shipped_dir() -> str:
    repo = REPO_DIR / "scenarios"
    return "scenarios/" if repo.is_dir() else str(SCENARIO_DIR)


def main(argv=None) -> int:
    """The ``dcm-walk`` entry point; returns the exit status."""
    argv = sys.argv[1:] if argv is None else list(argv)
    debug = "--debug" in argv
    try:
        parser = build_parser()
        try:
            args = parser.parse_args(argv)
        except SystemExit as exit_:  # --help, --version, usage errors
            return int(exit_.code) if isinstance(exit_.code, int) else (0 if exit_.code is None else 2)
        return int(args.func(args))
    except InvalidInputError as error:
        if debug:
            traceback.print_exc()
        command = f"{PROG} {argv[0]}" if argv and not argv[0].startswith("-") else PROG
        print(f"{command}: error: {error}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except KeyboardInterrupt:
        if debug:
            traceback.print_exc()
        print(f"\n{PROG}: interrupted", file=sys.stderr)
        return EXIT_INTERRUPTED
    except Exception:
        traceback.print_exc()
        print(f"{PROG}: internal error (a bug; please report it with the traceback above)", file=sys.stderr)
        return EXIT_INTERNAL


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
