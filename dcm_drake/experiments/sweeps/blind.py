"""The blind-walk sweep (``dcm-walk sweep blind``, issue 22): the controller knows flat ground
(``terrain_map: !FlatGround {}``), the world does not match it. Per cell of the grid the
shipped scenario ``blind_step_down`` (10 x 0.3 m, CDS, step adjustment on) walks

- on an unseen ``!Step {edge_x: 1.05, height: h}`` (up for ``h > 0``, down for ``h < 0``;
  the edge between the footholds at 0.9 and 1.2 m), one run per height, or
- on an unseen ``!BlockField {height_range: r, seed: s}`` (blocks uniform in ``+/- r``), one
  run per seed ``0 .. n_seeds - 1``,

each with ``controller.touchdown_detection`` true (contact-driven single supports) and false
(timed, today's baseline). A run is exactly ``dcm-walk walk blind_step_down --set ...`` with
its ``set`` overrides (each run records them). It *walked* when it did not fall, completed
every step and did not stop in double support. Each run reports walked / fell, the fall time
and cause, QP failures, the DCM error rms / max, the touchdown keys and the largest one-tick
foot-force change as a fraction of the robot's weight; the table the success rate per
(world, height) and detection. ``sweep.json`` (strict JSON) is rewritten after every run, and
runs already in it (same overrides) are not run again: an interrupted sweep resumes.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from dcm_drake.errors import InvalidInputError, require_finite
from dcm_drake.experiments.sweeps.common import _clock, _jsonable, _since
from dcm_drake.formats import strict_json
from dcm_drake.scenario.files import load_scenario, shipped_scenarios
from dcm_drake.scenario.setup import walk_setup
from dcm_drake.scenario.yaml_io import parse_override
from dcm_drake.visualization.figures import subplots

SCENARIO = "blind_step_down"
#: The grid of the issue [m]: unseen step heights (down and up) and block-field height ranges.
STEP_HEIGHTS = (-0.12, -0.10, -0.08, -0.05, -0.03, 0.02, 0.04, 0.05, 0.06)
BLOCK_RANGES = (0.02, 0.03, 0.04, 0.05)
N_SEEDS = 10
STEP_EDGE_X = 1.05
HEIGHT_MAX = 0.30  # [m] larger steps or blocks than the leg can reach are no question for this sweep
N_SEEDS_MAX = 1000
DETECTION_CHOICES = {"on": (True,), "off": (False,), "both": (True, False)}
RUN_KEYS = ("fell", "steps_completed", "qp_failures", "dcm_error_rms", "dcm_error_max", "foothold_error_max",
            "final_position_error", "max_foot_force_jump_N", "steps_adjusted", "early_touchdowns",
            "late_touchdowns", "max_touchdown_height_error", "max_touchdown_time_error", "stopped_in_double_support")


@dataclass(frozen=True)
class BlindRun:
    """One run of the sweep: ``kind`` ``"step"`` (``value``: the step height) or ``"blocks"``
    (``value``: the height range, ``seed`` the field's seed), ``touchdown_detection``,
    ``n_steps`` steps of the scenario's plan."""

    kind: str
    value: float
    touchdown_detection: bool
    seed: int | None = None
    n_steps: int = 10

    def overrides(self) -> list[str]:
        """The ``--set`` arguments of ``dcm-walk walk blind_step_down`` that make this run."""
        if self.kind == "step":
            terrain = f"terrain=!Step {{edge_x: {STEP_EDGE_X:g}, height: {self.value:g}}}"
        else:
            terrain = f"terrain=!BlockField {{height_range: {self.value:g}, seed: {self.seed}}}"
        return [terrain, f"controller.touchdown_detection={'true' if self.touchdown_detection else 'false'}",
                f"plan.n_steps={self.n_steps}"]

    @property
    def label(self) -> str:
        what = f"step {100 * self.value:+g} cm" if self.kind == "step" else \
            f"blocks +/-{100 * self.value:g} cm seed {self.seed}"
        return f"{what}, detection {'on' if self.touchdown_detection else 'off'}"

    def run(self) -> dict:
        clock = _clock()
        scenario = load_scenario(shipped_scenarios()[SCENARIO], [parse_override(s) for s in self.overrides()],
                                 where=f"sweep blind ({self.label})")
        setup = walk_setup(scenario)
        result = setup.run(progress=False)
        s = result.summary
        weight = result.walk.mass * setup.settings.gravity
        outcome = {k: s[k] for k in RUN_KEYS}
        outcome.update(walked=bool(not s["fell"] and s["steps_completed"] == self.n_steps
                                   and not s["stopped_in_double_support"]),
                       fall_time=result.fall_time, fall_cause=result.fall_cause,
                       force_jump_over_weight=float(s["max_foot_force_jump_N"]) / weight)
        wall, cpu = _since(clock)
        return _jsonable({"kind": self.kind, "value": self.value, "seed": self.seed,
                          "touchdown_detection": self.touchdown_detection, "n_steps": self.n_steps,
                          "set": self.overrides(), "outcome": outcome, "cpu_s": cpu, "wall_s": wall,
                          "simulated_s": float(result.logs["dcm"][0][-1]) if len(result.logs["dcm"][0]) else 0.0})


def check_grid(step_heights, block_ranges, n_seeds: int, n_steps: int) -> None:
    """Bad input, before anything runs (:class:`InvalidInputError` naming the option)."""
    for option, values in (("--step-heights", step_heights), ("--block-ranges", block_ranges)):
        for v in values:
            require_finite(option, v)
            if option == "--step-heights" and not (0 < abs(v) <= HEIGHT_MAX):
                raise InvalidInputError(option, f"each height must be nonzero with |h| <= {100 * HEIGHT_MAX:g} cm",
                                        100 * v)
            if option == "--block-ranges" and not (0 < v <= HEIGHT_MAX):
                raise InvalidInputError(option, f"each range must be in (0, {100 * HEIGHT_MAX:g}] cm", 100 * v)
    if not step_heights and not block_ranges:
        raise InvalidInputError("--step-heights", "and --block-ranges are both empty: nothing to run", "")
    if not isinstance(n_seeds, (int, np.integer)) or not 1 <= n_seeds <= N_SEEDS_MAX:
        raise InvalidInputError("--block-seeds", f"must be an integer in [1, {N_SEEDS_MAX}]", n_seeds)
    if not isinstance(n_steps, (int, np.integer)) or not 1 <= n_steps <= 10:
        raise InvalidInputError("--walk-steps", "must be an integer in [1, 10] (a block field has 10 columns)",
                                n_steps)
    if step_heights and n_steps < 4:
        raise InvalidInputError("--walk-steps", f"must be >= 4 with --step-heights: step 4 is the first beyond the "
                                f"step's edge at x = {STEP_EDGE_X:g} m", n_steps)


def blind_runs(step_heights=STEP_HEIGHTS, block_ranges=BLOCK_RANGES, n_seeds: int = N_SEEDS,
               detection: str = "both", n_steps: int = 10) -> list[BlindRun]:
    """Every run of the grid, in order: the steps, then the block fields seed by seed."""
    check_grid(step_heights, block_ranges, n_seeds, n_steps)
    runs = []
    for td in DETECTION_CHOICES[detection]:
        runs += [BlindRun("step", float(h), td, None, n_steps) for h in step_heights]
    for r in block_ranges:
        for seed in range(n_seeds):
            runs += [BlindRun("blocks", float(r), td, seed, n_steps) for td in DETECTION_CHOICES[detection]]
    return runs


def run_blind_sweep(runs: list[BlindRun], *, out: Path | None = None, progress=None) -> dict:
    """Run ``runs`` one after the other (serial). With ``out``, ``out/sweep.json`` is rewritten
    after every run; runs found in it already (the same overrides) are taken, not run again,
    and its other runs are kept: the file and the returned table hold every run of the folder."""
    done = {}
    path = None if out is None else Path(out) / "sweep.json"
    if path is not None and path.is_file():
        for r in strict_json.loads(path.read_text()).get("runs", ()):
            done[tuple(r["set"])] = r
    for i, run in enumerate(runs):
        key = tuple(run.overrides())
        reused = key in done
        result = done[key] if reused else run.run()
        done[key] = result
        if progress is not None:
            progress(run, i + 1, len(runs), result, reused)
        if path is not None and not reused:
            write_sweep_json(blind_table(list(done.values())), path)
    return blind_table(list(done.values()))


def blind_table(results: list[dict]) -> dict:
    """The sweep's content: the success table per (kind, value, detection) and every run."""
    cells = {}
    for r in results:
        cells.setdefault((r["kind"], r["value"], r["touchdown_detection"]), []).append(r)
    table = []
    for (kind, value, td), rs in sorted(cells.items(), key=lambda c: (c[0][0], c[0][1], not c[0][2])):
        o = [r["outcome"] for r in rs]
        walked = sum(bool(x["walked"]) for x in o)
        table.append({"kind": kind, "value_m": value, "touchdown_detection": td, "runs": len(rs), "walked": walked,
                      "success_rate": walked / len(rs), "qp_failures_total": int(sum(x["qp_failures"] for x in o)),
                      "dcm_error_rms_median": float(np.median([x["dcm_error_rms"] for x in o])),
                      "force_jump_over_weight_max": float(max(x["force_jump_over_weight"] for x in o)),
                      "seeds": [r["seed"] for r in rs]})
    return _jsonable({"sweep": "blind", "scenario": SCENARIO, "terrain_map": "!FlatGround {}",
                      "step_edge_x": STEP_EDGE_X, "success": "no fall, every step, not stopped in double support",
                      "n_runs": len(results), "cpu_s_total": float(sum(r["cpu_s"] or 0.0 for r in results)),
                      "table": table, "runs": results})


def write_sweep_json(sweep: dict, path: Path) -> Path:
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    strict_json.write_json(path, _jsonable(sweep), indent=1)
    return path


def format_blind(sweep: dict) -> str:
    """The table as text: one line per (world, height), detection on and off side by side."""
    rows = {}
    for c in sweep["table"]:
        rows.setdefault((c["kind"], c["value_m"]), {})[c["touchdown_detection"]] = c
    lines = [(f"blind walks ({sweep['scenario']}, map flat): walked / runs, QP failures, median DCM error rms, "
              "largest 1-tick foot-force change / weight"),
             f"  {'world':22s} {'detection on':>36s} {'detection off':>36s}"]
    for (kind, value), by in sorted(rows.items(), key=lambda kv: (kv[0][0] != "step", kv[0][1])):
        name = f"!Step {100 * value:+g} cm" if kind == "step" else f"!BlockField +/-{100 * value:g} cm"
        cols = []
        for td in (True, False):
            c = by.get(td)
            cols.append("-" if c is None else f"{c['walked']}/{c['runs']}, {c['qp_failures_total']} QP, "
                        f"{1e3 * c['dcm_error_rms_median']:.1f} mm, {c['force_jump_over_weight_max']:.2f} W")
        lines.append(f"  {name:22s} {cols[0]:>36s} {cols[1]:>36s}")
    return "\n".join(lines)


def write_blind_sweep(sweep: dict, folder: Path) -> list[Path]:
    """``folder/sweep.json`` and ``folder/sweep.png`` (success rate against the step height
    and against the block field's height range, with and without touchdown detection)."""
    folder = Path(folder)
    json_path = write_sweep_json(sweep, folder / "sweep.json")
    fig, axes = subplots(1, 2, figsize=(11, 4.2))
    for ax, kind, title in ((axes[0], "step", "unseen !Step (edge at x = 1.05 m)"),
                            (axes[1], "blocks", "unseen !BlockField (seeds)")):
        for td, style in ((True, "o-"), (False, "s--")):
            cells = sorted((c for c in sweep["table"] if c["kind"] == kind and c["touchdown_detection"] == td),
                           key=lambda c: c["value_m"])
            if not cells:
                continue
            x = [100 * c["value_m"] for c in cells]
            y = [c["success_rate"] for c in cells]
            label = f"touchdown detection {'on' if td else 'off'}"
            color = "C0" if td else "C1"
            for part in ([i for i, v in enumerate(x) if v < 0], [i for i, v in enumerate(x) if v > 0]):
                if part:  # steps down and steps up: separate lines (no line through the flat map)
                    ax.plot([x[i] for i in part], [y[i] for i in part], style, color=color, label=label)
                    label = None
            for xi, yi, c in zip(x, y, cells):
                ax.annotate(f"{c['walked']}/{c['runs']}", (xi, yi), textcoords="offset points",
                            xytext=(0, 6 if td else -12), ha="center", fontsize=8)
        if kind == "step":
            ax.axvline(0.0, color="0.6", lw=0.8, ls=":")
        ax.set_ylim(-0.1, 1.15)
        ax.set_xlabel("step height [cm]" if kind == "step" else "block height range +/- [cm]")
        ax.set_ylabel("walked (share of runs)")
        ax.set_title(title)
        ax.grid(True, alpha=0.3)
        if ax.get_legend_handles_labels()[0]:
            ax.legend(loc="center left", fontsize=8)
        else:
            ax.text(0.5, 0.5, "not in this sweep", ha="center", va="center", transform=ax.transAxes)
    fig.suptitle("Blind walks: plan on flat ground, 10 x 0.3 m CDS, default humanoid")
    fig.tight_layout()
    png = folder / "sweep.png"
    fig.savefig(png, dpi=110)
    return [json_path, png]


def parse_cm_list(option: str, text: str) -> tuple[float, ...]:
    """``"-12,-10,2"`` (cm) -> metres; ``""`` -> none."""
    if text.strip() == "":
        return ()
    try:
        values = tuple(float(v) / 100.0 for v in text.split(","))
    except ValueError:
        raise InvalidInputError(option, "must be comma-separated numbers in cm", text) from None
    if not all(math.isfinite(v) for v in values):
        raise InvalidInputError(option, "must be finite numbers in cm", text)
    return values
