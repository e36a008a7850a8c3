"""``dcm-walk sweep``: its options, their checks and the command (Monte Carlo sweeps of
:mod:`dcm_drake.experiments.sweeps`)."""

from __future__ import annotations

import math
import re
from pathlib import Path

import numpy as np

from dcm_drake.cli.common import EXIT_OK, _add_common, _Output, add_command, check_outputs
from dcm_drake.core.sensing import steps_of, typical_sensors
from dcm_drake.core.settings import ENGINES, WalkSettings
from dcm_drake.engines.mujoco_model import INSTALL_HINT as MUJOCO_INSTALL_HINT
from dcm_drake.engines.mujoco_model import mujoco_available
from dcm_drake.errors import InvalidInputError
from dcm_drake.experiments.sweeps import blind, format_rates, run_sweep, sweep_scenarios, write_sweep
from dcm_drake.experiments.sweeps.sensing import DELAYS as SENSING_DELAYS
from dcm_drake.experiments.sweeps.sensing import NOISE_SCALES as SENSING_NOISE_SCALES
from dcm_drake.experiments.sweeps.sensing import format_sensing, run_sensing_sweep, write_sensing_sweep
from dcm_drake.runtime import monte_carlo
from dcm_drake.runtime.monte_carlo import BACKENDS, MAX_JOBS, SEED_MAX

SWEEP_RUNS_MAX = 100_000
SWEEP_DEFAULT_RUNS = {"pushes": 200, "model-error": 100, "sensing": 1}


