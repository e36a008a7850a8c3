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

Exit status: 0 success, 1 the robot fell (the summary is printed), 2 bad input (one
message naming the file or option, the key and the bound; ``--debug`` adds the
traceback), 3 an internal error (a bug: the traceback is printed), 130 interrupted.
Everything is validated before any simulation starts.
"""

from __future__ import annotations

import argparse
import math
import sys
import time
import traceback
from pathlib import Path

import numpy as np

from dcm_drake.errors import InvalidInputError

PROG = "dcm-walk"
REPO_DIR = Path(__file__).resolve().parent.parent
EXIT_OK, EXIT_FELL, EXIT_BAD_INPUT, EXIT_INTERNAL, EXIT_INTERRUPTED = 0, 1, 2, 3, 130

WALK_CSV_VECTORS = ("dcm_desired", "dcm", "vrp_desired", "vrp_command", "ecmp_desired", "ecmp_command", "com")
"""The 3-vector logs in a walk's ``--log FILE.csv``, in column order (then the foot forces)."""
FOOT_FORCE_COLUMNS = ("left_force_x", "left_force_y", "left_force_z", "right_force_x", "right_force_y",
                      "right_force_z")


def walk_csv_columns() -> list[str]:
    """The header of a walk's ``--log FILE.csv``."""
    cols = ["t", "phase", "step_index"]
    for name in WALK_CSV_VECTORS:
        cols += [f"{name}_{axis}" for axis in "xyz"]
    return cols + list(FOOT_FORCE_COLUMNS)


# ---------------------------------------------------------------------------------------------
# Argument parsing
# ---------------------------------------------------------------------------------------------
class _Parser(argparse.ArgumentParser):
    """Usage errors as one line (``dcm-walk walk: error: ...``), exit status 2."""

    def error(self, message):
        self.exit(EXIT_BAD_INPUT, f"{self.prog}: error: {message} (see {self.prog} --help)\n")


class _Formatter(argparse.RawDescriptionHelpFormatter):
    pass


def _add_common(p: argparse.ArgumentParser, *, plots: str, log: str | None, out: str, quiet: str) -> None:
    g = p.add_argument_group("output")
    g.add_argument("--plots", type=Path, metavar="DIR", help=plots)
    if log:
        g.add_argument("--log", type=Path, metavar="FILE", help=log)
    g.add_argument("--out", type=Path, metavar="DIR", help=out)
    g.add_argument("--quiet", action="store_true", help=quiet)
    g.add_argument("--debug", action="store_true", help="print the traceback of an error (bad input too)")


