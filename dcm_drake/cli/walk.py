"""``dcm-walk walk``: a scenario walked by the humanoid (or steered live), its summary,
plots, log and recording."""

from __future__ import annotations

import sys
import time
from pathlib import Path

import numpy as np
from pydrake.geometry import Meshcat

from dcm_drake.cli.common import (
    EXIT_FELL,
    EXIT_OK,
    _aligned,
    _display_path,
    _Output,
    _overrides,
    _scenario_path,
    check_outputs,
    check_positive_option,
    check_seed,
    write_npz_log,
)
from dcm_drake.core.steering import SteeringOptions
from dcm_drake.robots.config import resolve_robot
from dcm_drake.runtime.steering import run_steering
from dcm_drake.runtime.summary import SUMMARY_KEYS, write_summary
from dcm_drake.scenario.files import dump_scenario, scenario_from_data, use_robot
from dcm_drake.scenario.setup import walk_setup
from dcm_drake.scenario.yaml_io import apply_override, read_yaml
from dcm_drake.visualization.walk_plots import plot_3d, plot_estimation, plot_foot_forces, plot_tracking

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


def serve_forever(meshcat) -> None:
    """Keep the Meshcat server alive until Ctrl-C (tests replace this)."""
    while True:
        time.sleep(0.5)


def cmd_walk(args) -> int:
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
    if args.robot is not None:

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
    if setup.settings.controller_gravity_error != 0.0:
        out.note(gravity_note(setup.settings))
    if getattr(args, "steer", False):
        return _walk_steered(args, setup, out)

    meshcat = None
    if args.meshcat or args.record:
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
        args.out.mkdir(parents=True, exist_ok=True)
        write_summary(summary, args.out / "walk_summary.json")
        out.wrote(args.out / "walk_summary.json")
        if scenario is not None:
            (args.out / "scenario.yaml").write_text(dump_scenario(scenario))
            out.wrote(args.out / "scenario.yaml")
    if args.plots:
        _walk_plots(result, setup, args.plots, out)
    if args.log:
        write_walk_log(result, args.log)
        out.wrote(args.log)


def steering_options(setup) -> SteeringOptions:
    """The steering options of a scenario's setup: its plan's timing, foot and limits, and its
    initial stance's width as the step width (the robot's: Talos 0.17 m, G1 0.237 m)."""
    plan = setup.plan
    width = abs(float(plan.initial_left.to_local(plan.initial_right.position)[1]))  # across the left foot
    return SteeringOptions(t_step=float(plan.step_durations[0]), step_width=width, foot=plan.foot,
                           limits=plan.limits, **plan.plan_timing())


def _walk_steered(args, setup, out: _Output) -> int:
    """``dcm-walk walk --steer``: a walk steered from Meshcat's sliders (experiments/walk_anywhere.py)."""
    s = setup.settings
    options = steering_options(setup)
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


def gravity_note(s) -> str:
    """The note on a controller whose gravity is not the world's (a model error)."""
    return (f"note: model error: the controller assumes g = {s.controller_g:g} m/s^2, the world's gravity is "
            f"{s.gravity:g} m/s^2 (controller.g vs simulation.gravity; summary key controller_gravity_error)")


def print_walk_summary(summary: dict, title: str) -> None:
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
    if "controller_gravity_error" in summary:
        print(f"  {'controller_gravity_error':24s} {summary['controller_gravity_error']:.4g} m/s^2 (a model error)")
    if "external_force_estimate_rms_error" in summary:
        print(f"  {'external_force_estimate_rms_error':24s} {summary['external_force_estimate_rms_error']:.4g}")
    for w in summary.get("force_window_dcm_error", ()):
        print(f"  force {w['force']} N at {w['body']} {w['t_start']:g}-{w['t_end']:g} s "
              f"({'known' if w['known'] else 'unknown'}): DCM error {w['dcm_error_rms']:.4g} m rms, "
              f"{w['dcm_error_max']:.4g} m max")
    if "estimation_error_rms" in summary:
        print("  state estimate vs truth (rms): " + ", ".join(
            f"{k} {v:.3g}" for k, v in summary["estimation_error_rms"].items()))
        for key in ("base_drift_per_step", "dcm_error_vs_truth_rms", "dcm_error_vs_estimate_rms"):
            print(f"  {key:24s} {summary[key]:.4g}")
    if summary.get("fell"):
        print(f"  fell at t = {summary['fall_time']:.3f} s: {summary['fall_cause']}")


def _walk_plots(result, setup, folder: Path, out: _Output) -> None:
    folder.mkdir(parents=True, exist_ok=True)
    name, generator = setup.name, setup.settings.generator
    path = folder / f"{name}_tracking.png"
    plot_tracking(result, path, f"{name}, {generator}: desired (black) and real DCM (top) and eCMP (bottom)")
    out.wrote(path)
    path = folder / f"{name}_foot_forces.png"
    plot_foot_forces(result, path, f"{name}, {generator}: vertical foot forces")
    out.wrote(path)
    if "estimated_state" in result.logs:
        path = folder / f"{name}_estimation.png"
        plot_estimation(result, path, f"{name}: estimated (orange) and true (black) DCM, CoM and base orientation")
        out.wrote(path)
    if setup.terrain is not None:
        path = folder / f"{name}_3d.png"
        plot_3d(result, setup.terrain, path, f"{name}, {generator}: DCM, CoM and eCMP over the terrain")
        out.wrote(path)


def write_walk_log(result, path: Path) -> None:
    """``--log``: ``.npz`` (every log by name, plus ``time`` and ``<name>_time`` where a log's
    times differ) or ``.csv`` (:func:`walk_csv_columns`)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    logs = result.logs
    times = logs["dcm"][0]
    if path.suffix.lower() == ".npz":
        write_npz_log(logs, times, path)
        return
    blocks = [times[:, None], _aligned(times, logs["phase"])[:, :1], _aligned(times, logs["step_index"])[:, :1]]
    blocks += [_aligned(times, logs[name])[:, :3] for name in WALK_CSV_VECTORS]
    blocks.append(_aligned(times, logs["foot_forces"])[:, :6])
    table = np.hstack(blocks)
    fmt = ["%.4f", "%d", "%d"] + ["%.9g"] * (table.shape[1] - 3)
    np.savetxt(path, table, delimiter=",", header=",".join(walk_csv_columns()), comments="", fmt=fmt)
