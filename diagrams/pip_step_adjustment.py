#!/usr/bin/env python3
"""Section VIII-A: the prismatic inverted pendulum (point mass, two point feet) walking
over 3-D terrain with eCMP projection (55), step adjustment (Fig. 13) and the paper's
perturbations (Figs. 14-16).

    python diagrams/pip_step_adjustment.py --out out/pip --record out/pip/pip.html

runs the scenario with and without step adjustment, then the robustness sweeps (step
adjustment on), and prints the summary. ``--out DIR`` writes ``pip_summary.json``
(the interface: ``with_step_adjustment``, ``without_step_adjustment``,
``max_lateral_force_survived_N``, ``max_lateral_push_survived_mps``),
``pip_sweeps.json`` (every tested value), ``fig14_with_step_adjustment.png``,
``fig14_without_step_adjustment.png`` (desired vs real DCM and eCMP per axis) and
``fig15.png`` (3-D view of terrain, path, footholds, disturbances). ``--record
FILE.html`` writes a self-contained Meshcat recording of the walk with step adjustment
(``--record-without FILE.html``: of the one without).
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import numpy as np

from dcm_drake.experiments.pip import (DEFAULT_K_XI, PipScenarioParams, comparison_summary,
                                       run_pip_sweeps, simulate_pip)

KEYS = ("fell", "steps_taken", "steps_to_recover", "final_dcm_error")


def format_run(name: str, s: dict) -> str:
    lines = [f"{name}:"]
    fe = ", ".join(f"{e:.3f}" for e in s["foothold_error"])
    lines.append(f"  fell = {s['fell']}" + (f" (at t = {s['fall_time']:.3f} s: {s['fall_reason']})" if s["fell"] else ""))
    lines.append(f"  steps_taken = {s['steps_taken']} of {s['plan_steps']}")
    lines.append(f"  foothold_error [m] = [{fe}]")
    lines.append(f"  steps_to_recover = {s['steps_to_recover']}  (disturbance over at {s['disturbance_end']:g} s)")
    lines.append(f"  final_dcm_error = {s['final_dcm_error']:.3g} m")
    extra = (f"  max foothold error {s['max_foothold_error']:.3f} m, max DCM error {s['max_dcm_error']:.3f} m, "
             f"min ground clearance {s['min_ground_clearance']:.3f} m, max leg {s['max_leg_length']:.3f} m, "
             f"max leg force {s['max_leg_force_over_weight']:.2f} m g")
    lines.append(extra)
    timing = (f"  simulated {s['simulated_time_s']:.3f} s in {s['wall_time_s']:.2f} s wall "
              f"(real-time factor {s['real_time_factor']:.2f})")
    if "n_predictions" in s:
        timing += (f"; {s['n_predictions']} forward predictions, {s['prediction_wall_time_s']:.2f} s "
                   f"({1e3 * s['prediction_wall_time_s'] / max(s['n_predictions'], 1):.1f} ms each)")
    lines.append(timing)
    return "\n".join(lines)


def _shade(ax, params):
    t0, t1 = params.force_window
    if params.force_N:
        ax.axvspan(t0, t1, color="tab:red", alpha=0.07, lw=0)
    for p in params.pushes():
        ax.axvline(p.time, color="tab:purple", lw=0.8, ls=":")


def plot_fig14(run, path: Path, title: str) -> None:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    t, dcm = run.logs["dcm"]
    _, dcm_d = run.logs["dcm_desired"]
    _, ecmp = run.logs["ecmp_feasible"]
    _, ecmp_d = run.logs["ecmp_desired"]
    _, ecmp_c = run.logs["ecmp_command"]
    keep = t > 0.0
    t, dcm, dcm_d, ecmp, ecmp_d, ecmp_c = (a[keep] for a in (t, dcm, dcm_d, ecmp, ecmp_d, ecmp_c))
    fig, axes = plt.subplots(2, 3, figsize=(14, 7), sharex=True)
    for j, axis in enumerate("xyz"):
        ax = axes[0, j]
        ax.plot(t, dcm_d[:, j], color="k", lw=1.2, label="desired DCM")
        ax.plot(t, dcm[:, j], color="tab:blue", lw=1.2, label="real DCM")
        ax.set_ylabel(f"DCM {axis} [m]")
        ax = axes[1, j]
        ax.plot(t, ecmp_d[:, j], color="k", lw=1.2, label="desired eCMP (point foot)")
        ax.plot(t, ecmp[:, j], color="tab:pink", lw=1.2, label="real eCMP (projected, 55)")
        ax.plot(t, ecmp_c[:, j], color="tab:pink", lw=0.6, ls="--", alpha=0.6, label="commanded eCMP (32)")
        ax.set_ylabel(f"eCMP {axis} [m]")
        ax.set_xlabel("t [s]")
        for a in axes[:, j]:
            _shade(a, run.params)
            a.grid(True, alpha=0.3)
    axes[0, 0].legend(loc="best", fontsize=8)
    axes[1, 0].legend(loc="best", fontsize=8)
    lo = np.nanmin(ecmp_d, axis=0) - 0.6
    hi = np.nanmax(ecmp_d, axis=0) + 0.6
    for j in range(3):
        axes[1, j].set_ylim(lo[j], hi[j])
    fig.suptitle(f"Fig. 14 (PIP): desired vs real DCM (top) and eCMP (bottom) -- {title}\n"
                 "red band: unknown lateral force; dotted: pushes")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def plot_fig15(runs: dict, path: Path) -> None:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig = plt.figure(figsize=(13, 5.2 * len(runs)))
    for n, (title, run) in enumerate(runs.items()):
        ax = fig.add_subplot(len(runs), 1, n + 1, projection="3d")
        x0, x1, y0, y1, _ = run.terrain.mesh_extent
        X, Y = np.meshgrid(np.linspace(max(x0, -0.5), min(x1, run.planned.steps[-1].position[0] + 0.8), 80),
                           np.linspace(-0.9, 0.9, 25))
        ax.plot_surface(X, Y, run.terrain.height(X, Y), color="0.75", alpha=0.35, lw=0, rstride=1, cstride=1)
        t, state = run.logs["state"]
        _, dcm = run.logs["dcm"]
        keep = t > 0.0
        ax.plot(*state[keep, :3].T, color="tab:green", lw=1.5, label="CoM")
        ax.plot(*dcm[keep].T, color="tab:blue", lw=0.8, alpha=0.7, label="DCM")
        planned = np.array([f.position for f in run.planned.steps])
        walked = np.array([f.position for f in run.walked.steps[:run.summary["steps_taken"]]]).reshape(-1, 3)
        ax.scatter(*planned.T, color="k", s=14, label="preplanned footholds")
        if len(walked):
            ax.scatter(*walked.T, color="tab:red", s=18, label="actual footholds")
        # disturbances: red lines = the unknown force (every 0.1 s), purple = pushes
        p = run.params
        for w in run.walk.force_windows:
            for tt in np.arange(w.t_start, min(w.t_end, t[-1]), 0.1):
                i = np.searchsorted(t, tt)
                c = state[i, :3]
                ax.plot(*np.array([c, c + 0.006 * np.asarray(w.force)]).T, color="tab:red", lw=0.8)
        for push in run.walk.pushes:
            if push.time <= t[-1]:
                i = np.searchsorted(t, push.time)
                c = state[i, :3]
                ax.plot(*np.array([c, c + 0.4 * np.asarray(push.delta_velocity)]).T, color="tab:purple", lw=2.5)
        ax.set_xlim(X.min(), X.max())
        ax.set_ylim(Y.min(), Y.max())
        ax.set_zlim(-0.2, 1.6)
        ax.set_xlabel("x [m]")
        ax.set_ylabel("y [m]", labelpad=8)
        ax.set_zlabel("z [m]")
        ax.set_yticks([-0.8, 0.0, 0.8])
        ax.set_title(title + (f" (fell at {run.fall_time:.2f} s)" if run.fall_time else ""))
        ax.view_init(elev=24, azim=-70)
        ax.set_box_aspect((np.ptp(X), 1.5 * np.ptp(Y), 2.0), zoom=1.3)
        ax.legend(loc="upper left", fontsize=8)
    fig.suptitle("Fig. 15 (PIP): path, footholds and terrain; red: unknown lateral force, purple: pushes")
    fig.subplots_adjust(left=0.0, right=1.0, bottom=0.02, top=0.94, hspace=0.05)
    fig.savefig(path, dpi=110)
    plt.close(fig)


def gain_study(params: PipScenarioParams, gains, out: Path | None) -> dict:
    """Scenario and sweeps for several DCM gains (slow: two sweeps per gain)."""
    rows = {}
    for k in gains:
        p = params.replace(k_xi=k)
        run = simulate_pip(p).summary
        sweeps = run_pip_sweeps(p, jobs=2, force_resolution=4.0, push_resolution=0.05)
        rows[str(k)] = {"scenario": {key: run[key] for key in KEYS + ("max_foothold_error", "max_leg_length",
                                                                       "max_leg_force_over_weight")},
                        "max_lateral_force_survived_N": sweeps["lateral_force"]["value"],
                        "max_lateral_push_survived_mps": sweeps["lateral_push"]["value"]}
        print(f"k_xi = {k:g}: {json.dumps(rows[str(k)])}", flush=True)
    if out:
        (out / "pip_gain_study.json").write_text(json.dumps(rows, indent=2))
    return rows


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--out", type=Path, help="folder for pip_summary.json, pip_sweeps.json and the figures")
    parser.add_argument("--record", type=Path, help="Meshcat HTML recording of the walk with step adjustment")
    parser.add_argument("--record-without", type=Path, help="Meshcat HTML recording of the walk without it")
    parser.add_argument("--k-xi", type=float, default=DEFAULT_K_XI, help=f"DCM gain [1/s] (default {DEFAULT_K_XI:g})")
    parser.add_argument("--n-steps", type=int, default=24, help="steps in the plan (default 24: 12 s)")
    parser.add_argument("--replan-tolerance", type=float, default=0.01,
                        help="re-plan when the DCM leaves the prediction by this much [m]; inf: once per step")
    parser.add_argument("--max-step-reach", type=float, default=None,
                        help="keep adjusted footholds within this distance of the predicted CoM [m] "
                             "(not in the paper; default: unconstrained)")
    parser.add_argument("--no-sweep", action="store_true", help="skip the robustness sweeps")
    parser.add_argument("--jobs", type=int, default=2, help="processes for the sweeps (default 2)")
    parser.add_argument("--gain-study", type=str, default=None,
                        help="comma-separated gains: scenario + sweeps for each (slow)")
    args = parser.parse_args(argv)
    params = PipScenarioParams(k_xi=args.k_xi, n_steps=args.n_steps, replan_tolerance=args.replan_tolerance,
                               max_step_reach=args.max_step_reach)
    if args.out:
        args.out.mkdir(parents=True, exist_ok=True)
    if args.gain_study:
        gain_study(params, [float(g) for g in args.gain_study.split(",")], args.out)
        return 0

    print(f"PIP walk (Section VIII-A): m = {params.mass:g} kg, delta_z_vrp = {params.delta_z_vrp:g} m, "
          f"t_step = {params.t_step:g} s, k_xi = {params.k_xi:g} /s, {params.n_steps} steps of "
          f"{params.step_length:g} m; force {params.force_N:g} N in [{params.force_window[0]:g}, "
          f"{params.force_window[1]:g}] s, pushes {[(p.time, p.delta_velocity) for p in params.pushes()]}")
    runs = {}
    for name, flag in (("with_step_adjustment", True), ("without_step_adjustment", False)):
        runs[name] = simulate_pip(params.replace(step_adjustment=flag))
        print(format_run(name, runs[name].summary), flush=True)
    sweeps = None
    if not args.no_sweep:
        start = time.perf_counter()
        print(f"sweeps (step adjustment on; {args.jobs} process(es)) ...", flush=True)
        sweeps = run_pip_sweeps(params, jobs=args.jobs, log=lambda m: print(m, flush=True))
        for key, unit in (("lateral_force", "N"), ("lateral_push", "m/s")):
            r = sweeps[key]
            tested = ", ".join(f"{v:.4g}{'' if ok else ' (fell)'}" for v, ok in r["tested"])
            bound = "" if r["bounded"] else " (the sweep's upper end: survived)"
            print(f"  max {key} survived: {r['value']} {unit}{bound}; first fall at {r.get('first_fall')}; "
                  f"tested: {tested}")
        print(f"  sweeps took {time.perf_counter() - start:.1f} s")
    summary = comparison_summary(runs["with_step_adjustment"].summary, runs["without_step_adjustment"].summary,
                                 sweeps)
    print("max_lateral_force_survived_N =", summary["max_lateral_force_survived_N"])
    print("max_lateral_push_survived_mps =", summary["max_lateral_push_survived_mps"])
    if args.out:
        (args.out / "pip_summary.json").write_text(json.dumps(summary, indent=2))
        if sweeps:
            (args.out / "pip_sweeps.json").write_text(json.dumps(sweeps, indent=2))
        plot_fig14(runs["with_step_adjustment"], args.out / "fig14_with_step_adjustment.png", "with step adjustment")
        plot_fig14(runs["without_step_adjustment"], args.out / "fig14_without_step_adjustment.png",
                   "without step adjustment")
        plot_fig15({"with step adjustment": runs["with_step_adjustment"],
                    "without step adjustment": runs["without_step_adjustment"]}, args.out / "fig15.png")
        for name in ("pip_summary.json", "fig14_with_step_adjustment.png", "fig14_without_step_adjustment.png",
                     "fig15.png") + (("pip_sweeps.json",) if sweeps else ()):
            print(f"wrote {args.out / name}")
    from dcm_drake.visualization.pip_meshcat import record_pip_html

    for target, name in ((args.record, "with_step_adjustment"), (args.record_without, "without_step_adjustment")):
        if target:
            record_pip_html(runs[name], target)
            print(f"wrote {target} ({target.stat().st_size / 1e6:.1f} MB, self-contained)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
