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


# ---- live steering --------------------------------------------------------------------------------
def stance_plan(start=(0.0, 0.0, 0.0), step_width: float = 0.19, **timing) -> FootstepPlan:
    """A plan that only gives the initial stance at ``start`` (its one step puts the right foot
    where it stands): what a steered walk's diagram is built from."""
    from dcm_drake.core.footstep_planner import stance_feet

    left, right = stance_feet(start, step_width)
    return FootstepPlan(left, right, (right,), (0.8,), **timing)


def run_steering(*, duration: float | None = 15.0, meshcat=None, script=(), settings=None, robot=None,
                 options=None, record=None, realtime_rate: float = 0.0, progress: bool | None = None,
                 poll: float | None = None, on_poll=None):
    """A walk steered by the Meshcat sliders of :class:`~dcm_drake.systems.steering.VelocityCommandSliders`
    until ``duration`` [s] (None: until the stop button or Ctrl-C), the stop button, Ctrl-C or a fall.

    ``script``: ``(t, (vx, vy, yaw_rate))`` pairs; at simulated time ``t`` the sliders are set
    to the command with ``Meshcat.SetSliderValue`` (as a user moving them would). ``on_poll``:
    called as ``on_poll(t)`` between chunks of ``poll`` s (default: the fall check's period,
    :data:`~dcm_drake.experiments.walk.FALL_CHECK_PERIOD`). Returns a
    :class:`~dcm_drake.experiments.walk.WalkResult` whose summary (of the plan as it was
    finally extended) adds ``steered_steps``, ``stopped_by`` and ``commands``. A steered walk
    runs without step adjustment (``settings.step_adjustment`` is ignored): the steering
    source re-plans the steps itself and takes no adjustment requests.
    """
    import dataclasses
    import time

    from pydrake.geometry import Meshcat
    from pydrake.systems.analysis import Simulator
    from pydrake.systems.framework import EventStatus

    from dcm_drake.builders.humanoid_walk import WalkSettings, build_humanoid_walk
    from dcm_drake.core.steering import SteeringOptions
    from dcm_drake.errors import InvalidInputError
    from dcm_drake.experiments.walk import FALL_CHECK_PERIOD, FallMonitor, WalkResult, summarize
    from dcm_drake.systems.steering import SLIDERS, STOP_BUTTON, steering_diagram

    settings = WalkSettings() if settings is None else settings
    if settings.step_adjustment:  # the steering source re-plans itself (see the docstring)
        settings = dataclasses.replace(settings, step_adjustment=False)
    options = SteeringOptions() if options is None else options
    if duration is not None and not (math.isfinite(duration) and duration > 0):
        raise InvalidInputError("duration", "must be a finite number > 0 s (or none: until stopped)", duration)
    script = sorted((float(t), tuple(float(v) for v in c)) for t, c in script)
    for i, (t, c) in enumerate(script):
        if len(c) != 3 or not all(math.isfinite(v) for v in (t, *c)):
            raise InvalidInputError(f"script[{i}]", "must be (t, (vx, vy, yaw_rate)), finite", (t, c))
    meshcat = Meshcat() if meshcat is None else meshcat
    plan = stance_plan(step_width=options.step_width, **options.timing())
    source, sliders, steering = steering_diagram(meshcat, plan.initial_left, plan.initial_right, options,
                                                 settings.control_period)
    walk = build_humanoid_walk(plan, robot, settings, meshcat=meshcat, footstep_source=source)
    simulator = Simulator(walk.diagram)
    simulator.set_target_realtime_rate(realtime_rate)
    root = simulator.get_mutable_context()
    walk.set_initial_state(root)
    monitor = FallMonitor(walk)
    poll = FALL_CHECK_PERIOD if poll is None else float(poll)
    if record is not None:
        meshcat.StartRecording(set_visualizations_while_recording=False)
    simulator.Initialize()
    clicks0 = meshcat.GetButtonClicks(STOP_BUTTON)
    stopped_by, pending, applied = "duration", list(script), []
    wall0 = time.perf_counter()
    try:
        while True:
            t = root.get_time()
            while pending and pending[0][0] <= t + 1e-9:
                when, command = pending.pop(0)
                for name, value in zip(SLIDERS, command):
                    meshcat.SetSliderValue(name, value)
                applied.append((when, command))
            if duration is not None and t >= duration - 1e-9:
                break
            if meshcat.GetButtonClicks(STOP_BUTTON) > clicks0:
                stopped_by = "stop button"
                break
            target = t + poll if duration is None else min(duration, t + poll)
            simulator.AdvanceTo(target)
            if progress:
                print(f"\r  t = {root.get_time():6.2f} s", end="", flush=True)
            if on_poll is not None:
                on_poll(root.get_time())
            if monitor(root).severity() == EventStatus.Severity.kReachedTermination:
                stopped_by = "fall"
                break
    except KeyboardInterrupt:
        stopped_by = "Ctrl-C"
    if progress:
        print()
    wall = time.perf_counter() - wall0
    if record is not None:
        from dcm_drake.visualization.recording import save_recording
        save_recording(meshcat, record)
    final = steering.get_plan(steering.GetMyContextFromRoot(root))
    walked = dataclasses.replace(walk, plan=final if final is not None else plan)
    logs = walk.logs(root)
    summary = summarize(walked, logs, wall_time=wall, fall_time=monitor.time)
    summary.update(fall_time=monitor.time, fall_cause=monitor.cause, steered_steps=0 if final is None
                   else final.n_steps, stopped_by=stopped_by,
                   step_commands=[list(c) for c in steering.get_steering_state(
                       steering.GetMyContextFromRoot(root)).step_commands],
                   commands=[{"t": t, "velocity": list(c)} for t, c in applied])
    result = WalkResult(summary, logs, walked, monitor.time, monitor.cause)
    result.extra.update(sliders=sliders, steering=steering, simulator=simulator, meshcat=meshcat)
    return result


