"""The sensing sweep (``dcm-walk sweep sensing``): the humanoid on ``!Typical`` sensors with
the kinematics + IMU state estimator in the loop, over a grid of the sensors' delay and a
scale of every noise and bias: per cell, the straight walk of the push sweeps without a
push (success: no fall, every step, no QP failure) and with a 20 N s push on the torso in a
uniform direction during the single support of step 1 (success as in the push sweep:
:class:`~dcm_drake.experiments.sweeps.humanoid.HumanoidPushSweep`, the true DCM back within
its tolerance). ``sweep.json`` holds every run and the success table; ``sweep.png`` the
two tables as images; the largest delay and noise scale at which every walk succeeded."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from dcm_drake.core.sensing import typical_sensors
from dcm_drake.experiments.sweeps.common import _clock, _finish_result, _jsonable
from dcm_drake.experiments.sweeps.humanoid import HumanoidPushSweep
from dcm_drake.formats import strict_json
from dcm_drake.runtime.monte_carlo import run_monte_carlo
from dcm_drake.runtime.walk import run_walk
from dcm_drake.visualization.figures import subplots

#: The grid of the issue: the sensors' delay [s] and the noise scale (times !Typical).
DELAYS = (0.0, 0.002, 0.005, 0.01, 0.02)
NOISE_SCALES = (0.0, 1.0, 3.0, 10.0)
PUSH_IMPULSE = 20.0  # [N s]


@dataclass(frozen=True)
class SensingSweep(HumanoidPushSweep):
    """One cell of the sensing sweep: ``!Typical`` sensors with ``delay`` and ``noise_scale``,
    the state estimator in the loop; ``walk_only``: no push, the whole plan walked."""

    delay: float = 0.0
    noise_scale: float = 1.0
    walk_only: bool = False

    @property
    def label(self) -> str:
        kind = "walk" if self.walk_only else "push"
        return f"{kind}_delay_{1e3 * self.delay:g}ms_noise_{self.noise_scale:g}"

    def run(self, seed: int) -> dict:
        if not self.walk_only:
            return super().run(seed)
        clock = _clock()
        settings = self.settings(sensors=dataclasses.replace(self.sensors, seed=int(seed) % 2 ** 63))
        result = run_walk(self.plan(), settings, progress=False, settle=0.5)
        s = result.summary
        outcome = {"fell": s["fell"], "steps_completed": s["steps_completed"], "qp_failures": s["qp_failures"],
                   "dcm_error_rms": s["dcm_error_rms"],
                   "dcm_estimate_error_rms": s.get("estimation_error_rms", {}).get("dcm")}
        outcome["success"] = (not s["fell"] and s["steps_completed"] == self.n_steps and s["qp_failures"] == 0)
        return _finish_result({"seed": seed}, outcome, clock, float(result.logs["state"][0][-1]))


def sensing_scenarios(delays=DELAYS, noise_scales=NOISE_SCALES, *, step_adjustment: bool = True) -> list:
    """Every cell of the grid, the walk and the push variant of each."""
    out = []
    for d in delays:
        for n in noise_scales:
            sensors = typical_sensors(delay=float(d), noise_scale=float(n))
            for walk_only in (True, False):
                out.append(SensingSweep(sensors=sensors, estimator="kinematic_imu", delay=float(d),
                                        noise_scale=float(n), walk_only=walk_only, step_adjustment=step_adjustment,
                                        impulse_range=(PUSH_IMPULSE, PUSH_IMPULSE)))
    return out


def run_sensing_sweep(runs: int = 1, seed: int = 0, *, delays=DELAYS, noise_scales=NOISE_SCALES,
                      progress=None) -> dict:
    """The sweep's content (``sweep.json``): per cell and variant the success rate of
    ``runs`` runs (serial: the sensors' noise sources are seeded per run)."""
    cells = []
    for scenario in sensing_scenarios(delays, noise_scales):
        report = None if progress is None else (lambda d, n, r, s=scenario: progress(s.label, d, n, r))
        results = run_monte_carlo(scenario, runs, seed, backend="serial", progress=report)
        ok = [bool(r["outcome"].get("success")) for r in results]
        cells.append({"delay_s": scenario.delay, "noise_scale": scenario.noise_scale,
                      "variant": "walk" if scenario.walk_only else "push", "success_rate": float(np.mean(ok)),
                      "runs": results})
    table = {v: [[_rate(cells, v, d, n) for n in noise_scales] for d in delays] for v in ("walk", "push")}
    return _jsonable({"sweep": "sensing", "runs_per_cell": runs, "seed": seed, "delays_s": list(delays),
            "noise_scales": list(noise_scales), "push_impulse_Ns": PUSH_IMPULSE, "success_rate": table,
            "largest_walking": _largest(table["walk"], delays, noise_scales),
            "largest_recovering": _largest(table["push"], delays, noise_scales), "cells": cells})


def _rate(cells, variant, delay, noise) -> float:
    (c,) = [c for c in cells if c["variant"] == variant and c["delay_s"] == delay and c["noise_scale"] == noise]
    return c["success_rate"]


def _largest(table, delays, noise_scales) -> dict:
    """The largest delay at which every run walked at the nominal (!Typical) noise, and the
    largest noise scale at which every run walked without delay (null: none)."""
    t = np.array(table)
    ok_delays, ok_noise = [], []
    if 1.0 in noise_scales:  # (null when the grid has no nominal noise or no zero delay)
        j1 = list(noise_scales).index(1.0)
        ok_delays = [d for i, d in enumerate(delays) if t[i, j1] == 1.0]
    if 0.0 in delays:
        i0 = list(delays).index(0.0)
        ok_noise = [n for j, n in enumerate(noise_scales) if t[i0, j] == 1.0]
    return {"delay_s_at_typical_noise": max(ok_delays) if ok_delays else None,
            "noise_scale_without_delay": max(ok_noise) if ok_noise else None}


def format_sensing(sweep: dict) -> str:
    lines = []
    for variant, title in (("walk", "walk"), ("push", f"{sweep['push_impulse_Ns']:g} N s push")):
        lines.append(f"success rate, {title} ({sweep['runs_per_cell']} run(s) per cell): rows delay, columns noise scale")
        lines.append("  delay [ms] " + "".join(f"{n:>8g}" for n in sweep["noise_scales"]))
        for d, row in zip(sweep["delays_s"], sweep["success_rate"][variant]):
            lines.append(f"  {1e3 * d:10g} " + "".join(f"{r:8.2f}" for r in row))
    w = sweep["largest_walking"]
    lines.append(f"largest delay that walks at !Typical noise: {w['delay_s_at_typical_noise']} s; largest noise "
                 f"scale that walks without delay: {w['noise_scale_without_delay']}")
    return "\n".join(lines)


def write_sensing_sweep(sweep: dict, folder: Path) -> list[Path]:
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    json_path = folder / "sweep.json"
    strict_json.write_json(json_path, _jsonable(sweep), indent=1)
    fig, axes = subplots(1, 2, figsize=(11, 4.2))
    for ax, variant in zip(axes, ("walk", "push")):
        t = np.array(sweep["success_rate"][variant])
        ax.imshow(t, vmin=0.0, vmax=1.0, cmap="RdYlGn", origin="lower", aspect="auto")
        ax.set_xticks(range(len(sweep["noise_scales"])), [f"{n:g}" for n in sweep["noise_scales"]])
        ax.set_yticks(range(len(sweep["delays_s"])), [f"{1e3 * d:g}" for d in sweep["delays_s"]])
        for i in range(t.shape[0]):
            for j in range(t.shape[1]):
                ax.text(j, i, f"{t[i, j]:.2f}", ha="center", va="center")
        ax.set_xlabel("noise scale (x !Typical)")
        ax.set_ylabel("sensor delay [ms]")
        ax.set_title("walk" if variant == "walk" else f"{sweep['push_impulse_Ns']:g} N s push")
    fig.suptitle("Success rate on simulated sensors with the state estimator in the loop")
    fig.tight_layout()
    png = folder / "sweep.png"
    fig.savefig(png, dpi=110)
    return [json_path, png]
