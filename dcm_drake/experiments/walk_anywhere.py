"""Walking anywhere: goal-pose and velocity walks on the humanoid, and what they achieved.

:func:`final_stance_error` compares where the soles stand at the end of a walk with the
goal stance; :func:`pelvis_track` and :func:`mean_body_velocity` measure the pelvis's
average velocity in its own heading frame (forward, sideways, yaw rate), the quantity a
velocity command asks for.
"""

from __future__ import annotations

import math

import numpy as np

from dcm_drake.core.footstep_plan import FootstepPlan, Side


def sole_poses(walk, q: np.ndarray) -> dict[Side, tuple[np.ndarray, float]]:
    """``{side: (sole centre (3,), yaw)}`` of both feet at positions ``q``."""
    plant = walk.control_plant
    ctx = plant.CreateDefaultContext()
    plant.SetPositions(ctx, q)
    out = {}
    for side, foot in ((Side.LEFT, walk.control_model.left_foot), (Side.RIGHT, walk.control_model.right_foot)):
        X = foot.sole_frame.CalcPoseInWorld(ctx)
        R = X.rotation().matrix()
        out[side] = (X.translation().copy(), math.atan2(R[1, 0], R[0, 0]))
    return out


def final_stance(plan: FootstepPlan):
    """The plan's last left and right footholds."""
    feet = {plan.initial_left.side: plan.initial_left, plan.initial_right.side: plan.initial_right}
    for f in plan.steps:
        feet[f.side] = f
    return feet[Side.LEFT], feet[Side.RIGHT]


def final_stance_error(walk, logs, plan: FootstepPlan | None = None) -> tuple[float, float]:
    """``(position error [m], yaw error [rad])``: the largest over both feet, between the soles
    at the last logged state and the plan's final stance (``plan``: default the walk's)."""
    plan = walk.plan if plan is None else plan
    _, x = logs["state"]
    poses = sole_poses(walk, x[-1, :walk.control_model.nq])
    position, yaw = 0.0, 0.0
    for f in final_stance(plan):
        p, psi = poses[f.side]
        position = max(position, float(np.linalg.norm(p[:2] - f.position[:2])))
        yaw = max(yaw, abs(math.remainder(psi - f.yaw, 2 * math.pi)))
    return position, yaw


def pelvis_track(walk, logs, stride: int = 10):
    """``t, x, y, yaw`` (yaw unwrapped) of the pelvis, every ``stride``-th logged tick."""
    t, state = logs["state"]
    nq = walk.control_model.nq
    plant, body = walk.control_plant, walk.control_model.pelvis_body
    ctx = plant.CreateDefaultContext()
    idx = np.arange(0, len(t), stride)
    out = np.zeros((len(idx), 3))
    for j, i in enumerate(idx):
        plant.SetPositions(ctx, state[i, :nq])
        X = body.EvalPoseInWorld(ctx)
        R = X.rotation().matrix()
        out[j] = (X.translation()[0], X.translation()[1], math.atan2(R[1, 0], R[0, 0]))
    out[:, 2] = np.unwrap(out[:, 2])
    return t[idx], out[:, 0], out[:, 1], out[:, 2]


def mean_body_velocity(track, t0: float, t1: float) -> np.ndarray:
    """Mean ``(vx, vy, yaw_rate)`` of the pelvis over ``[t0, t1]``, the translation taken in the
    pelvis's heading frame at each instant (so an arc's speed is its speed along the arc)."""
    t, x, y, yaw = track
    m = (t >= t0 - 1e-9) & (t <= t1 + 1e-9)
    t, x, y, yaw = t[m], x[m], y[m], yaw[m]
    dx, dy = np.diff(x), np.diff(y)
    mid = 0.5 * (yaw[1:] + yaw[:-1])
    c, s = np.cos(mid), np.sin(mid)
    T = t[-1] - t[0]
    return np.array([np.sum(c * dx + s * dy) / T, np.sum(-s * dx + c * dy) / T, (yaw[-1] - yaw[0]) / T])


def touchdown_times(logs) -> list[float]:
    """The times of the touchdowns, in order (ends of single supports)."""
    from dcm_drake.experiments.walk import touchdowns

    t, _ = logs["phase"]
    return [float(t[i]) for _, i in touchdowns(logs)]