def build_parser() -> argparse.ArgumentParser:
    from dcm_drake import cli_experiments as experiments

    from dcm_drake.core.generators import GENERATORS
    from dcm_drake.scenario import shipped_scenarios

    shipped = [n for n in shipped_scenarios() if n != "pip"]
    parser = _Parser(prog=PROG, description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--version", action="version", version=f"%(prog)s {_version()}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    sub.required = True

    # ---- walk ------------------------------------------------------------------------------
    p = sub.add_parser(
        "walk", help="the torque-controlled humanoid walks a scenario (flat, stairs, rough, ... or a file)",
        formatter_class=_Formatter, description=(
            "Simulate the humanoid walking a scenario: a shipped one by name or a scenario YAML file\n"
            "(schema: dcm_drake/scenario.py; print a scenario with every key: --print-scenario).\n"
            f"Shipped scenarios: {', '.join(shipped)} (files in {_shipped_dir()}).\n\n"
            "The run ends with the walk summary (the walk_summary.json figures) and the paths of\n"
            "what it wrote. Exit status 0: walked; 1: the robot fell; 2: bad input."))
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
    p.set_defaults(func=cmd_walk)

    # ---- pip -------------------------------------------------------------------------------
    p = sub.add_parser(
        "pip", help="Section VIII-A: the point-mass walker with step adjustment under perturbations",
        formatter_class=_Formatter, description=(
            "The prismatic inverted pendulum walks over 3-D terrain with eCMP projection and step\n"
            "adjustment under the paper's unknown force and pushes (Figs. 13-15), with and without\n"
            "step adjustment. Scenario file: scenarios/pip.yaml (keys: the fields of\n"
            "dcm_drake.experiments.pip.PipScenarioParams under 'pip:').\n\n"
            "Exit status 0: the walk with step adjustment (or the only walk run) did not fall;\n"
            "1: it fell; 2: bad input."))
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
    p.set_defaults(func=experiments.cmd_pip)

    # ---- fig9 ------------------------------------------------------------------------------
    p = sub.add_parser(
        "fig9", help="Fig. 9, Fig. 10 and the table of Section IV-D: the three DCM generators compared",
        formatter_class=_Formatter, description=(
            "The discontinuous, continuous double support and heel-to-toe generators on the plan of\n"
            "Fig. 9 (reference trajectories, no simulation): prints the table of Section IV-D.\n"
            "To walk this plan with the humanoid: dcm-walk walk fig9 --generator ht."))
    _add_common(p, plots="write fig9.png (DCM, VRP, CoM, force over time) and fig10.png (top view)",
                log="write the sampled references: .csv (t, generator, dcm, dcm_vel, vrp, com, com_vel, "
                "f_ext; the format of fig9_samples.csv) or .npz (one array per generator and column)",
                out="write fig9_table.json", quiet="print only the table and the written paths")
    p.set_defaults(func=experiments.cmd_fig9)

    # ---- robustness ------------------------------------------------------------------------
    p = sub.add_parser(
        "robustness", help="Section VI: stability and robustness of DCM tracking (Figs. 11, 12)",
        formatter_class=_Formatter, description=(
            "Linearizes and simulates the DCM tracking loop with Drake for each gain k_xi and\n"
            "compares with the closed forms of Section VI (eqs. 33, 40, 43, 45-52)."))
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
    p.set_defaults(func=experiments.cmd_robustness)

    # ---- bench -----------------------------------------------------------------------------
    sections = list(experiments.bench_sections())
    p = sub.add_parser(
        "bench", help="performance figures next to peers measured in the same run",
        formatter_class=_Formatter, description=(
            "Runs the benchmark sections of dcm_drake.experiments.benchmark (the same as\n"
            f"diagrams/benchmark.py): {', '.join(sections)}."))
    p.add_argument("--only", choices=sections, action="append", metavar="SECTION",
                   help=f"run only this section (repeatable; one of {', '.join(sections)})")
    g = p.add_argument_group("output")
    g.add_argument("--out", type=Path, metavar="DIR", help="write DIR/bench.json")
    g.add_argument("--quiet", action="store_true", help="print only the written paths")
    g.add_argument("--debug", action="store_true", help="print the traceback of an error (bad input too)")
    p.set_defaults(func=experiments.cmd_bench)

    # ---- sweep -----------------------------------------------------------------------------
    from dcm_drake.cli_sweep import add_sweep_parser

    add_sweep_parser(sub)

    # ---- robot -----------------------------------------------------------------------------
    from dcm_drake.robot_init import add_robot_command

    add_robot_command(sub, parser_class=_Parser, formatter_class=_Formatter)
    return parser


def _version() -> str:
    try:
        from importlib.metadata import version

        return version("dcm_drake")
    except Exception:  # not installed
        return "unknown"


def _shipped_dir() -> str:
    from dcm_drake.scenario import SCENARIO_DIR

    repo = REPO_DIR / "scenarios"
    return "scenarios/" if repo.is_dir() else str(SCENARIO_DIR)


# ---------------------------------------------------------------------------------------------
# main
# ---------------------------------------------------------------------------------------------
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


class _Output:
    """Notes (silenced by --quiet), results (always) and the list of written paths."""

    def __init__(self, quiet: bool):
        self.quiet = quiet
        self.written: list[Path] = []

    def note(self, text: str) -> None:
        if not self.quiet:
            print(text, flush=True)

    def result(self, text: str) -> None:
        print(text, flush=True)

    def wrote(self, path: Path) -> None:
        self.written.append(Path(path))

    def print_written(self) -> None:
        for path in self.written:
            print(f"wrote {path}")


# ---- checks of options (before anything runs) --------------------------------------------------
def check_output_file(option: str, path: Path | None, suffixes: tuple[str, ...]) -> None:
    if path is None:
        return
    if path.suffix.lower() not in suffixes:
        raise InvalidInputError(option, f"must end in {' or '.join(suffixes)}", str(path))
    if path.is_dir():
        raise InvalidInputError(option, "is a folder; give a file name", str(path))
    _check_parent(option, path)


def check_output_dir(option: str, path: Path | None) -> None:
    if path is None:
        return
    if path.exists() and not path.is_dir():
        raise InvalidInputError(option, "exists and is not a folder", str(path))
    _check_parent(option, path)


def check_outputs(args) -> None:
    """The output options the command has, in this order: ``--record`` (.html), ``--log``
    (.npz or .csv), ``--plots`` and ``--out`` (folders); each must be creatable."""
    check_output_file("--record", getattr(args, "record", None), (".html",))
    check_output_file("--log", getattr(args, "log", None), (".npz", ".csv"))
    check_output_dir("--plots", getattr(args, "plots", None))
    check_output_dir("--out", getattr(args, "out", None))


def _check_parent(option: str, path: Path) -> None:
    for parent in path.parents:
        if parent.exists():
            if not parent.is_dir():
                raise InvalidInputError(option, f"cannot be created: {parent} is not a folder", str(path))
            return


def check_positive_option(option: str, value: float | None, unit: str = "") -> None:
    if value is not None and not (math.isfinite(value) and value > 0):
        raise InvalidInputError(option, f"must be finite and > 0{' ' + unit if unit else ''}", value)


def check_seed(value: int | None) -> None:
    from dcm_drake.scenario_schema import SEED_MAX

    if value is not None and not 0 <= value <= SEED_MAX:
        raise InvalidInputError("--seed", f"must be an integer in [0, {SEED_MAX}]", value)


def _scenario_path(args) -> Path:
    from dcm_drake.scenario import resolve_scenario_path

    if args.name and args.scenario:
        raise InvalidInputError("--scenario", f"give the scenario once (SCENARIO = {args.name!r} was given too)",
                                args.scenario)
    return resolve_scenario_path(args.scenario or args.name or "flat")


def _overrides(args) -> list[tuple[str, object]]:
    from dcm_drake.scenario_yaml import parse_override

    return [parse_override(text) for text in args.overrides]


# ---------------------------------------------------------------------------------------------
# walk
# ---------------------------------------------------------------------------------------------
def serve_forever(meshcat) -> None:
    """Keep the Meshcat server alive until Ctrl-C (tests replace this)."""
    while True:
        time.sleep(0.5)


def cmd_walk(args) -> int:
    from dcm_drake.scenario import dump_scenario, scenario_from_data
    from dcm_drake.scenario_setup import walk_setup
    from dcm_drake.scenario_yaml import read_yaml

    out = _Output(args.quiet)
    check_positive_option("--duration", args.duration, "s")
    check_seed(args.seed)
    check_outputs(args)
    path = _scenario_path(args)
    given = args.scenario or args.name
    where = given if given and Path(given).is_file() else _display_path(path)
    data = read_yaml(path, where)
    data = {} if data is None else data
    if not isinstance(data, dict):
        scenario_from_data(data, where=where)  # raises: the file must hold a mapping
    from dcm_drake.scenario_yaml import apply_override

    if args.robot is not None:
        from dcm_drake.robot_config import resolve_robot
        from dcm_drake.scenario import use_robot

        resolve_robot(args.robot)  # a shipped name or a .yaml file
        data = use_robot(data, args.robot)
    for key, value in _overrides(args):
        data = apply_override(data, key, value, f"{where} (--set)")
    if args.generator is not None:
        data = apply_override(data, "controller.generator", args.generator, "--generator")
    if args.duration is not None:
        data = apply_override(data, "simulation.duration", args.duration, "--duration")
    seeded = False
    if args.seed is not None and isinstance(data, dict) and isinstance(data.get("terrain"), dict) \
            and data["terrain"].get("_tag") == "!BlockField":
        data = apply_override(data, "terrain.seed", args.seed, "--seed")
        seeded = True
    scenario = scenario_from_data(data, where=where, base_dir=path.resolve().parent, default_name=path.stem)
    if args.print_scenario:
        out.result(dump_scenario(scenario).rstrip())
        return EXIT_OK
    if args.seed is not None and not seeded:
        out.note(f"note: --seed {args.seed}: scenario {scenario.name!r} has no random element")
    setup = walk_setup(scenario, where=where)
    if getattr(args, "steer", False):
        return _walk_steered(args, setup, out)

    meshcat = None
    if args.meshcat or args.record:
        from pydrake.geometry import Meshcat

        meshcat = Meshcat()
        if args.meshcat:
            out.result(f"Meshcat: {meshcat.web_url()}")
    hook = None
    if args.meshcat and not args.record:
        def hook(walk, simulator):  # record, so that the finished walk can be replayed in the browser
            meshcat.StartRecording(set_visualizations_while_recording=True)
    s = setup.settings
    plan = setup.plan
    out.note(f"walk {scenario.name!r}: {plan.n_steps} steps, generator {s.generator}, k_xi {s.k_xi:g} 1/s, "
             f"{setup.duration:g} s simulated" + (f", {len(setup.pushes)} push(es)" if setup.pushes else "")
             + (f", terrain {type(setup.terrain).__name__}" if setup.terrain is not None else ""))
    result = setup.run(meshcat=meshcat, record=args.record, progress=False if args.quiet else None,
                       before_simulation=hook)
    if hook is not None:
        meshcat.StopRecording()
        meshcat.PublishRecording()
    if args.record:
        out.wrote(args.record)
    summary = dict(result.summary)
    summary.update(scenario=scenario.name, generator=s.generator, fall_time=result.fall_time,
                   fall_cause=result.fall_cause, simulated_time=float(result.logs["dcm"][0][-1])
                   if len(result.logs["dcm"][0]) else 0.0)
    _write_walk_outputs(args, out, result, setup, summary, scenario)
    print_walk_summary(summary, f"{scenario.name}, {s.generator}")
    out.print_written()
    status = EXIT_FELL if summary["fell"] else EXIT_OK
    if args.meshcat:
        try:  # the announcement too: a Ctrl-C right after it must still stop cleanly
            out.result(f"Meshcat is serving the walk at {meshcat.web_url()} (replay it from the Animation panel); "
                       "press Ctrl-C to stop")
            serve_forever(meshcat)
        except KeyboardInterrupt:
            out.result("stopped")
    return status


def _write_walk_outputs(args, out: _Output, result, setup, summary: dict, scenario=None) -> None:
    """``--out`` (walk_summary.json, and scenario.yaml for a scenario), ``--plots``, ``--log``."""
    if args.out:
        from dcm_drake.experiments.walk import write_summary

        args.out.mkdir(parents=True, exist_ok=True)
        write_summary(summary, args.out / "walk_summary.json")
        out.wrote(args.out / "walk_summary.json")
        if scenario is not None:
            from dcm_drake.scenario import dump_scenario

            (args.out / "scenario.yaml").write_text(dump_scenario(scenario))
            out.wrote(args.out / "scenario.yaml")
    if args.plots:
        _walk_plots(result, setup, args.plots, out)
    if args.log:
        write_walk_log(result, args.log)
        out.wrote(args.log)


def _walk_steered(args, setup, out: _Output) -> int:
    """``dcm-walk walk --steer``: a walk steered from Meshcat's sliders (experiments/walk_anywhere.py)."""
    from pydrake.geometry import Meshcat

    from dcm_drake.core.steering import SteeringOptions
    from dcm_drake.experiments.walk_anywhere import run_steering

    plan, s = setup.plan, setup.settings
    options = SteeringOptions(t_step=float(plan.step_durations[0]), t_ds=plan.t_ds, alpha_ds_ini=plan.alpha_ds_ini,
                              alpha_ht=plan.alpha_ht, t_initial_transfer=plan.t_initial_transfer, foot=plan.foot,
                              limits=plan.limits)
    meshcat = Meshcat()
    out.result(f"Meshcat: {meshcat.web_url()} - steer with the sliders (vx, vy, yaw rate); the 'Stop walking' "
               "button or Ctrl-C ends the run" + (f" (at most {args.duration:g} s)" if args.duration else ""))
    result = run_steering(duration=args.duration, meshcat=meshcat, settings=s, robot=setup.robot, options=options,
                          record=args.record, realtime_rate=1.0, progress=not args.quiet and sys.stdout.isatty())
    if args.record:
        out.wrote(args.record)
    summary = dict(result.summary)
    summary.update(scenario=f"{setup.name} (steered)", generator=s.generator,
                   simulated_time=float(result.logs["dcm"][0][-1]) if len(result.logs["dcm"][0]) else 0.0)
    _write_walk_outputs(args, out, result, setup, summary)
    print_walk_summary(summary, f"{setup.name} steered, {s.generator}; stopped by {summary['stopped_by']}")
    out.print_written()
    return EXIT_FELL if summary["fell"] else EXIT_OK


def _display_path(path: Path) -> str:
    """A shipped scenario's path as the user sees it (relative to the working folder if inside)."""
    try:
        return str(path.resolve().relative_to(Path.cwd().resolve()))
    except ValueError:
        return str(path)


def print_walk_summary(summary: dict, title: str) -> None:
    from dcm_drake.experiments.walk import SUMMARY_KEYS

    print(f"walk summary ({title}):")
    for key in SUMMARY_KEYS:
        value = summary[key]
        text = f"{value:.4g}" if isinstance(value, float) else str(value)
        print(f"  {key:24s} {text}")
    if summary.get("standing"):
        print("  standing (a plan of zero steps): figures from 0.5 s on;")
        for key in ("com_drift_max", "com_drift_final", "com_height_change_final", "foot_force_share_left",
                    "foot_force_share_right", "foot_force_min_N", "foot_force_total_over_weight"):
            print(f"  {key:24s} {summary[key]:.4g}")
    if summary.get("fell"):
        print(f"  fell at t = {summary['fall_time']:.3f} s: {summary['fall_cause']}")


def _walk_plots(result, setup, folder: Path, out: _Output) -> None:
    from dcm_drake.experiments.walk import plot_foot_forces, plot_tracking

    folder.mkdir(parents=True, exist_ok=True)
    name, generator = setup.name, setup.settings.generator
    path = folder / f"{name}_tracking.png"
    plot_tracking(result, path, f"{name}, {generator}: desired (black) and real DCM (top) and eCMP (bottom)")
    out.wrote(path)
    path = folder / f"{name}_foot_forces.png"
    plot_foot_forces(result, path, f"{name}, {generator}: vertical foot forces")
    out.wrote(path)
    if setup.terrain is not None:
        from dcm_drake.experiments.terrain_walks import plot_3d

        path = folder / f"{name}_3d.png"
        plot_3d(result, setup.terrain, path, f"{name}, {generator}: DCM, CoM and eCMP over the terrain")
        out.wrote(path)


def _aligned(times: np.ndarray, log) -> np.ndarray:
    """``log``'s data at ``times`` (the last sample at or before each time)."""
    t, data = log
    if len(t) == len(times) and np.array_equal(t, times):
        return data
    index = np.clip(np.searchsorted(t, times + 1e-12, side="right") - 1, 0, max(len(t) - 1, 0))
    return data[index] if len(t) else np.full((len(times), data.shape[1]), np.nan)


def write_walk_log(result, path: Path) -> None:
    """``--log``: ``.npz`` (every log by name, plus ``time`` and ``<name>_time`` where a log's
    times differ) or ``.csv`` (:func:`walk_csv_columns`)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    logs = result.logs
    times = logs["dcm"][0]
    if path.suffix.lower() == ".npz":
        arrays = {"time": times}
        for name, (t, data) in logs.items():
            arrays[name] = data
            if not (len(t) == len(times) and np.array_equal(t, times)):
                arrays[f"{name}_time"] = t
        np.savez_compressed(path, **arrays)
        return
    blocks = [times[:, None], _aligned(times, logs["phase"])[:, :1], _aligned(times, logs["step_index"])[:, :1]]
    blocks += [_aligned(times, logs[name])[:, :3] for name in WALK_CSV_VECTORS]
    blocks.append(_aligned(times, logs["foot_forces"])[:, :6])
    table = np.hstack(blocks)
    fmt = ["%.4f", "%d", "%d"] + ["%.9g"] * (table.shape[1] - 3)
    np.savetxt(path, table, delimiter=",", header=",".join(walk_csv_columns()), comments="", fmt=fmt)


def write_generic_log(logs: dict, path: Path) -> None:
    """``--log`` of runs whose logs are not the humanoid's: ``.npz`` (arrays by name, ``time``,
    ``<name>_time``) or ``.csv`` (``t`` and every log's components, named ``<log>_x/y/z`` for
    3-vectors, else ``<log>_<i>``)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    names = list(logs)
    times = logs[names[0]][0]
    if path.suffix.lower() == ".npz":
        arrays = {"time": times}
        for name, (t, data) in logs.items():
            arrays[name] = data
            if not (len(t) == len(times) and np.array_equal(t, times)):
                arrays[f"{name}_time"] = t
        np.savez_compressed(path, **arrays)
        return
    header, blocks = ["t"], [times[:, None]]
    for name in names:
        data = np.asarray(_aligned(times, logs[name]), dtype=float).reshape(len(times), -1)
        blocks.append(data)
        header += [f"{name}_{a}" for a in "xyz"] if data.shape[1] == 3 else [f"{name}_{i}" for i in
                                                                               range(data.shape[1])]
    np.savetxt(path, np.hstack(blocks), delimiter=",", header=",".join(header), comments="", fmt="%.9g")


# ---------------------------------------------------------------------------------------------
# Figures that live in the diagrams/ scripts
# ---------------------------------------------------------------------------------------------


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