def add_sweep_parser(sub) -> None:

    p = add_command(
        sub, "sweep", "Monte Carlo statistics: random pushes or model errors, success rates and plots", (
            "Monte Carlo sweeps (dcm_drake.experiments.sweeps): many runs of one scenario, each run's\n"
            "parameters drawn from its seed, success rates per parameter bin.\n\n"
            "  pushes       one push per run on a straight flat walk: impulse uniform in bins, horizontal\n"
            "               direction uniform (8 sectors), start time uniform over single supports;\n"
            "               humanoid (0-40 N s on the torso, 0.1 s) or the PIP (0-320 N s as a velocity\n"
            "               change), each with and without step adjustment\n"
            "  model-error  mass estimate error d_m in [-0.3, 0.3], CoM offset up to 3 cm, force lag k_f\n"
            "               around k_f,crit,stab (46): the reduced model's measured and closed-form\n"
            "               stability, or the humanoid (k_f / k_f,crit,stab in [0.5, 20]) walking 3\n"
            "               steps and standing 8 s, its measured growth rates against the closed form\n"
            "  sensing      the humanoid on !Typical sensors with the state estimator in the loop over the\n"
            "               sensors' delay (--delays, default 0, 2, 5, 10, 20 ms) x noise scale (--noise-scales,\n"
            "               default 0, 1, 3, 10): per cell the 4-step walk and a 20 N s push (serial\n"
            "               backend; --runs per cell, default 1)\n"
            "  blind        the scenario blind_step_down (10 x 0.3 m, CDS, the map flat) on an unseen\n"
            "               !Step of each --step-heights and an unseen !BlockField of each --block-ranges\n"
            "               (seeds 0 .. --block-seeds - 1), with and without touchdown detection (serial;\n"
            "               --out DIR/sweep.json is rewritten after every run; runs in it are not rerun)\n\n"
            "Run i's seed is the i-th draw of pydrake's RandomGenerator(--seed): the same runs on every\n"
            "backend. Exit status 0: the sweep ran (falls are its data); 2: bad input."), cmd_sweep)
    p.add_argument("sweep", choices=("pushes", "model-error", "sensing", "blind"), metavar="SWEEP",
                   help="pushes, model-error, sensing or blind")
    g = p.add_argument_group("sweep")
    g.add_argument("--model", choices=("humanoid", "pip", "reduced"), default="humanoid",
                   help="pushes: humanoid or pip; model-error: humanoid or reduced (default humanoid)")
    g.add_argument("--step-adjustment", choices=("on", "off", "both"), default=None,
                   help="pushes only (humanoid or pip): with step adjustment, without, or both (default both: "
                   "the same seeds for both)")
    g.add_argument("--sensors", choices=("ideal", "typical"), default="ideal",
                   help="pushes on the humanoid: ideal (the controller reads the true state) or typical (the "
                   "!Typical sensors and the state estimator in the loop, each run's noise and biases drawn "
                   "from its seed; serial or dask backend) (default ideal)")
    g.add_argument("--runs", type=int, metavar="N",
                   help=f"runs per variant, 1 to {SWEEP_RUNS_MAX} (default {SWEEP_DEFAULT_RUNS['pushes']} for pushes, "
                   f"{SWEEP_DEFAULT_RUNS['model-error']} for model-error)")
    g.add_argument("--seed", type=int, default=0, metavar="N",
                   help=f"master seed, 0 to {SEED_MAX} (default 0)")
    g.add_argument("--engine", choices=ENGINES, default="drake",
                   help="the physics engine of the humanoid pushes sweep: drake (SAP, the default) or mujoco (pip install "
                   "'dcm_drake[mujoco]')")
    g = p.add_argument_group("sensing")
    g.add_argument("--delays", metavar="MS,...", default=_list(1e3 * d for d in SENSING_DELAYS),
                   help="sensing: the sensors' delays in ms, each a whole number of control periods "
                   "(default %(default)s)")
    g.add_argument("--noise-scales", metavar="X,...", default=_list(SENSING_NOISE_SCALES),
                   help="sensing: the noise scales, times !Typical's noise and biases (default %(default)s)")
    g = p.add_argument_group("blind")
    g.add_argument("--step-heights", metavar="CM,...", default=_cm(blind.STEP_HEIGHTS),
                   help="blind: the unseen steps' heights in cm, up > 0, down < 0 (write --step-heights=-5,2; '' "
                   "for none) (default %(default)s)")
    g.add_argument("--block-ranges", metavar="CM,...", default=_cm(blind.BLOCK_RANGES),
                   help="blind: the unseen block fields' height ranges +/- in cm ('' for none) (default %(default)s)")
    g.add_argument("--block-seeds", type=int, default=blind.N_SEEDS, metavar="N",
                   help="blind: block fields of seeds 0 .. N-1 per range (default %(default)s)")
    g.add_argument("--detection", choices=tuple(blind.DETECTION_CHOICES), default="both",
                   help="blind: controller.touchdown_detection on, off or both (default both)")
    g.add_argument("--walk-steps", type=int, default=10, metavar="N",
                   help="blind: steps of the 0.3 m walk, 1 to 10 (at least 4 with --step-heights: the 4th is the first "
                   "beyond the edge) (default 10)")
    g = p.add_argument_group("execution")
    g.add_argument("--backend", choices=BACKENDS, default="drake",
                   help="drake: pydrake's MonteCarloSimulation (serial in pydrake; --jobs > 1 runs chunks of "
                   "seeds in that many processes); serial: a plain loop; dask: dask.distributed (pip install "
                   "'dcm_drake[cluster]'), one task per run (default drake)")
    g.add_argument("--jobs", type=int, default=1, metavar="N",
                   help=f"worker processes, 1 to {MAX_JOBS}: of the drake backend, or of the dask backend's "
                   "LocalCluster when --scheduler is not given (default 1)")
    g.add_argument("--scheduler", metavar="ADDRESS",
                   help="--backend dask only: the address of a running dask scheduler (tcp://HOST:PORT); its "
                   "workers need dcm_drake installed (default: a LocalCluster of --jobs workers on this machine)")
    _add_common(p, plots=None, log=None,
                out="write DIR/sweep.json (every run's seed, parameters and outcome; the rate tables; timing) "
                "and DIR/sweep.png (success rate vs impulse and a polar plot of the direction sectors; for "
                "model-error the (d_m, k_f) plane with the analytic boundary)",
                quiet="no progress lines (the rate tables and written paths are still printed)")


def check_scheduler_address(value: str | None) -> None:

    if value is None:
        return
    if not re.fullmatch(r"(tcp|tls|inproc|ws|wss)://[^\s/:]+(:\d{1,5})?|[^\s/:]+:\d{1,5}", value):
        raise InvalidInputError("--scheduler", "must be a dask scheduler address such as tcp://HOST:PORT", value)


