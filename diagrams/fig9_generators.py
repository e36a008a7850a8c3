#!/usr/bin/env python3
"""Fig. 9, Fig. 10 and the table of Section IV-D: discontinuous, CDS and HT generators.

    python diagrams/fig9_generators.py --out out/fig9

prints the table (absolute and % of 'disc') for the whole walk and for t >= 1.5 s,
and with --out writes fig9_table.json, fig9_samples.csv, fig9.png and fig10.png.
"""

from __future__ import annotations

import argparse
import csv
import json
import sys
from pathlib import Path

import numpy as np

from dcm_drake.experiments.fig9 import (AFTER_FIRST_STEP, GENERATOR_NAMES, MASS, METRICS, PAPER_TABLE,
                                        SAMPLE_COLUMNS, fig9_plan, fig9_samples, fig9_table,
                                        fig9_trajectories, sample_grid)

LABELS = {"disc": "discontinuous", "cds": "continuous DS", "ht": "heel-to-toe"}
STYLES = {"disc": dict(color="tab:red", ls="--"), "cds": dict(color="tab:green", ls="-."),
          "ht": dict(color="tab:blue", ls="-")}


def format_table(table: dict) -> str:
    lines = []
    for window, title in (("whole", "whole walk (t >= 0)"),
                          ("after_first_step", f"after the first step (t >= {AFTER_FIRST_STEP} s)")):
        lines.append(f"Section IV-D table, {title}:")
        lines.append(f"  {'generator':<14}{'F_ext,x,max [N]':>22}{'xi_dot_x,max [m/s]':>24}{'x_dot_com,max [m/s]':>24}")
        for name in GENERATOR_NAMES:
            cells = []
            for key in METRICS:
                v = table[name][window][key]
                pct = 100.0 * v / table["disc"][window][key]
                cells.append(f"{v:10.3f} ({pct:5.1f}%)")
            lines.append(f"  {LABELS[name]:<14}" + "".join(f"{c:>24}" for c in cells))
        if window == "after_first_step":
            lines.append("  paper:        " + "   ".join(
                f"{n}: " + " / ".join(PAPER_TABLE[n][k] for k in METRICS) for n in GENERATOR_NAMES))
    return "\n".join(lines)


def plot_fig9(trajectories, path: Path) -> None:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from dcm_drake.core.dcm import external_force_from_ecmp

    times = sample_grid(trajectories)
    fig, axes = plt.subplots(4, 1, figsize=(8, 10), sharex=True)
    for name, tr in trajectories.items():
        s = tr.sample(times)
        f = external_force_from_ecmp(s["com"], s["ecmp"], MASS, tr.b)
        kw = dict(STYLES[name], label=LABELS[name])
        axes[0].plot(times, s["dcm"][:, 0], **kw)
        axes[1].plot(times, s["vrp"][:, 0], **kw)
        axes[2].plot(times, s["com"][:, 0], **kw)
        axes[3].plot(times, f[:, 0], **kw)
    for ax, label in zip(axes, ["DCM x [m]", "VRP x [m]", "CoM x [m]", "F_ext,x [N]"]):
        ax.set_ylabel(label)
        ax.grid(True, alpha=0.3)
    axes[0].legend(loc="upper left")
    axes[-1].set_xlabel("t [s]")
    fig.suptitle("Fig. 9: discontinuous, CDS and HT DCM generators (t_step 0.8 s, t_DS 0.2 s, 0.5 m steps)")
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def plot_fig10(trajectories, plan, path: Path) -> None:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.patches import Rectangle

    times = sample_grid(trajectories)
    fig, axes = plt.subplots(3, 1, figsize=(8, 9), sharex=True)
    feet = [plan.initial_left, plan.initial_right, *plan.steps]
    for ax, name in zip(axes, GENERATOR_NAMES):
        s = trajectories[name].sample(times)
        for f in feet:
            L, W = plan.foot.length, plan.foot.width
            ax.add_patch(Rectangle((f.position[0] - L / 2, f.position[1] - W / 2), L, W, fill=False,
                                   ec="0.4", lw=1))
        ax.plot(s["vrp"][:, 0], s["vrp"][:, 1], color="m", lw=1.5, label="VRP")
        ax.plot(s["dcm"][:, 0], s["dcm"][:, 1], color="b", lw=1.5, label="DCM")
        ax.plot(s["com"][:, 0], s["com"][:, 1], color="g", lw=1.5, label="CoM")
        ax.set_title(LABELS[name])
        ax.set_ylabel("y [m]")
        ax.set_aspect("equal")
        ax.grid(True, alpha=0.3)
    axes[0].legend(loc="upper left", ncol=3)
    axes[-1].set_xlabel("x [m]")
    fig.suptitle("Fig. 10: top view of VRP, DCM and CoM references")
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--out", type=Path, help="folder for fig9_table.json, fig9_samples.csv, fig9.png, fig10.png")
    args = parser.parse_args(argv)
    plan = fig9_plan()
    trajectories = fig9_trajectories(plan)
    table = fig9_table(trajectories)
    print(format_table(table))
    if args.out:
        args.out.mkdir(parents=True, exist_ok=True)
        (args.out / "fig9_table.json").write_text(json.dumps(table, indent=2))
        with open(args.out / "fig9_samples.csv", "w", newline="") as fh:
            writer = csv.writer(fh)
            writer.writerow(SAMPLE_COLUMNS.split(","))
            for row in fig9_samples(trajectories):
                writer.writerow([f"{row[0]:.3f}", row[1], *(f"{v:.9g}" for v in row[2:])])
        plot_fig9(trajectories, args.out / "fig9.png")
        plot_fig10(trajectories, plan, args.out / "fig10.png")
        for name in ("fig9_table.json", "fig9_samples.csv", "fig9.png", "fig10.png"):
            print(f"wrote {args.out / name}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
