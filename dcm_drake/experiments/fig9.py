"""Fig. 9, Fig. 10 and the table of Section IV-D: the three generators compared.

The paper does not give every parameter of this example; the ones used here
(documented in README.md) reproduce its table to the printed digits.
"""

from __future__ import annotations

import functools
import math
from pathlib import Path

import numpy as np
from matplotlib.patches import Rectangle

from dcm_drake.core.dcm import external_force_from_ecmp
from dcm_drake.core.dcm_trajectory import DcmTrajectory, plan_dcm_trajectory
from dcm_drake.core.footstep_plan import FootGeometry, FootstepPlan
from dcm_drake.core.walking_phases import support_switch_times
from dcm_drake.scenario.files import SCENARIO_DIR, load_scenario
from dcm_drake.scenario.setup import walk_setup
from dcm_drake.visualization.figures import subplots

MASS = 60.0
DELTA_Z_VRP = 0.8
G = 9.81
GENERATOR_NAMES = ("disc", "cds", "ht")
AFTER_FIRST_STEP = 1.5  # the first support switch: the table's maxima hold from here on
PAPER_TABLE = {  # as printed: F_ext,x,max [N], xi_dot_x,max [m/s], x_dot_com,max [m/s]
    "disc": {"F_ext_x_max": "190", "dcm_vel_x_max": "1.86", "com_vel_x_max": "0.98"},
    "cds": {"F_ext_x_max": "136", "dcm_vel_x_max": "1.31", "com_vel_x_max": "0.85"},
    "ht": {"F_ext_x_max": "90.2", "dcm_vel_x_max": "1.01", "com_vel_x_max": "0.76"},
}
METRICS = ("F_ext_x_max", "dcm_vel_x_max", "com_vel_x_max")


FIG9_SCENARIO = SCENARIO_DIR / "fig9.yaml"
"""The Fig. 9 plan, written once: the ``fig9`` scenario (``dcm-walk walk fig9``)."""

PAPER_FOOT = FootGeometry(length=0.15, width=0.1, heel_ecmp_offset=-0.075, toe_ecmp_offset=0.075)
"""The foot of the paper's table: 0.15 m long, heel/toe eCMPs at the centre -/+ 0.075 m (the
walking robot's is its own, 0.22 m)."""


@functools.lru_cache(maxsize=4)
def fig9_plan(foot: FootGeometry = PAPER_FOOT) -> FootstepPlan:
    """The plan of the ``fig9`` scenario (four 0.5 m steps, right foot first, width 0.2 m,
    t_step 0.8 s, t_DS 0.2 s, alpha 0.5, IT 0.8 s), built as ``dcm-walk walk fig9`` builds it,
    with ``foot`` (default: the paper's 0.15 m foot)."""
    return walk_setup(load_scenario(FIG9_SCENARIO)).plan.replace(foot=foot)


def fig9_trajectories(plan: FootstepPlan | None = None) -> dict[str, DcmTrajectory]:
    plan = fig9_plan() if plan is None else plan
    return {name: plan_dcm_trajectory(plan, name, delta_z_vrp=DELTA_Z_VRP, g=G, n_preview=None)
            for name in GENERATOR_NAMES}


def sample_grid(trajectories: dict[str, DcmTrajectory], dt: float = 1e-3, tail: float = 1.0) -> np.ndarray:
    """A 1 ms grid from 0 until ``tail`` seconds after the last DCM comes to rest."""
    end = max(t.walk_end_time for t in trajectories.values()) + tail
    return np.arange(int(math.ceil(end / dt)) + 1) / round(1.0 / dt)


def _metrics(tr: DcmTrajectory, times: np.ndarray, t_from: float) -> dict[str, float]:
    s = tr.sample(times[times >= t_from])
    f = external_force_from_ecmp(s["com"], s["ecmp"], MASS, tr.b)
    values = {"F_ext_x_max": np.abs(f[:, 0]).max(), "dcm_vel_x_max": np.abs(s["dcm_velocity"][:, 0]).max(),
              "com_vel_x_max": np.abs(s["com_velocity"][:, 0]).max()}
    # One-sided limits at every piece boundary (the VRP jumps of 'disc'); at the window's
    # start only the right-sided one belongs to the window.
    for t in tr.spline.breaks[1:-1]:
        if t < t_from:
            continue
        left, right = tr.one_sided_limits(float(t))
        for side in ((left, right) if t > t_from else (right,)):
            f = external_force_from_ecmp(side.com, side.ecmp, MASS, tr.b)
            values["F_ext_x_max"] = max(values["F_ext_x_max"], abs(f[0]))
            values["dcm_vel_x_max"] = max(values["dcm_vel_x_max"], abs(side.dcm_velocity[0]))
            values["com_vel_x_max"] = max(values["com_vel_x_max"], abs(side.com_velocity[0]))
    return {k: float(v) for k, v in values.items()}


def fig9_table(trajectories: dict[str, DcmTrajectory] | None = None) -> dict:
    """``{generator: {"whole": {...}, "after_first_step": {...}}}`` with :data:`METRICS`."""
    trajectories = fig9_trajectories() if trajectories is None else trajectories
    times = sample_grid(trajectories)
    return {name: {"whole": _metrics(tr, times, 0.0), "after_first_step": _metrics(tr, times, AFTER_FIRST_STEP)}
            for name, tr in trajectories.items()}


def fig9_samples(trajectories: dict[str, DcmTrajectory]) -> list[tuple]:
    """Rows ``t, generator, dcm xyz, dcm_vel xyz, vrp xyz, com xyz, com_vel xyz, f_ext xyz``."""
    times = sample_grid(trajectories)
    rows = []
    for name, tr in trajectories.items():
        s = tr.sample(times)
        f = external_force_from_ecmp(s["com"], s["ecmp"], MASS, tr.b)
        for i, t in enumerate(times):
            rows.append((t, name, *s["dcm"][i], *s["dcm_velocity"][i], *s["vrp"][i], *s["com"][i],
                         *s["com_velocity"][i], *f[i]))
    return rows


SAMPLE_COLUMNS = ("t,generator,dcm_x,dcm_y,dcm_z,dcm_vel_x,dcm_vel_y,dcm_vel_z,vrp_x,vrp_y,vrp_z,"
                  "com_x,com_y,com_z,com_vel_x,com_vel_y,com_vel_z,f_ext_x,f_ext_y,f_ext_z")


def switch_times() -> list[float]:
    return support_switch_times(fig9_plan())


# ---- the table and the figures ----------------------------------------------------------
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

    times = sample_grid(trajectories)
    fig, axes = subplots(4, 1, figsize=(8, 10), sharex=True)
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


def plot_fig10(trajectories, plan, path: Path) -> None:

    times = sample_grid(trajectories)
    fig, axes = subplots(3, 1, figsize=(8, 9), sharex=True)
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