def cmd_sweep(args) -> int:

    out = _Output(args.quiet)
    if args.sweep == "sensing":
        return _cmd_sensing(args, out)
    if args.sweep == "blind":
        return _cmd_blind(args, out)
    allowed = {"pushes": ("humanoid", "pip"), "model-error": ("humanoid", "reduced")}[args.sweep]
    if args.model not in allowed:
        raise InvalidInputError("--model", f"must be one of {', '.join(allowed)} for the {args.sweep} sweep",
                                args.model)
    if args.step_adjustment is not None and args.sweep != "pushes":
        raise InvalidInputError("--step-adjustment", "is only for the pushes sweep", args.step_adjustment)
    runs = SWEEP_DEFAULT_RUNS[args.sweep] if args.runs is None else args.runs
    if not 1 <= runs <= SWEEP_RUNS_MAX:
        raise InvalidInputError("--runs", f"must be an integer in [1, {SWEEP_RUNS_MAX}]", runs)
    if not 1 <= args.jobs <= MAX_JOBS:
        raise InvalidInputError("--jobs", f"must be an integer in [1, {MAX_JOBS}]", args.jobs)
    if not 0 <= args.seed <= SEED_MAX:
        raise InvalidInputError("--seed", f"must be an integer in [0, {SEED_MAX}]", args.seed)
    if args.scheduler is not None and args.backend != "dask":
        raise InvalidInputError("--scheduler", "is only used with --backend dask", args.scheduler)
    check_scheduler_address(args.scheduler)
    if args.backend == "dask":

        if not monte_carlo.dask_available():
            raise InvalidInputError("--backend", "dask needs the packages dask and distributed (pip install "
                                    "'dcm_drake[cluster]')", "dask")
    if args.engine != "drake":
        if (args.sweep, args.model) != ("pushes", "humanoid"):
            raise InvalidInputError("--engine", "is only for the humanoid pushes sweep", args.engine)
        if not mujoco_available():
            raise InvalidInputError("--engine", f"mujoco needs the mujoco package, which is not installed: "
                                    f"{MUJOCO_INSTALL_HINT}", args.engine)
    check_outputs(args)

    fields = {"engine": args.engine} if args.engine != "drake" else {}
    if args.sensors == "typical":
        if (args.sweep, args.model) != ("pushes", "humanoid"):
            raise InvalidInputError("--sensors", "typical is only for the pushes sweep on the humanoid", args.sensors)
        if args.backend == "drake":
            raise InvalidInputError("--backend", "drake (MonteCarloSimulation reseeds every random source): use "
                                    "serial or dask with --sensors typical", args.backend)
        fields |= {"sensors": typical_sensors(), "estimator": "kinematic_imu"}
    scenarios = sweep_scenarios(args.sweep, args.model, args.step_adjustment or "both", **fields)
    where = "a LocalCluster" if args.backend == "dask" and args.scheduler is None else args.scheduler
    out.note(f"sweep {args.sweep} on the {args.model}: {runs} run(s) per variant "
             f"({', '.join(s.label for s in scenarios)}), seed {args.seed}, backend {args.backend}"
             + (f" ({where})" if args.backend == "dask" else "") + f", {args.jobs} job(s) ...")

    def progress(label, done, total, result):
        p, o = result["params"], result["outcome"]
        if o.get("end") == "error":
            out.note(f"  {label} {done:>{len(str(total))}}/{total}: seed {result['seed']} raised: {o['error'][:300]}")
            return
        if "impulse_Ns" in p:
            what = f"{p['impulse_Ns']:6.2f} N s at {p['direction_deg']:5.1f} deg, t {p['time_s']:.3f} s"
        else:
            what = (f"d_m {p['d_m']:+.3f}, CoM offset {1e3 * float(np.linalg.norm(p['com_offset_m'])):4.1f} mm"
                    + (f", k_f {p['k_f']:.3f} 1/s ({p['k_f_ratio']:.2f} k_f,crit,stab)"
                       if p.get("k_f") is not None else ", no lag"))
        out.note(f"  {label} {done:>{len(str(total))}}/{total}: {what} -> "
                 f"{'success' if o['success'] else 'failure'} ({result['cpu_s']:.1f} s CPU)")

    sweep = run_sweep(args.sweep, args.model, runs, args.seed, backend=args.backend, jobs=args.jobs,
                      scheduler=args.scheduler, scenarios=scenarios, progress=progress)
    out.finish(format_rates(sweep), write_sweep(sweep, args.out) if args.out else ())
    return EXIT_OK


