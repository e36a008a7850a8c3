"""Fig. 9, Fig. 10 and the table of Section IV-D: the three generators compared.

The paper does not give every parameter of this example; the ones used here
(documented in README.md) reproduce its table to the printed digits.
"""

from __future__ import annotations

import math

import numpy as np

from dcm_drake.core.dcm import external_force_from_ecmp
from dcm_drake.core.dcm_trajectory import DcmTrajectory, plan_dcm_trajectory
from dcm_drake.core.footstep_plan import FootGeometry, FootstepPlan, straight_walk
from dcm_drake.core.walking_phases import support_switch_times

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


def fig9_plan() -> FootstepPlan:
    """Four 0.5 m steps, right foot first, width 0.2 m, t_step 0.8 s, t_DS 0.2 s,
    alpha 0.5, heel/toe eCMPs at the foot centre -/+ 0.075 m, IT 0.8 s."""
    return straight_walk(4, 0.5, 0.2, first_foot="right", t_step=0.8, t_ds=0.2, alpha_ds_ini=0.5,
                         alpha_ht=0.5, t_initial_transfer=0.8,
                         foot=FootGeometry(length=0.15, width=0.1, heel_ecmp_offset=-0.075,
                                           toe_ecmp_offset=0.075))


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