# ---- acceptance walks and the footholds figure ----------------------------------------------------
ACCEPTANCE_GOALS = ((2.0, 0.0, 0.0), (1.0, 1.0, math.pi / 2), (0.0, 0.0, math.pi), (-1.0, 0.5, 0.0), (0.0, 1.0, 0.0))
ACCEPTANCE_VELOCITIES = ((0.3, 0.0, 0.0), (0.0, 0.1, 0.0), (0.2, 0.0, 0.3))


def goal_walk(goal, **kwargs) -> dict:
    """Walk :func:`~dcm_drake.core.footstep_planner.walk_to` ``goal`` on the humanoid; the figures
    of the acceptance (final stance error against the goal stance, DCM error, QP failures)."""
    from dcm_drake.core.footstep_planner import walk_to
    from dcm_drake.experiments.walk import run_walk

    plan = walk_to(goal)
    result = run_walk(plan, progress=False, **kwargs)
    s = result.summary
    position, yaw = final_stance_error(result.walk, result.logs)
    return dict(goal=list(goal), steps=plan.n_steps, fell=s["fell"], steps_completed=s["steps_completed"],
                final_feet_error_m=position, final_feet_yaw_error_rad=yaw, dcm_error_rms=s["dcm_error_rms"],
                qp_failures=s["qp_failures"], foothold_error_max=s["foothold_error_max"],
                foothold_yaw_error_max=s["foothold_yaw_error_max"])


def command_walk(velocity, duration: float = 8.0, t_step: float = 0.8, **kwargs) -> dict:
    """Walk :func:`~dcm_drake.core.footstep_planner.velocity_walk` on the humanoid; the pelvis's
    mean heading-frame velocity between the touchdowns of the second and the last commanded step."""
    from dcm_drake.core.footstep_planner import velocity_walk
    from dcm_drake.experiments.walk import run_walk

    plan = velocity_walk(velocity, duration, t_step=t_step)
    result = run_walk(plan, progress=False, **kwargs)
    td = touchdown_times(result.logs)
    n = max(1, round(duration / t_step))
    mean = mean_body_velocity(pelvis_track(result.walk, result.logs), td[1], td[n - 1])
    return dict(velocity=list(velocity), steps=plan.n_steps, fell=result.summary["fell"],
                qp_failures=result.summary["qp_failures"], dcm_error_rms=result.summary["dcm_error_rms"],
                mean_pelvis_velocity=mean.tolist(), window_s=[td[1], td[n - 1]])


def plot_footholds(plans: dict, path, soles: dict | None = None) -> None:
    """Top view of each plan's footholds (``{title: FootstepPlan}``), numbered in order (blue
    left, red right; the initial stance hatched); ``soles``: ``{title: [(x, y, yaw, side)]}``
    where the soles landed, drawn as outlines."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.patches import Polygon

    from dcm_drake.core.footstep_planner import footprint
    from dcm_drake.core.footstep_plan import Foothold

    n = len(plans)
    fig, axes = plt.subplots(1, n, figsize=(4.2 * n, 4.4))
    axes = np.atleast_1d(axes)
    for ax, (title, plan) in zip(axes, plans.items()):
        for i, f in enumerate([plan.initial_left, plan.initial_right, *plan.steps]):
            color = "tab:blue" if f.side is Side.LEFT else "tab:red"
            corners = footprint(f, plan.foot)
            ax.add_patch(Polygon(corners, closed=True, facecolor=color, alpha=0.25 if i >= 2 else 0.12,
                                 edgecolor=color, hatch="//" if i < 2 else None, lw=0.8))
            if i >= 2:
                ax.annotate(str(i - 1), f.position[:2], ha="center", va="center", fontsize=7)
            toe = f.local_point((0.09, 0.0))
            ax.plot([f.position[0], toe[0]], [f.position[1], toe[1]], color=color, lw=0.8)
        for x, y, yaw, side in (soles or {}).get(title, ()):
            f = Foothold([x, y, 0.0], yaw, side)
            ax.add_patch(Polygon(footprint(f, plan.foot), closed=True, fill=False, edgecolor="k", lw=0.5, ls="--"))
        ax.set_aspect("equal")
        ax.autoscale_view()
        ax.margins(0.15)
        ax.grid(True, alpha=0.3)
        ax.set_title(title, fontsize=10)
        ax.set_xlabel("x [m]")
    axes[0].set_ylabel("y [m]")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