def _cmd_sensing(args, out: _Output) -> int:
    """``dcm-walk sweep sensing``."""
    runs = SWEEP_DEFAULT_RUNS["sensing"] if args.runs is None else args.runs
    if not 1 <= runs <= SWEEP_RUNS_MAX:
        raise InvalidInputError("--runs", f"must be an integer in [1, {SWEEP_RUNS_MAX}]", runs)
    if not 0 <= args.seed <= SEED_MAX:
        raise InvalidInputError("--seed", f"must be an integer in [0, {SEED_MAX}]", args.seed)
    for name in ("step_adjustment", "scheduler"):
        if getattr(args, name) is not None:
            raise InvalidInputError(f"--{name.replace('_', '-')}", "is not an option of the sensing sweep",
                                    getattr(args, name))
    delays = tuple(1e-3 * d for d in _nonnegative_list("--delays", args.delays))
    noise_scales = _nonnegative_list("--noise-scales", args.noise_scales)
    for d in delays:
        steps_of(d, WalkSettings().control_period, "--delays")
    check_outputs(args)
    out.note(f"sweep sensing on the humanoid: {runs} run(s) per cell, delays {args.delays} ms, noise scales "
             f"{args.noise_scales}, seed {args.seed}, serial ...")

    def progress(label, done, total, result):
        o = result["outcome"]
        out.note(f"  {label} {done}/{total}: {'success' if o.get('success') else 'failure'} "
                 f"({result.get('cpu_s', 0.0):.1f} s CPU)")

    sweep = run_sensing_sweep(runs, args.seed, delays=delays, noise_scales=noise_scales, progress=progress)
    out.finish(format_sensing(sweep), write_sensing_sweep(sweep, args.out) if args.out else ())
    return EXIT_OK


def _list(values) -> str:
    return ",".join(f"{v:g}" for v in values)


def _nonnegative_list(option: str, text: str) -> tuple[float, ...]:
    """``"0,2,5"`` -> ``(0.0, 2.0, 5.0)``: one or more finite numbers >= 0, no repeats."""
    try:
        values = tuple(float(v) for v in text.split(","))
    except ValueError:
        raise InvalidInputError(option, "must be comma-separated numbers", text) from None
    if not all(math.isfinite(v) and v >= 0.0 for v in values):
        raise InvalidInputError(option, "must be finite numbers >= 0", text)
    if len(set(values)) != len(values):
        raise InvalidInputError(option, "must not repeat a value", text)
    return values


def _cm(values) -> str:
    return ",".join(f"{100 * v:g}" for v in values)


def _cmd_blind(args, out: _Output) -> int:
    """``dcm-walk sweep blind``."""
    for name, default in (("step_adjustment", None), ("scheduler", None), ("runs", None), ("model", "humanoid"),
                          ("sensors", "ideal"), ("engine", "drake"), ("backend", "drake"), ("jobs", 1), ("seed", 0)):
        if getattr(args, name) != default:
            raise InvalidInputError(f"--{name.replace('_', '-')}", "is not an option of the blind sweep (serial, "
                                    "the humanoid on drake; --block-seeds sets the block fields)", getattr(args, name))
    heights = blind.parse_cm_list("--step-heights", args.step_heights)
    ranges = blind.parse_cm_list("--block-ranges", args.block_ranges)
    runs = blind.blind_runs(heights, ranges, args.block_seeds, args.detection, args.walk_steps)
    check_outputs(args)
    out.note(f"sweep blind: {len(runs)} walk(s) of {args.walk_steps} x 0.3 m (scenario {blind.SCENARIO}, map flat), "
             f"detection {args.detection}, serial" + (f", resuming from {args.out / 'sweep.json'}"
                                                     if args.out and (args.out / "sweep.json").is_file() else "")
             + " ...")

    def progress(run, done, total, result, reused):
        o = result["outcome"]
        what = "walked" if o["walked"] else (f"fell at {o['fall_time']:.2f} s ({o['fall_cause']})" if o["fell"]
                                             else f"{o['steps_completed']} steps")
        cpu = "in sweep.json" if reused else f"{result['cpu_s']:.1f} s CPU"
        out.note(f"  {done:>{len(str(total))}}/{total} {run.label}: {what}, {o['qp_failures']} QP failures, DCM error "
                 f"{1e3 * o['dcm_error_rms']:.1f} mm rms, force change {o['force_jump_over_weight']:.2f} weights ({cpu})")

    sweep = blind.run_blind_sweep(runs, out=args.out, progress=progress)
    out.finish(blind.format_blind(sweep), blind.write_blind_sweep(sweep, args.out) if args.out else ())
    return EXIT_OK
