#!/usr/bin/env python3
"""Section VI (eqs. 33, 40, 43, 45-52), Figs. 11 and 12 from Drake's Linearize and Simulator.

    python diagrams/robustness.py --out out/robustness [--k-xi 2 --k-xi 5] [--fig11-k-xi 3]

prints Drake (linearized / simulated) against the closed forms for every k_xi, and with
--out writes robustness.json, fig11.png (eigenvalues over k_f, critical k_f over k_xi)
and fig12.png (eigenvalues over d_m in the complex plane).
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import numpy as np

from dcm_drake.core import robustness as closed
from dcm_drake.experiments.robustness import (B, K_XI_VALUES, MASS, fig11_sweep, fig12_sweep, format_table,
                                              robustness_report)


def plot_fig11(cases, k_xi: float, path: Path) -> None:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    case = next(c for c in cases if c.k_xi == k_xi)
    ks, ki = case.kf_crit_stab.value, case.kf_crit_imag.value
    dense = np.geomspace(0.2 * ks, 4.0 * ki, 800)
    exact = np.array([np.roots(closed.force_lag_characteristic_polynomial(k_xi, B, k)) for k in dense])
    coarse = np.geomspace(0.2 * ks, 4.0 * ki, 45)
    lin = fig11_sweep(k_xi, coarse)
    fig, axes = plt.subplots(1, 3, figsize=(15, 4.6))
    for ax, part, label in ((axes[0], np.real, "Re(lambda) [1/s]"), (axes[1], np.imag, "Im(lambda) [1/s]")):
        ax.plot(np.repeat(dense, 3), part(exact).ravel(), ".", ms=1.2, color="tab:blue",
                label="roots of p(s), closed form")
        ax.plot(np.repeat(coarse, lin.shape[1]), part(lin).ravel(), "o", mfc="none", ms=5, color="k",
                label="Linearize (9 eigenvalues)")
        for v, f, name, c in ((ks, closed.kf_crit_stab(k_xi, B), "k_f,crit,stab", "tab:red"),
                              (ki, closed.kf_crit_imag(k_xi, B), "k_f,crit,imag", "tab:green")):
            ax.axvline(v, color=c, lw=1.5, label=f"{name} bisected {v:.4f}")
            ax.axvline(f, color="k", lw=0.8, ls=":", label=f"{name} formula")
        ax.axhline(0.0, color="0.5", lw=0.6)
        ax.set_xscale("log")
        ax.set_xlabel("k_f [1/s]")
        ax.set_ylabel(label)
        ax.grid(True, which="both", alpha=0.3)
    axes[0].set_ylim(max(axes[0].get_ylim()[0], -2.5 * max(k_xi, 1 / B)), axes[0].get_ylim()[1])
    axes[0].legend(fontsize=7, loc="lower left")
    axes[0].set_title(f"Fig. 11 left: real parts, k_xi = {k_xi:g} 1/s")
    axes[1].set_title("Fig. 11 mid: imaginary parts")
    grid = np.geomspace(0.1, 30.0, 600)
    grid = grid[np.abs(grid * B - 1.0) > 1e-9]
    ax = axes[2]
    ax.plot(grid, [closed.kf_crit_stab(k, B) for k in grid], color="tab:red", label="k_f,crit,stab (46)")
    ax.plot(grid, [closed.kf_crit_imag(k, B) for k in grid], color="tab:green", label="k_f,crit,imag (47)-(48)")
    ax.axhline(1.0 / B, color="tab:red", ls="--", lw=0.8, label="1/b (Remark 6)")
    ax.axvline(1.0 / B, color="0.5", ls=":", lw=0.8, label="k_xi = 1/b")
    kx = [c.k_xi for c in cases]
    ax.plot(kx, [c.kf_crit_stab.value for c in cases], "o", mfc="none", color="k", label="bisected on Linearize")
    ax.plot(kx, [c.kf_crit_imag.value for c in cases], "o", mfc="none", color="k")
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("k_xi [1/s]")
    ax.set_ylabel("critical k_f [1/s]")
    ax.set_title(f"Fig. 11 right: critical k_f (b = {B:.4f} s)")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def plot_fig12(cases, path: Path) -> None:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(8, 6))
    colors = plt.cm.viridis(np.linspace(0.0, 0.9, len(cases)))
    dense = np.linspace(-0.95, 1.0, 1200)
    for case, color in zip(cases, colors):
        k = case.k_xi
        dc = case.dm_crit_imag.value
        coarse = np.unique(np.concatenate([np.linspace(-0.9, 1.0, 20), [0.0, dc]]))
        a = (1 + dense) * (1 + k * B)
        root = np.lib.scimath.sqrt(a * a - 4 * k * B * (1 + dense))
        for branch in (-(a + root) / (2 * B), -(a - root) / (2 * B)):  # eq. (51), continuous branches
            ax.plot(branch.real, branch.imag, color=color, lw=1.2)
        lin = fig12_sweep(k, coarse)
        ax.plot(lin.real.ravel(), lin.imag.ravel(), "o", mfc="none", ms=4, color=color)
        nominal = closed.mass_error_eigenvalues(k, B, 0.0)
        ax.plot(nominal.real, nominal.imag, "*", ms=11, color=color, mec="k",
                label=f"k_xi = {k:g}: d_m,crit = {dc:.4f}")
        double = closed.mass_error_eigenvalues(k, B, dc)
        ax.plot(double.real, double.imag, "D", ms=5, color=color, mec="k")
    ax.plot([], [], "k-", label="(51), d_m in [-0.95, 1]")
    ax.plot([], [], "ko", mfc="none", label="Linearize")
    ax.plot([], [], "k*", label="d_m = 0 (nominal)")
    ax.plot([], [], "kD", label="d_m = d_m,crit,imag (52), bisected")
    ax.axhline(0.0, color="0.5", lw=0.6)
    ax.axvline(0.0, color="0.5", lw=0.6)
    ax.set_xlabel("Re(lambda) [1/s]")
    ax.set_ylabel("Im(lambda) [1/s]")
    ax.set_title(f"Fig. 12: eigenvalues of (50) over the mass error d_m (b = {B:.4f} s)")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=7, loc="upper left")
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--out", type=Path, help="folder for robustness.json, fig11.png, fig12.png")
    parser.add_argument("--k-xi", type=float, action="append", dest="k_xi",
                        help=f"DCM gain [1/s] (repeatable; default {' '.join(f'{k:g}' for k in K_XI_VALUES)})")
    parser.add_argument("--fig11-k-xi", type=float, default=None,
                        help="the gain of Fig. 11 left/mid (default 3 if given, else the first)")
    args = parser.parse_args(argv)
    gains = tuple(args.k_xi) if args.k_xi else K_XI_VALUES
    t0 = time.perf_counter()
    report, cases = robustness_report(gains)
    print(format_table(cases))
    print(f"computed in {time.perf_counter() - t0:.1f} s")
    if args.out:
        args.out.mkdir(parents=True, exist_ok=True)
        (args.out / "robustness.json").write_text(json.dumps(report, indent=2))
        fig11_k = args.fig11_k_xi if args.fig11_k_xi is not None else (3.0 if 3.0 in gains else gains[0])
        if fig11_k not in gains:
            parser.error(f"--fig11-k-xi {fig11_k:g} must be one of the --k-xi gains")
        plot_fig11(cases, fig11_k, args.out / "fig11.png")
        plot_fig12(cases, args.out / "fig12.png")
        for name in ("robustness.json", "fig11.png", "fig12.png"):
            print(f"wrote {args.out / name}")
        print(f"total {time.perf_counter() - t0:.1f} s (m = {MASS} kg)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
