"""Monte Carlo sweeps: random pushes and model errors, success rates and their plots.

Every sweep is a frozen scenario (one class per sweep and model, its fields the sweep's
ranges and settings) whose ``run(seed)`` is a pure function of the scenario and the seed:
it draws the run's parameters from ``numpy.random.default_rng(seed)`` (:meth:`sample`),
builds new diagrams and returns ``{"params", "outcome", "cpu_s", "wall_s",
"simulated_s"}``, ``outcome["success"]`` the bool the rates count. The runners are in
:mod:`dcm_drake.experiments.monte_carlo`; :func:`run_sweep` runs the variants of a
sweep, :func:`write_sweep` writes ``sweep.json`` and ``sweep.png``.

Push sweeps (``dcm-walk sweep pushes``): a straight walk on flat ground, one push per run
with the impulse magnitude uniform over ``impulse_range`` (rates in ``n_bins`` equal
bins), the horizontal direction uniform (rates in ``n_sectors`` sectors centred on
forward = +x, left = +y, ...), the start time uniform over the single supports of
``push_steps``.

- :class:`HumanoidPushSweep`: the torque-controlled humanoid, a 0.1 s force on the torso.
  A run ends at a fall (the walk's fall monitor), when the DCM error exceeds
  ``divergence`` (diverged), when it is back below ``settle_tolerance`` at least
  ``min_observe`` after the push, or ``observe`` after the push; success: the DCM error
  is then within ``recovery_tolerance`` of its reference.
- :class:`PipPushSweep`: the prismatic inverted pendulum of Section VIII-A with or
  without step adjustment, the push a velocity change (impulse / mass) through
  :func:`dcm_drake.experiments.pip.run_pip_scenario`; success: it did not fall (the
  plan walked to its end and ``t_settle`` beyond).

Model-error sweeps (``dcm-walk sweep model-error``): mass estimate error ``d_m`` (49),
CoM estimate offset (37), force lag ``k_f`` (44) around ``k_f,crit,stab`` (46).

- :class:`ReducedModelErrorSweep`: the reduced loop (point mass) simulated from a DCM
  error; the growth rate measured from the simulated error envelope against the
  closed form (the roots of ``s^3 + k_f s^2 + (1 + d_m) k_f (1 + k_xi b)/b s
  + (1 + d_m) k_f k_xi / b``: (45) with the mass error of (49); by Routh-Hurwitz it is
  stable iff ``k_f > k_f,crit,stab`` whatever ``d_m > -1``, and the CoM offset (39)
  does not change the matrix). Success: measured growth rate < 0.
- :class:`HumanoidModelErrorSweep`: the humanoid walks with all three errors drawn as for
  the reduced loop (``WalkSettings.mass_estimate_error``, ``com_estimate_offset``,
  ``force_lag_k_f``); success: no fall, the DCM never ``divergence`` farther from its
  predicted stationary error (40), (43) than at the start.
- :class:`HumanoidStandingModelErrorSweep`: the same errors with the humanoid standing;
  the growth rate of the DCM error envelope measured as for the reduced loop, against
  the same closed form: (46) tested on the whole-body robot.

Measured (seed 0; ``tests/test_sweeps.py`` slow tests run the push sweeps):

- humanoid, 200 pushes: always recovers below 15 N s, 85 % at 15-20, 50 % at 20-25,
  42 % at 25-30, 19 % at 30-35, never at 35-40 N s; forward pushes are recovered best
  (92 % over all impulses), lateral ones worst (45-56 %). 4.4 s CPU per run, about
  15 CPU-minutes for the sweep.
- PIP with step adjustment, 200 pushes: always recovers up to 80 N s (1.3 m/s), 29-87 %
  at 80-240, 0-13 % beyond 240 N s (the steps would exceed the leg length); pushes in
  the first 0.1 s after the support switch fail from about 90 N s, later ones survive
  up to about 250 N s. Without step adjustment none of the same 200 pushes is survived
  (it falls 0.2-1 s after the push; probes: 0.5 N s survived, 1 N s did not). 0.52 and
  0.17 s CPU per run.
- reduced loop, 100 runs: the measured stability agrees with (46) in every run (the
  empirical boundary ``k_f / k_f,crit,stab = 1.008``, between the closest samples),
  whatever ``d_m`` and the CoM offset; 1.2 s CPU per run.
- humanoid, 30 mass errors without offset or lag: walks iff ``d_m > -0.195``; for
  ``d_m >= -0.09`` the vertical DCM error ends within 1 mm of ``d_m g b / ((1 + d_m) k_xi)``.
- humanoid, 100 runs with all three errors: standing, measured and analytic stability
  agree in 98 (every ``k_f < k_f,crit,stab`` unstable; the two others, at 1.18
  ``k_f,crit,stab`` and ``|d_m| = 0.27``, fall in the transient), resolved growth rates
  within 0.021 1/s (median of 26) of the closed form, stable runs 0.2 mm (median) from the
  predicted equilibrium, 12.9 s CPU per run; walking 3 steps needs
  ``k_f > 4.0 k_f,crit,stab`` (14 of 100 on the other side) and then ``d_m > -0.18``
  (2 of 38), 5.2 s CPU per run.
"""

from __future__ import annotations

import dataclasses
import functools
import json
import math
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from dcm_drake.errors import InvalidInputError, require_finite, require_positive
from dcm_drake.experiments.monte_carlo import PreparedRun, is_error, run_monte_carlo

SECTOR_NAMES_8 = ("forward", "forward-left", "left", "backward-left", "backward", "backward-right", "right",
                  "forward-right")
KINDS = ("pushes", "model-error")
MODELS = {"pushes": ("humanoid", "pip"), "model-error": ("humanoid", "reduced")}
STEP_ADJUSTMENT_CHOICES = ("on", "off", "both")
SEED_RULE = ("run i's seed is the i-th draw of pydrake.common.RandomGenerator(seed) (std::mt19937); "
             "a run's parameters are drawn from numpy.random.default_rng(run seed)")


# ---------------------------------------------------------------------------------------------
# helpers
# ---------------------------------------------------------------------------------------------
def _range(name: str, value, low: float = -math.inf, high: float = math.inf) -> None:
    require_finite(name, value)
    lo, hi = value
    if not (low <= lo <= hi <= high):
        raise InvalidInputError(name, f"must be (low, high) with {low:g} <= low <= high <= {high:g}", value)


def _count(name: str, value, low: int = 1) -> None:
    if not isinstance(value, (int, np.integer)) or isinstance(value, bool) or value < low:
        raise InvalidInputError(name, f"must be an integer >= {low}", value)


def _single_supports(plan, t_start: float, steps) -> list[tuple[float, float]]:
    """``(t0, t1)`` of the single supports ``SS_k``, ``k`` in ``steps``."""
    from dcm_drake.core.walking_phases import Phase, phase_schedule

    return [(p.t_start, p.t_end) for p in phase_schedule(plan, t_start)
            if p.phase is Phase.SINGLE_SUPPORT and p.step in steps]


def _check_push_steps(name: str, steps, n_steps: int) -> None:
    if not steps or any(not isinstance(k, (int, np.integer)) or not 1 <= k <= n_steps for k in steps):
        raise InvalidInputError(name, f"must be step numbers in [1, {n_steps}]", steps)


def sample_push(rng: np.random.Generator, impulse_range, windows) -> dict:
    """Impulse magnitude uniform over ``impulse_range`` [N s], direction uniform over
    ``[0, 360)`` deg (from +x towards +y), start time uniform over the union of ``windows``."""
    magnitude = float(rng.uniform(*impulse_range))
    direction = float(rng.uniform(0.0, 360.0))
    lengths = np.array([t1 - t0 for t0, t1 in windows])
    u = float(rng.uniform(0.0, lengths.sum()))
    k = min(int(np.searchsorted(np.cumsum(lengths), u, side="right")), len(windows) - 1)
    t = windows[k][0] + (u - float(np.sum(lengths[:k])))
    return {"impulse_Ns": magnitude, "direction_deg": direction, "time_s": float(min(t, windows[k][1]))}


def horizontal(direction_deg: float) -> np.ndarray:
    a = math.radians(direction_deg)
    return np.array([math.cos(a), math.sin(a), 0.0])


def _jsonable(value):
    if isinstance(value, dict):
        return {str(k): _jsonable(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_jsonable(v) for v in value]
    if isinstance(value, np.ndarray):
        return _jsonable(value.tolist())
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, float) and not math.isfinite(value):
        return None if math.isnan(value) else ("inf" if value > 0 else "-inf")
    return value


def _clock():
    return time.perf_counter(), time.process_time()


def _since(clock) -> tuple[float, float]:
    wall, cpu = clock
    return time.perf_counter() - wall, time.process_time() - cpu


def _finish_result(params: dict, outcome: dict, clock, simulated: float) -> dict:
    wall, cpu = _since(clock)
    return {"params": _jsonable(params), "outcome": _jsonable(outcome), "cpu_s": cpu, "wall_s": wall,
            "simulated_s": float(simulated)}


# ---------------------------------------------------------------------------------------------
# the humanoid (pushes and model error)
# ---------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class _HumanoidWalkFields:
    """The walk of the humanoid sweeps: ``n_steps`` straight steps on flat ground."""

    n_steps: int = 4
    step_length: float = 0.3
    step_width: float = 0.19
    t_step: float = 0.8
    t_ds: float = 0.2
    t_initial_transfer: float = 0.6
    start_time: float = 0.1
    generator: str = "cds"
    k_xi: float = 4.0
    log_period: float = 0.02  # the sweeps need no 1 kHz logs (no foot-force jumps)
    divergence: float = 0.3  # [m] DCM error at which a run ends as diverged

    def plan(self):
        from dcm_drake.core.footstep_plan import straight_walk

        return straight_walk(self.n_steps, self.step_length, self.step_width, t_step=self.t_step, t_ds=self.t_ds,
                             t_initial_transfer=self.t_initial_transfer)

    def settings(self, **changes):
        from dcm_drake.builders.humanoid_walk import WalkSettings

        return WalkSettings(generator=self.generator, k_xi=self.k_xi, start_time=self.start_time,
                            log_period=self.log_period, **changes)

    def _check_walk(self, cls: str) -> None:
        _count(f"{cls}.n_steps", self.n_steps)
        for name in ("step_length", "t_step", "t_ds", "k_xi", "log_period", "divergence"):
            require_positive(f"{cls}.{name}", getattr(self, name))
        for name in ("step_width", "t_initial_transfer", "start_time"):
            require_finite(f"{cls}.{name}", getattr(self, name))

    def _build(self, pushes=(), **settings):
        """The walk's diagram and simulator; the standing pose is the plant's default, so the
        default context (which ``MonteCarloSimulation``'s ``SetRandomContext`` restores) is
        the initial state."""
        from pydrake.systems.analysis import Simulator

        from dcm_drake.builders.humanoid_walk import build_humanoid_walk
        from dcm_drake.experiments.walk import check_plan_for_robot

        plan = self.plan()
        check_plan_for_robot(plan)
        walk = build_humanoid_walk(plan, None, self.settings(**settings), pushes=pushes)
        return walk, Simulator(walk.diagram)


@functools.lru_cache(maxsize=8)
def _humanoid_walk_b(scenario) -> float:
    """``b`` of the humanoid walk of ``scenario`` (its plan and settings; one build per process)."""
    from dcm_drake.builders.humanoid_walk import build_humanoid_walk
    from dcm_drake.core.dcm import dcm_time_constant

    walk = build_humanoid_walk(scenario.plan(), None, scenario.settings())
    return dcm_time_constant(walk.delta_z_vrp, walk.settings.g)


class _WalkMonitor:
    """The walk's :class:`~dcm_drake.experiments.walk.FallMonitor`, plus: the run ends when
    the DCM error exceeds ``divergence`` ("diverged"), when it is back within ``settle`` at
    least ``min_observe`` after ``t_watch`` ("settled"), and at ``t_stop`` ("end"). The DCM error
    is ``|xi_hat - xi_d|`` (the estimator's DCM and the generator's reference); divergence is
    its distance from ``equilibrium`` (the expected stationary error; zero by default) beyond
    ``divergence + |equilibrium|`` (the run starts with a zero error, ``|equilibrium|`` away)."""

    def __init__(self, walk, *, t_watch: float, t_stop: float, divergence: float, settle: float | None = None,
                 min_observe: float = math.inf, equilibrium=(0.0, 0.0, 0.0)):
        from dcm_drake.experiments.walk import FallMonitor

        self.fall = FallMonitor(walk)
        self.t_watch, self.t_stop, self.divergence = t_watch, t_stop, divergence
        self.settle, self.min_observe = settle, min_observe
        # divergence is measured from xi_d + equilibrium, beyond the distance the run starts at
        self.equilibrium = np.asarray(equilibrium, float)
        self.limit = divergence + float(np.linalg.norm(self.equilibrium))
        self._dcm = walk.systems["estimator"].GetOutputPort("dcm")
        self._dcm_d = walk.systems["generator"].GetOutputPort("dcm_desired")
        self._estimator, self._generator = walk.systems["estimator"], walk.systems["generator"]
        self.reason = None
        self.error_max = 0.0
        self.error = 0.0
        self.error_vector = np.zeros(3)

    def dcm_error(self, root) -> np.ndarray:
        return (self._dcm.Eval(self._estimator.GetMyContextFromRoot(root))
                - self._dcm_d.Eval(self._generator.GetMyContextFromRoot(root)))

    def __call__(self, root):
        from pydrake.systems.framework import EventStatus

        status = self.fall(root)
        if self.fall.time is not None:
            self.reason = "fell"
            return status
        t = root.get_time()
        self.error_vector = self.dcm_error(root)
        self.error = float(np.linalg.norm(self.error_vector))
        if t >= self.t_watch:
            self.error_max = max(self.error_max, self.error)
        distance = float(np.linalg.norm(self.error_vector - self.equilibrium))
        if distance > self.limit:
            self.reason = "diverged"
            return EventStatus.ReachedTermination(None, f"DCM {distance:.3f} m from its equilibrium "
                                                        f"> {self.limit:g} m")
        if self.settle is not None and t >= self.t_watch + self.min_observe and self.error <= self.settle:
            self.reason = "settled"
            return EventStatus.ReachedTermination(None, "DCM error settled")
        if t >= self.t_stop - 1e-9:
            self.reason = "end"
            return EventStatus.ReachedTermination(None, "end of the observation")
        return EventStatus.DidNothing()


def _humanoid_outcome(walk, context, monitor: _WalkMonitor, wall: float) -> dict:
    from dcm_drake.experiments.walk import summarize

    if monitor.reason is None:  # AdvanceTo reached final_time before the monitor saw t_stop
        monitor.reason = "end"
        monitor.error_vector = monitor.dcm_error(context)
        monitor.error = float(np.linalg.norm(monitor.error_vector))
    summary = summarize(walk, walk.logs(context), wall_time=wall, fall_time=monitor.fall.time)
    return {"fell": monitor.fall.time is not None, "fall_time": monitor.fall.time, "fall_cause": monitor.fall.cause,
            "end": monitor.reason, "dcm_error_end": monitor.error, "dcm_error_end_vector": monitor.error_vector,
            "dcm_error_max": monitor.error_max, "steps_completed": summary["steps_completed"],
            "qp_failures": summary["qp_failures"], "t_end": context.get_time()}


@dataclass(frozen=True)
class HumanoidPushSweep(_HumanoidWalkFields):
    """One push per run on the humanoid's torso (see the module docstring): 4 steps of
    0.3 m (0.8 s, 0.2 s double support, 0.6 s initial transfer from t = 0.1 s), CDS,
    ``k_xi = 4``; the push starts in the single support of step 1 (0.7-1.3 s).

    Outcome ends: "fell" (the walk's fall monitor), "diverged" (DCM error above
    ``divergence``), "settled" (back within ``settle_tolerance``, at least ``min_observe``
    after the push: success), "end" (``observe`` after the push: success iff the DCM
    error is within ``recovery_tolerance``). Calibrated on probe runs observed 1.8 s
    after the push: the walks that recovered had DCM errors <= 0.05 m one second after
    the push, those that did not >= 0.1 m and growing (they fall 1-2 s later, which is
    why the DCM criteria end the runs early); no recovering run exceeded 0.14 m.
    Cost: a run simulates about 1.5 s (about 4.4 s CPU here); the single support of step
    2 would add 0.8 s simulated per run.
    """

    push_steps: tuple[int, ...] = (1,)
    push_duration: float = 0.1
    impulse_range: tuple[float, float] = (0.0, 40.0)
    n_bins: int = 8
    n_sectors: int = 8
    observe: float = 1.0  # [s] after the push ends
    min_observe: float = 0.3
    settle_tolerance: float = 0.02
    recovery_tolerance: float = 0.06
    divergence: float = 0.2

    kind = "pushes"
    model = "humanoid"
    label = "humanoid"

    def __post_init__(self):
        cls = type(self).__name__
        self._check_walk(cls)
        _check_push_steps(f"{cls}.push_steps", self.push_steps, self.n_steps)
        _range(f"{cls}.impulse_range", self.impulse_range, 0.0)
        _count(f"{cls}.n_bins", self.n_bins)
        _count(f"{cls}.n_sectors", self.n_sectors)
        for name in ("push_duration", "observe", "settle_tolerance", "recovery_tolerance"):
            require_positive(f"{cls}.{name}", getattr(self, name))
        require_finite(f"{cls}.min_observe", self.min_observe)

    def push_windows(self) -> list[tuple[float, float]]:
        return _single_supports(self.plan(), self.start_time, self.push_steps)

    @property
    def final_time(self) -> float:
        return max(t1 for _, t1 in self.push_windows()) + self.push_duration + self.observe

    def sample(self, seed: int) -> dict:
        return sample_push(np.random.default_rng(seed), self.impulse_range, self.push_windows())

    def push(self, params: dict):
        from dcm_drake.systems.pushes import Push

        force = params["impulse_Ns"] / self.push_duration * horizontal(params["direction_deg"])
        return Push(params["time_s"], self.push_duration, tuple(float(f) for f in force))

    def prepare(self, seed: int) -> PreparedRun:
        clock = _clock()
        params = self.sample(seed)
        walk, simulator = self._build([self.push(params)])
        t_end_push = params["time_s"] + self.push_duration
        monitor = _WalkMonitor(walk, t_watch=t_end_push, t_stop=t_end_push + self.observe,
                               divergence=self.divergence, settle=self.settle_tolerance,
                               min_observe=self.min_observe)
        simulator.set_monitor(monitor)

        def finish(context) -> dict:
            outcome = _humanoid_outcome(walk, context, monitor, _since(clock)[0])
            outcome["success"] = (not outcome["fell"] and outcome["end"] in ("settled", "end")
                                  and outcome["dcm_error_end"] <= self.recovery_tolerance)
            outcome["time_to_failure_after_push"] = (None if outcome["success"]
                                                     else outcome["t_end"] - params["time_s"])
            return _finish_result(params, outcome, clock, context.get_time())

        return PreparedRun(simulator, finish)

    def run(self, seed: int) -> dict:
        prepared = self.prepare(seed)
        prepared.simulator.AdvanceTo(self.final_time)
        return prepared.finish(prepared.simulator.get_context())


@dataclass(frozen=True)
class HumanoidModelErrorSweep(_HumanoidWalkFields):
    """The humanoid walks ``n_steps`` and stands ``settle`` s with three model errors of
    Section VI drawn per run, as the reduced sweep draws them: the controller's mass
    ``(1 + d_m) m`` (49) with ``d_m`` uniform over ``d_m_range``; a CoM measurement offset
    ``delta_x`` (37) in a uniform direction, its length uniform in ``[0, com_offset_max]``;
    the first-order force lag (44) with ``k_f / k_f,crit,stab`` (46) log-uniform over
    ``k_f_ratio_range`` (``None``: no lag). Success: no fall and the DCM never more than
    ``divergence`` farther from its predicted stationary error than at the start. The
    predicted stationary error of the true DCM is (40) plus (43) with the
    gravity-compensation error ``(m_hat - m) g`` and the estimated mass in the spring:
    ``d_m g b / ((1 + d_m) k_xi) z - delta_x`` (the lag does not move it).

    The walk's DCM reference moves, so the lag's threshold for walking lies above the
    standing-stability line (46), which the reduced sweep reproduces; this sweep measures it."""

    n_steps: int = 3
    settle: float = 0.8
    d_m_range: tuple[float, float] = (-0.3, 0.3)
    com_offset_max: float = 0.03
    k_f_ratio_range: tuple[float, float] | None = (0.5, 20.0)
    n_bins: int = 6
    n_ratio_bins: int = 6

    kind = "model-error"
    model = "humanoid"
    label = "humanoid"

    def __post_init__(self):
        cls = type(self).__name__
        self._check_walk(cls)
        require_finite(f"{cls}.settle", self.settle)
        _range(f"{cls}.d_m_range", self.d_m_range, -0.95, 10.0)
        require_finite(f"{cls}.com_offset_max", self.com_offset_max)
        if not 0.0 <= self.com_offset_max <= 0.1:
            raise InvalidInputError(f"{cls}.com_offset_max", "must lie in [0, 0.1] m", self.com_offset_max)
        if self.k_f_ratio_range is not None:
            _range(f"{cls}.k_f_ratio_range", self.k_f_ratio_range, 1e-3, 1e3)
        _count(f"{cls}.n_bins", self.n_bins)
        _count(f"{cls}.n_ratio_bins", self.n_ratio_bins)

    @property
    def final_time(self) -> float:
        from dcm_drake.experiments.walk import plan_duration

        return plan_duration(self.plan(), self.settings()) + self.settle

    @property
    def b(self) -> float:
        """``sqrt(delta_z_vrp / g)`` of the walk (``delta_z_vrp``: the standing pose's CoM height)."""
        return _humanoid_walk_b(self)

    @property
    def k_f_crit(self) -> float:
        from dcm_drake.core.robustness import kf_crit_stab

        return kf_crit_stab(self.k_xi, self.b)

    def sample(self, seed: int) -> dict:
        rng = np.random.default_rng(seed)
        d_m = float(rng.uniform(*self.d_m_range))
        direction = rng.normal(size=3)
        direction /= max(np.linalg.norm(direction), 1e-12)
        offset = float(rng.uniform(0.0, self.com_offset_max)) * direction
        if self.k_f_ratio_range is None:
            return {"d_m": d_m, "com_offset_m": offset.tolist(), "k_f": None, "k_f_ratio": None}
        lo, hi = np.log(self.k_f_ratio_range)
        ratio = float(np.exp(rng.uniform(lo, hi)))
        return {"d_m": d_m, "com_offset_m": offset.tolist(), "k_f": ratio * self.k_f_crit, "k_f_ratio": ratio}

    def predicted_dcm_error(self, params: dict, b: float, g: float) -> np.ndarray:
        """(40) + (43): the stationary error of the true DCM, ``xi - xi_d``."""
        from dcm_drake.core import robustness as closed

        return (closed.stationary_error_com_offset(params["com_offset_m"], self.k_xi, b)
                + closed.stationary_error_gravity_compensation(params["d_m"], self.k_xi, b, g))

    def prepare(self, seed: int) -> PreparedRun:
        return self.prepare_params(self.sample(seed))

    def _walk_with_errors(self, params: dict):
        """The walk built with ``params``' model errors, its simulator with a
        :class:`_WalkMonitor` that measures divergence from the predicted stationary error,
        ``b`` and that prediction."""
        from dcm_drake.core.dcm import dcm_time_constant

        walk, simulator = self._build(mass_estimate_error=params["d_m"],
                                      com_estimate_offset=tuple(params["com_offset_m"]), force_lag_k_f=params["k_f"])
        b = dcm_time_constant(walk.delta_z_vrp, walk.settings.g)
        predicted = self.predicted_dcm_error(params, b, walk.settings.g)
        monitor = _WalkMonitor(walk, t_watch=0.0, t_stop=self.final_time, divergence=self.divergence,
                               equilibrium=predicted)
        simulator.set_monitor(monitor)
        return walk, simulator, monitor, b, predicted

    def prepare_params(self, params: dict) -> PreparedRun:
        """The run of ``params`` (keys as :meth:`sample` returns them: ``d_m``,
        ``com_offset_m``, ``k_f`` [1/s] or ``None``, ``k_f_ratio``), e.g. to repeat one point."""
        clock = _clock()
        walk, simulator, monitor, b, predicted = self._walk_with_errors(params)

        def finish(context) -> dict:
            outcome = _humanoid_outcome(walk, context, monitor, _since(clock)[0])
            outcome["success"] = not outcome["fell"] and outcome["end"] == "end"
            outcome["predicted_dcm_error_end_vector"] = predicted
            outcome["predicted_dcm_error_z"] = float(predicted[2])
            outcome["dcm_error_z_end"] = float(monitor.error_vector[2])
            outcome["stationary_error_difference"] = float(np.linalg.norm(monitor.error_vector - predicted))
            outcome["b"] = b
            return _finish_result(params, outcome, clock, context.get_time())

        return PreparedRun(simulator, finish)

    def run(self, seed: int) -> dict:
        return self.run_params(self.sample(seed))

    def run_params(self, params: dict) -> dict:
        prepared = self.prepare_params(params)
        prepared.simulator.AdvanceTo(self.final_time)
        return prepared.finish(prepared.simulator.get_context())


def envelope_growth_rate(t, e, window: float) -> tuple[float, float, float]:
    """``(E1, E2, rate)``: the largest ``e`` over the ``window`` s before ``T / 2`` and before
    ``T`` (``T = t[-1]``; a window of ``T / 2`` or more shrinks to ``T / 4``: a run that
    ended early) and the growth rate ``ln(E2 / E1) / (T / 2)`` of that envelope."""
    t, e = np.asarray(t, float), np.asarray(e, float)
    T = float(t[-1])
    w = window if window < T / 2 else T / 4

    def envelope(t1):
        return float(e[(t > t1 - w) & (t <= t1 + 1e-12)].max())

    e1, e2 = envelope(T / 2), envelope(T)
    return e1, e2, math.log(max(e2, 1e-300) / max(e1, 1e-300)) / (T / 2)


@dataclass(frozen=True)
class HumanoidStandingModelErrorSweep(HumanoidModelErrorSweep):
    """The humanoid stands ``horizon`` s (the walk never starts) with the three model errors
    of :class:`HumanoidModelErrorSweep`; the CoM offset, now at least ``com_offset_min``
    long, is also the excitation: at the start the controller sees the DCM ``delta_x``
    away from where it is. As in the reduced sweep, the measured growth rate is that of the
    envelope of ``|xi - xi_eq|`` (``xi_eq = xi_d +`` the predicted stationary error (40),
    (43)) between the ``window`` s before ``horizon / 2`` and before the end (a run that
    falls or diverges -- its DCM ``divergence`` farther from ``xi_eq`` than at the start -- ends
    early: unstable); success: no fall and a negative rate or an envelope at the end below
    ``resolution`` (the humanoid settles within a few tenths of a millimetre of the
    predicted equilibrium, and a fast-decaying error reaches that floor before
    ``horizon / 2``; only runs that ran the whole horizon with both envelopes above it have
    their rate compared with the closed form). This is the test of (46) on the humanoid:
    the whole-body plant, the QP and the control tick in the loop instead of a point mass."""

    start_time: float = 1.0e6  # never within the horizon: the robot stands
    horizon: float = 8.0
    window: float = 2.0
    com_offset_min: float = 0.01
    resolution: float = 1e-3  # [m] envelopes below it count as converged; their rate is not compared

    label = "humanoid_standing"

    def __post_init__(self):
        super().__post_init__()
        cls = type(self).__name__
        require_positive(f"{cls}.horizon", self.horizon)
        require_positive(f"{cls}.window", self.window)
        if not self.window < self.horizon / 2:
            raise InvalidInputError(f"{cls}.window", f"must be < horizon / 2 = {self.horizon / 2:g} s", self.window)
        require_positive(f"{cls}.resolution", self.resolution)
        if not 0.0 <= self.com_offset_min <= self.com_offset_max:
            raise InvalidInputError(f"{cls}.com_offset_min", f"must lie in [0, com_offset_max = "
                                    f"{self.com_offset_max:g}] m", self.com_offset_min)

    @property
    def final_time(self) -> float:
        return self.horizon

    def sample(self, seed: int) -> dict:
        params = super().sample(seed)
        offset = np.asarray(params["com_offset_m"], float)
        length = float(np.linalg.norm(offset))
        if length > 0.0:  # the same draw, its length mapped from [0, max] onto [min, max]
            lo, hi = self.com_offset_min, self.com_offset_max
            params["com_offset_m"] = ((lo + length * (hi - lo) / hi) / length * offset).tolist()
        return params

    def prepare_params(self, params: dict) -> PreparedRun:
        clock = _clock()
        walk, simulator, monitor, b, predicted = self._walk_with_errors(params)

        def finish(context) -> dict:
            outcome = _humanoid_outcome(walk, context, monitor, _since(clock)[0])
            t, xi = walk.log(context, "dcm")
            _, xi_d = walk.log(context, "dcm_desired")
            e = np.linalg.norm(xi - xi_d - predicted, axis=1)
            e1, e2, rate = envelope_growth_rate(t, e, self.window)
            ended_early = outcome["fell"] or outcome["end"] != "end"
            # below the floor the envelope is the whole-body model's residual, not a mode of (45)
            resolved = min(e1, e2) > self.resolution and not ended_early
            stable = not ended_early and (rate < 0.0 or e2 <= self.resolution)
            analytic = growth_rate_closed_form(self.k_xi, b, params["k_f"], params["d_m"])
            outcome.update({
                "success": stable, "stable_measured": stable,
                "stable_analytic": params["k_f"] is None or params["k_f"] > self.k_f_crit,
                "growth_rate_measured": rate, "growth_rate_analytic": analytic, "growth_rate_resolved": resolved,
                "envelope_half": e1, "envelope_end": e2, "distance_to_equilibrium_end": float(e[-1]),
                "predicted_dcm_error_end_vector": predicted, "predicted_dcm_error_z": float(predicted[2]),
                "dcm_error_z_end": float(monitor.error_vector[2]),
                "stationary_error_difference": float(np.linalg.norm(monitor.error_vector - predicted)), "b": b})
            return _finish_result(params, outcome, clock, context.get_time())

        return PreparedRun(simulator, finish)


# ---------------------------------------------------------------------------------------------
# the PIP (pushes)
# ---------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class PipPushSweep:
    """One velocity push per run on the PIP walking ``n_steps`` on flat ground, with or
    without step adjustment. The plan is short because without step adjustment the PIP
    (point feet: the directions across the leg are unactuated) falls even undisturbed on
    longer plans (5 steps and more with the default preview); with it, the PIP survives
    pushes up to about 200 N s (3.3 m/s) in every direction, hence ``impulse_range``.
    ``period`` (tick of the footstep source, state machine and
    step adjuster) and ``target_accuracy`` are coarser than the PIP defaults (1 ms, 1e-8)
    to make a 200-run sweep affordable: on probe runs the outcome, the footholds and the
    peak DCM error were the same to 4 digits (``diagrams/sweep.py --check-pip-settings``
    compares them on a sample)."""

    step_adjustment: bool = True
    n_steps: int = 4
    step_length: float = 0.3
    step_width: float = 0.2
    t_step: float = 0.5
    push_steps: tuple[int, ...] = (2,)
    impulse_range: tuple[float, float] = (0.0, 320.0)
    n_bins: int = 16
    n_sectors: int = 8
    mass: float = 60.0
    k_xi: float | None = None  # None: the PIP default
    period: float = 5e-3
    target_accuracy: float = 1e-5
    t_settle: float = 0.5
    log_period: float = 0.05

    kind = "pushes"
    model = "pip"
    final_time = 0.0  # no public simulator factory: the Drake backend runs it inside make_simulator

    @property
    def label(self) -> str:
        return "pip_with_step_adjustment" if self.step_adjustment else "pip_without_step_adjustment"

    def __post_init__(self):
        cls = type(self).__name__
        _count(f"{cls}.n_steps", self.n_steps, 2)
        _check_push_steps(f"{cls}.push_steps", self.push_steps, self.n_steps)
        _range(f"{cls}.impulse_range", self.impulse_range, 0.0)
        _count(f"{cls}.n_bins", self.n_bins)
        _count(f"{cls}.n_sectors", self.n_sectors)
        for name in ("step_length", "t_step", "mass", "period", "target_accuracy", "log_period"):
            require_positive(f"{cls}.{name}", getattr(self, name))
        self.base_params()  # PipScenarioParams validates the rest

    def base_params(self):
        from dcm_drake.experiments.pip import PipScenarioParams

        extra = {} if self.k_xi is None else {"k_xi": self.k_xi}
        return PipScenarioParams(terrain="flat", n_steps=self.n_steps, step_length=self.step_length,
                                 step_width=self.step_width, t_step=self.t_step, mass=self.mass, force_N=0.0,
                                 lateral_push_mps=0.0, vertical_push_mps=0.0, step_adjustment=self.step_adjustment,
                                 period=self.period, target_accuracy=self.target_accuracy, t_settle=self.t_settle,
                                 log_period=self.log_period, **extra)

    def push_windows(self) -> list[tuple[float, float]]:
        base = self.base_params()
        return _single_supports(base.plan(base.load_terrain()), 0.0, self.push_steps)

    def sample(self, seed: int) -> dict:
        return sample_push(np.random.default_rng(seed), self.impulse_range, self.push_windows())

    def pip_params(self, sample: dict):
        return self.base_params().replace(
            lateral_push_mps=sample["impulse_Ns"] / self.mass,
            lateral_push_direction=tuple(float(v) for v in horizontal(sample["direction_deg"])),
            lateral_push_time=sample["time_s"])

    def run(self, seed: int) -> dict:
        from dcm_drake.experiments.pip import run_pip_scenario

        clock = _clock()
        params = self.sample(seed)
        summary = run_pip_scenario(self.pip_params(params), seed)
        fall = summary["fall_time"]
        outcome = {"success": not summary["fell"], "fell": summary["fell"], "fall_time": fall,
                   "time_to_failure_after_push": None if fall is None else fall - params["time_s"],
                   "fall_cause": summary["fall_reason"], "steps_taken": summary["steps_taken"],
                   "max_dcm_error": summary["max_dcm_error"], "max_foothold_error": summary["max_foothold_error"],
                   "steps_to_recover": summary["steps_to_recover"]}
        return _finish_result(params, outcome, clock, summary["simulated_time_s"])


# ---------------------------------------------------------------------------------------------
# the reduced model (model error)
# ---------------------------------------------------------------------------------------------
def growth_rate_closed_form(k_xi: float, b: float, k_f: float | None, d_m: float) -> float:
    """The largest real part of the eigenvalues of the reduced loop with mass error ``d_m``
    (49) and force lag ``k_f`` (44) (None: no lag, (51)). Per axis the characteristic
    polynomial is ``s^3 + k_f s^2 + mu k_f (1 + d)/b s + mu k_f d / b^2`` (``mu = 1 + d_m``,
    ``d = k_xi b``; for ``mu = 1`` that of (45))."""
    from dcm_drake.core import robustness as closed

    if k_f is None:
        return float(np.max(np.real(closed.mass_error_eigenvalues(k_xi, b, d_m))))
    mu, d = 1.0 + d_m, k_xi * b
    return float(np.max(np.real(np.roots([1.0, k_f, mu * k_f * (1.0 + d) / b, mu * k_f * d / b ** 2]))))


@dataclass(frozen=True)
class ReducedModelErrorSweep:
    """The reduced loop (:func:`~dcm_drake.builders.reduced_model.build_reduced_loop`)
    around a constant DCM reference ``dcm_desired`` from the point mass at rest at the
    origin (the default state: a DCM error of ``|dcm_desired|``), simulated ``horizon`` s.
    Parameters: ``d_m`` uniform over ``d_m_range``; the CoM offset uniform in direction,
    its length uniform in ``[0, com_offset_max]``; ``k_f / k_f,crit,stab`` log-uniform over
    ``k_f_ratio_range``. The measured growth rate is ``ln(E2 / E1) / (horizon / 2)`` with
    ``E1``, ``E2`` the largest distance of the true DCM from its equilibrium
    ``xi_d - delta_x`` (40) over the ``window`` s before ``horizon / 2`` and before
    ``horizon``. On 100 runs it agreed with the closed form to 0.024 1/s (2 % median,
    5 % largest relative difference: the other modes' transients in the windows) and had
    the closed form's sign in every run, down to ``k_f = 0.9994 k_f,crit,stab`` (rate
    4e-4 1/s); a 5 % change of ``k_f`` near the boundary changes the rate by 0.04 1/s.
    ``distance_to_equilibrium_end`` checks (40): it tends to 0 in the stable runs."""

    k_xi: float = 4.0
    delta_z_vrp: float = 0.8
    mass: float = 60.0
    g: float = 9.81
    d_m_range: tuple[float, float] = (-0.3, 0.3)
    com_offset_max: float = 0.03
    k_f_ratio_range: tuple[float, float] = (0.5, 2.0)
    dcm_desired: tuple[float, float, float] = (0.05, 0.05, 0.05)
    horizon: float = 20.0
    window: float = 3.0
    accuracy: float = 1e-4
    log_period: float = 0.01
    n_bins: int = 6
    n_ratio_bins: int = 6

    kind = "model-error"
    model = "reduced"
    label = "reduced"

    def __post_init__(self):
        cls = type(self).__name__
        for name in ("k_xi", "delta_z_vrp", "mass", "g", "horizon", "window", "accuracy", "log_period"):
            require_positive(f"{cls}.{name}", getattr(self, name))
        _range(f"{cls}.d_m_range", self.d_m_range, -0.95, 10.0)
        _range(f"{cls}.k_f_ratio_range", self.k_f_ratio_range, 1e-3, 1e3)
        require_finite(f"{cls}.com_offset_max", self.com_offset_max)
        if self.com_offset_max < 0:
            raise InvalidInputError(f"{cls}.com_offset_max", "must be >= 0 m", self.com_offset_max)
        if not self.window < self.horizon / 2:
            raise InvalidInputError(f"{cls}.window", f"must be < horizon / 2 = {self.horizon / 2:g} s", self.window)
        _count(f"{cls}.n_bins", self.n_bins)
        _count(f"{cls}.n_ratio_bins", self.n_ratio_bins)

    @property
    def b(self) -> float:
        from dcm_drake.core.dcm import dcm_time_constant

        return dcm_time_constant(self.delta_z_vrp, self.g)

    @property
    def k_f_crit(self) -> float:
        from dcm_drake.core.robustness import kf_crit_stab

        return kf_crit_stab(self.k_xi, self.b)

    @property
    def final_time(self) -> float:
        return self.horizon

    def sample(self, seed: int) -> dict:
        rng = np.random.default_rng(seed)
        d_m = float(rng.uniform(*self.d_m_range))
        direction = rng.normal(size=3)
        direction /= max(np.linalg.norm(direction), 1e-12)
        offset = float(rng.uniform(0.0, self.com_offset_max)) * direction
        lo, hi = np.log(self.k_f_ratio_range)
        ratio = float(np.exp(rng.uniform(lo, hi)))
        return {"d_m": d_m, "com_offset_m": offset.tolist(), "k_f": ratio * self.k_f_crit, "k_f_ratio": ratio}

    def prepare(self, seed: int) -> PreparedRun:
        from pydrake.systems.analysis import Simulator
        from pydrake.systems.framework import DiagramBuilder
        from pydrake.systems.primitives import LogVectorOutput

        from dcm_drake.builders.reduced_model import Perturbations, build_reduced_loop

        clock = _clock()
        params = self.sample(seed)
        loop = build_reduced_loop(k_xi=self.k_xi, mass=self.mass, delta_z_vrp=self.delta_z_vrp, g=self.g,
                                  dcm_desired=self.dcm_desired, perturbations=Perturbations(
                                      com_offset=tuple(params["com_offset_m"]), d_m=params["d_m"], k_f=params["k_f"]))
        builder = DiagramBuilder()
        loop = builder.AddNamedSystem("loop", loop)
        logger = LogVectorOutput(loop.GetOutputPort("dcm"), builder, self.log_period)
        diagram = builder.Build()
        simulator = Simulator(diagram)
        simulator.get_mutable_integrator().set_target_accuracy(self.accuracy)

        def finish(context) -> dict:
            log = logger.FindLog(context)
            t, xi = log.sample_times(), log.data().T
            equilibrium = np.asarray(self.dcm_desired) - np.asarray(params["com_offset_m"])
            e = np.linalg.norm(xi - equilibrium, axis=1)
            T = float(t[-1])
            e1, e2, rate = envelope_growth_rate(t, e, self.window)
            analytic = growth_rate_closed_form(self.k_xi, self.b, params["k_f"], params["d_m"])
            outcome = {"success": rate < 0.0, "stable_measured": rate < 0.0,
                       "stable_analytic": params["k_f"] > self.k_f_crit, "growth_rate_measured": rate,
                       "growth_rate_analytic": analytic, "envelope_half": e1, "envelope_end": e2,
                       "distance_to_equilibrium_end": float(e[-1])}
            return _finish_result(params, outcome, clock, T)

        return PreparedRun(simulator, finish)

    def run(self, seed: int) -> dict:
        prepared = self.prepare(seed)
        prepared.simulator.AdvanceTo(self.final_time)
        return prepared.finish(prepared.simulator.get_context())


# ---------------------------------------------------------------------------------------------
# rate tables
# ---------------------------------------------------------------------------------------------
def wilson_interval(k: int, n: int, z: float = 1.96) -> tuple[float, float] | None:
    """The Wilson score interval (95 %) of a success rate ``k / n``."""
    if n == 0:
        return None
    p = k / n
    den = 1.0 + z * z / n
    centre = (p + z * z / (2 * n)) / den
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / den
    lo, hi = max(0.0, centre - half), min(1.0, centre + half)
    return (0.0 if k == 0 else lo, 1.0 if k == n else hi)


def _rate_row(successes, extra: dict) -> dict:
    n, k = len(successes), int(np.sum(successes))
    return {**extra, "n": n, "successes": k, "rate": (k / n) if n else None, "ci95": wilson_interval(k, n)}


def sector_of(direction_deg: float, n_sectors: int) -> int:
    """Sector ``j`` is centred on ``j * 360 / n_sectors`` deg (0: forward, +x)."""
    width = 360.0 / n_sectors
    return int(math.floor((direction_deg % 360.0 + width / 2) / width)) % n_sectors


def sector_names(n_sectors: int) -> list[str]:
    if n_sectors == 8:
        return list(SECTOR_NAMES_8)
    return [f"{j * 360.0 / n_sectors:g} deg" for j in range(n_sectors)]


def _bin_index(values, edges) -> np.ndarray:
    return np.clip(np.searchsorted(edges, values, side="right") - 1, 0, len(edges) - 2)


def push_rates(runs: list[dict], scenario) -> dict:
    """Success rate (with Wilson 95 % intervals) per impulse bin, per direction sector and
    per (bin, sector), and overall."""
    ok = np.array([bool(r["outcome"]["success"]) for r in runs])
    magnitude = np.array([r["params"]["impulse_Ns"] for r in runs])
    direction = np.array([r["params"]["direction_deg"] for r in runs])
    edges = np.linspace(*scenario.impulse_range, scenario.n_bins + 1)
    bins = _bin_index(magnitude, edges)
    sectors = np.array([sector_of(d, scenario.n_sectors) for d in direction], dtype=int)
    width = 360.0 / scenario.n_sectors
    names = sector_names(scenario.n_sectors)
    failure_time = np.array([r["outcome"].get("time_to_failure_after_push") for r in runs], dtype=float)

    def mean_failure_time(mask):
        t = failure_time[mask & ~ok]
        t = t[np.isfinite(t)]
        return float(t.mean()) if len(t) else None

    by_bin = [_rate_row(ok[bins == i], {"impulse_Ns": [float(edges[i]), float(edges[i + 1])],
                                        "mean_time_to_failure_s": mean_failure_time(bins == i)})
              for i in range(scenario.n_bins)]
    by_sector = [_rate_row(ok[sectors == j], {"sector": names[j], "centre_deg": j * width,
                                              "range_deg": [j * width - width / 2, j * width + width / 2]})
                 for j in range(scenario.n_sectors)]
    cells = [[{"n": int(np.sum((bins == i) & (sectors == j))),
               "successes": int(np.sum(ok[(bins == i) & (sectors == j)]))} for j in range(scenario.n_sectors)]
             for i in range(scenario.n_bins)]
    return {"overall": _rate_row(ok, {}), "by_impulse": by_bin, "by_sector": by_sector,
            "by_impulse_and_sector": cells, "impulse_bin_edges_Ns": edges.tolist(), "sector_names": names}


def best_threshold(values, successes, success_above: bool = True) -> dict | None:
    """The threshold ``t`` on ``values`` that best separates the outcomes (success iff
    ``value > t``, or ``< t``): the midpoint of the best split, with its error count."""
    v = np.asarray(values, float)
    s = np.asarray(successes, bool)
    if len(v) == 0:
        return None
    order = np.argsort(v)
    v, s = v[order], s[order]
    best = None
    for i in range(len(v) + 1):  # split before index i
        below, above = s[:i], s[i:]
        errors = int(np.sum(below) + np.sum(~above)) if success_above else int(np.sum(~below) + np.sum(above))
        if best is None or errors < best[0]:
            best = (errors, i)
    errors, i = best
    t = v[0] if i == 0 else v[-1] if i == len(v) else 0.5 * (v[i - 1] + v[i])
    # one_sided: the best split leaves every run on one side (e.g. all succeeded)
    return {"threshold": float(t), "misclassified": errors, "n": int(len(v)), "one_sided": i in (0, len(v))}


def model_error_rates(runs: list[dict], scenario) -> dict:
    """Success rate per ``d_m`` bin (and, for the reduced model, per ``k_f / k_f,crit``
    bin and both); the empirical boundary (best threshold) next to the analytic one."""
    ok = np.array([bool(r["outcome"]["success"]) for r in runs])
    d_m = np.array([r["params"]["d_m"] for r in runs])
    edges = np.linspace(*scenario.d_m_range, scenario.n_bins + 1)
    bins = _bin_index(d_m, edges)
    out = {"overall": _rate_row(ok, {}),
           "by_d_m": [_rate_row(ok[bins == i], {"d_m": [float(edges[i]), float(edges[i + 1])]})
                      for i in range(scenario.n_bins)]}
    lagged = [r["params"].get("k_f_ratio") is not None for r in runs]
    if getattr(scenario, "k_f_ratio_range", None) is not None and all(lagged):
        ratio = np.array([r["params"]["k_f_ratio"] for r in runs])
        redges = np.geomspace(*scenario.k_f_ratio_range, scenario.n_ratio_bins + 1)
        rbins = _bin_index(ratio, redges)
        out["by_k_f_ratio"] = [_rate_row(ok[rbins == i], {"k_f_ratio": [float(redges[i]), float(redges[i + 1])]})
                               for i in range(scenario.n_ratio_bins)]
        out["by_d_m_and_k_f_ratio"] = [[{"n": int(np.sum((bins == i) & (rbins == j))),
                                         "successes": int(np.sum(ok[(bins == i) & (rbins == j)]))}
                                        for j in range(scenario.n_ratio_bins)] for i in range(scenario.n_bins)]
        lag = {"analytic_k_f_ratio": 1.0, "k_f_crit_stab": scenario.k_f_crit, "k_xi": scenario.k_xi, "b": scenario.b,
               "empirical_k_f_ratio": best_threshold(ratio, ok),
               "empirical_k_f_ratio_by_d_m": [best_threshold(ratio[bins == i], ok[bins == i])
                                              for i in range(scenario.n_bins)]}
        if lag["empirical_k_f_ratio"] is not None:
            # the d_m boundary where the lag is not what fails the run
            fast = ratio > lag["empirical_k_f_ratio"]["threshold"]
            lag["empirical_d_m_above_k_f_ratio_threshold"] = best_threshold(d_m[fast], ok[fast])
    else:
        lag = {"k_f": "none (no force lag)"}
    if runs and "growth_rate_measured" in runs[0]["outcome"]:  # the reduced loop, the standing humanoid
        analytic = np.array([bool(r["outcome"]["stable_analytic"]) for r in runs])
        resolved = np.array([r["outcome"].get("growth_rate_resolved", True) for r in runs], bool)
        difference = np.abs(np.array([r["outcome"]["growth_rate_measured"] - r["outcome"]["growth_rate_analytic"]
                                      for r in runs]))[resolved]
        lag.update({"measured_vs_analytic_stability_agree": int(np.sum(ok == analytic)),
                    "growth_rate_compared_runs": int(np.sum(resolved)),
                    "growth_rate_max_abs_difference": float(np.max(difference)) if len(difference) else None,
                    "growth_rate_median_abs_difference": float(np.median(difference)) if len(difference) else None})
    if scenario.model == "reduced":
        out["boundary"] = lag
    else:
        z = np.array([r["outcome"]["dcm_error_z_end"] for r in runs])
        zp = np.array([r["outcome"]["predicted_dcm_error_z"] for r in runs])
        diff = np.array([r["outcome"].get("stationary_error_difference", np.nan) for r in runs])
        out["boundary"] = {
            "analytic": "the reduced model is stable for every d_m > -1 (50) and for k_f > k_f,crit,stab (46); "
                        "the stationary error of the true DCM is d_m g b / ((1 + d_m) k_xi) z - delta_x (40, 43)",
            **lag,
            "empirical_d_m": best_threshold(d_m, ok),
            "stationary_z_error_max_abs_difference_walked": (float(np.max(np.abs(z[ok] - zp[ok])))
                                                             if np.any(ok) else None),
            "stationary_error_max_difference_walked": (float(np.nanmax(diff[ok])) if np.any(ok) else None),
            "stationary_error_median_difference_walked": (float(np.nanmedian(diff[ok])) if np.any(ok) else None)}
    return out


def measured_runs(runs: list[dict]) -> list[dict]:
    """The runs that did not raise (:func:`~dcm_drake.experiments.monte_carlo.error_result`)."""
    return [r for r in runs if not is_error(r)]


def rates(runs: list[dict], scenario) -> dict:
    """The rate tables of the runs that did not raise; those that did are listed under
    ``errors`` (index, seed, message)."""
    measured = measured_runs(runs)
    out = push_rates(measured, scenario) if scenario.kind == "pushes" else model_error_rates(measured, scenario)
    out["errors"] = [{"index": r.get("index"), "seed": r.get("seed"), "error": r["outcome"]["error"]}
                     for r in runs if is_error(r)]
    return out


# ---------------------------------------------------------------------------------------------
# sweeps: variants, timing, files
# ---------------------------------------------------------------------------------------------
def sweep_scenarios(kind: str, model: str, step_adjustment: str = "both", **fields) -> list:
    """The scenarios (variants) of sweep ``kind`` on ``model``; ``fields`` override the
    scenario fields (e.g. ``impulse_range``)."""
    if kind not in KINDS:
        raise InvalidInputError("kind", f"must be one of {', '.join(KINDS)}", kind)
    if model not in MODELS[kind]:
        raise InvalidInputError("model", f"must be one of {', '.join(MODELS[kind])} for the {kind} sweep", model)
    if step_adjustment not in STEP_ADJUSTMENT_CHOICES:
        raise InvalidInputError("step_adjustment", f"must be one of {', '.join(STEP_ADJUSTMENT_CHOICES)}",
                                step_adjustment)
    if kind == "pushes" and model == "pip":
        flags = {"on": [True], "off": [False], "both": [True, False]}[step_adjustment]
        return [PipPushSweep(step_adjustment=f, **fields) for f in flags]
    if (kind, model) == ("model-error", "humanoid"):
        return [HumanoidModelErrorSweep(**fields), HumanoidStandingModelErrorSweep(**fields)]
    cls = {("pushes", "humanoid"): HumanoidPushSweep, ("model-error", "reduced"): ReducedModelErrorSweep}[(kind, model)]
    return [cls(**fields)]


def _timing(runs: list[dict], wall: float) -> dict:
    cpu = np.array([r["cpu_s"] for r in runs])
    sim = np.array([r["simulated_s"] for r in runs])
    return {"wall_s": wall, "cpu_s_sum_of_runs": float(cpu.sum()), "cpu_s_per_run_mean": float(cpu.mean()),
            "cpu_s_per_run_median": float(np.median(cpu)), "cpu_s_per_run_max": float(cpu.max()),
            "simulated_s_per_run_mean": float(sim.mean()),
            "cpu_s_per_simulated_s": float(cpu.sum() / sim.sum()) if sim.sum() > 0 else None}


def run_sweep(kind: str, model: str, runs: int, seed: int = 0, *, backend: str = "drake", jobs: int = 1,
              scheduler: str | None = None, step_adjustment: str = "both", scenarios=None,
              progress=None) -> dict:
    """Run every variant of a sweep (``scenarios``: default :func:`sweep_scenarios`), each
    with ``runs`` runs of the same seeds; returns the content of ``sweep.json``.
    ``progress(label, done, total, result)``."""
    scenarios = sweep_scenarios(kind, model, step_adjustment) if scenarios is None else list(scenarios)
    variants = {}
    for scenario in scenarios:
        report = None if progress is None else (lambda d, n, r, s=scenario: progress(s.label, d, n, r))
        wall = time.perf_counter()
        results = run_monte_carlo(scenario, runs, seed, backend=backend, jobs=jobs, scheduler=scheduler,
                                  progress=report)
        wall = time.perf_counter() - wall
        variants[scenario.label] = {"scenario": _jsonable(dataclasses.asdict(scenario)),
                                    "scenario_class": type(scenario).__name__, "rates": rates(results, scenario),
                                    "timing": _timing(results, wall), "runs": results}
    return _jsonable({"sweep": kind, "model": model, "runs_per_variant": runs, "seed": seed, "backend": backend,
                      "jobs": jobs, "scheduler": scheduler, "seed_rule": SEED_RULE, "versions": _versions(),
                      "variants": variants})


def _versions() -> dict:
    from importlib.metadata import PackageNotFoundError, version

    out = {}
    for name in ("dcm_drake", "drake", "numpy", "dask", "distributed"):
        try:
            out[name] = version(name)
        except PackageNotFoundError:
            pass
    return out


def scenario_from_sweep(variant: dict):
    """The scenario of a ``sweep.json`` variant (to replay a run: ``scenario.run(seed)``)."""
    cls = {c.__name__: c for c in (HumanoidPushSweep, HumanoidModelErrorSweep, HumanoidStandingModelErrorSweep,
                                   PipPushSweep, ReducedModelErrorSweep)}[variant["scenario_class"]]
    fields = {k: (tuple(v) if isinstance(v, list) else v) for k, v in variant["scenario"].items()}
    return cls(**fields)


def write_sweep(sweep: dict, out: Path) -> list[Path]:
    """``out/sweep.json`` and ``out/sweep.png``; returns the paths."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    path = out / "sweep.json"
    path.write_text(json.dumps(sweep, indent=1))
    png = out / "sweep.png"
    plot_sweep(sweep, png)
    return [path, png]


def format_rates(sweep: dict) -> str:
    """The rate tables as text."""
    lines = []
    for label, v in sweep["variants"].items():
        t, r = v["timing"], v["rates"]
        o = r["overall"]
        lines.append(f"{sweep['sweep']} sweep, {label}: {o['successes']}/{o['n']} succeeded "
                     f"({100 * o['rate']:.1f} %); {t['cpu_s_per_run_mean']:.2f} s CPU per run (mean), "
                     f"{t['wall_s']:.1f} s wall for the sweep ({sweep['backend']}, {sweep['jobs']} job(s))")
        if r.get("errors"):
            lines.append(f"  {len(r['errors'])} run(s) raised and are left out of the rates: "
                         + "; ".join(f"run {e['index']} (seed {e['seed']}): {e['error'][:200]}" for e in r["errors"]))
        rows = [("impulse [N s]", "by_impulse", "impulse_Ns"), ("direction", "by_sector", "sector"),
                ("d_m", "by_d_m", "d_m"), ("k_f / k_f,crit", "by_k_f_ratio", "k_f_ratio")]
        for title, key, field_name in rows:
            if key not in r:
                continue
            timed = "mean_time_to_failure_s" in r[key][0]
            lines.append(f"  {title:>16}      n  success  rate    95 % interval" +
                         ("   failures: mean time to failure after the push" if timed else ""))
            for row in r[key]:
                value = row[field_name]
                name = value if isinstance(value, str) else f"{value[0]:.3g} .. {value[1]:.3g}"
                rate = "  -  " if row["rate"] is None else f"{row['rate']:.2f}"
                ci = "" if row["ci95"] is None else f"[{row['ci95'][0]:.2f}, {row['ci95'][1]:.2f}]"
                tf = row.get("mean_time_to_failure_s")
                tf = "" if tf is None else f"{tf:.2f} s"
                lines.append(f"  {name:>16} {row['n']:6d} {row['successes']:8d}  {rate:5}   {ci:14} {tf}".rstrip())
        if "boundary" in r:
            b = r["boundary"]
            if "empirical_k_f_ratio" in b and b["empirical_k_f_ratio"]:
                e = b["empirical_k_f_ratio"]
                what = "stability boundary" if "measured_vs_analytic_stability_agree" in b else "walks iff"
                lines.append(f"  {what}: k_f / k_f,crit,stab > {e['threshold']:.3f} measured "
                             f"({e['misclassified']} of {e['n']} runs on the wrong side), 1 analytic (46) "
                             f"(k_f,crit,stab = {b['k_f_crit_stab']:.4f} 1/s)")
            if "measured_vs_analytic_stability_agree" in b:
                lines.append(f"  measured and analytic stability agree in {b['measured_vs_analytic_stability_agree']} "
                             f"of {o['n']} runs" + ("" if b["growth_rate_max_abs_difference"] is None else
                                                   f"; growth rates ({b['growth_rate_compared_runs']} runs) differ "
                                                   f"by {b['growth_rate_median_abs_difference']:.2e} 1/s (median), "
                                                   f"{b['growth_rate_max_abs_difference']:.2e} 1/s (max)"))
            verb = "stable" if "measured_vs_analytic_stability_agree" in b else "walks"
            e = b.get("empirical_d_m_above_k_f_ratio_threshold") or b.get("empirical_d_m")
            if e:
                among = (f"among the {e['n']} runs with k_f / k_f,crit,stab above that, "
                         if "empirical_d_m_above_k_f_ratio_threshold" in b else "")
                split = (f"{e['n'] - e['misclassified']} of {e['n']} {'' if verb == 'walks' else 'are '}{verb} "
                         f"over the whole d_m range" if e.get("one_sided") else
                         f"{verb} iff d_m > {e['threshold']:.3f} (measured, {e['misclassified']} of {e['n']} runs "
                         "on the wrong side)")
                lines.append(f"  {among}{split}; the reduced model is stable for all d_m > -1 (50)")
            if b.get("stationary_error_max_difference_walked") is not None:
                lines.append(f"  successful runs: |xi - xi_d| at the end vs the prediction d_m g b / ((1 + d_m) k_xi) z "
                             f"- delta_x (40, 43): median {1e3 * b['stationary_error_median_difference_walked']:.1f} "
                             f"mm, max {1e3 * b['stationary_error_max_difference_walked']:.1f} mm apart")
    return "\n".join(lines)


# ---------------------------------------------------------------------------------------------
# plots
# ---------------------------------------------------------------------------------------------
def plot_sweep(sweep: dict, path: Path) -> None:
    if sweep["sweep"] == "pushes":
        plot_push_sweep(sweep, path)
    else:
        plot_model_error_sweep(sweep, path)


def _errorbars(rows, key):
    centres, rate, lo, hi = [], [], [], []
    for row in rows:
        if not row["n"]:
            continue
        centres.append(0.5 * (row[key][0] + row[key][1]))
        rate.append(row["rate"])
        lo.append(max(0.0, row["rate"] - row["ci95"][0]))
        hi.append(max(0.0, row["ci95"][1] - row["rate"]))
    return np.array(centres), np.array(rate), np.array([lo, hi])


def plot_push_sweep(sweep: dict, path: Path) -> None:
    """Success rate vs impulse (95 % intervals) and a polar plot of the direction sectors
    (all runs, and the runs of the upper half of the impulse range)."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig = plt.figure(figsize=(13, 5.2))
    ax = fig.add_subplot(1, 2, 1)
    polar = fig.add_subplot(1, 2, 2, projection="polar")
    colors = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    for k, (label, v) in enumerate(sweep["variants"].items()):
        c = colors[k % len(colors)]
        r = v["rates"]
        x, y, err = _errorbars(r["by_impulse"], "impulse_Ns")
        ax.errorbar(x, y, yerr=err, marker="o", capsize=3, color=c,
                    label=f"{label} ({r['overall']['n']} runs)")
        scenario = v["scenario"]
        n = scenario["n_sectors"]
        width = 2 * np.pi / n
        theta = np.arange(n) * width
        rates_all = np.array([row["rate"] if row["rate"] is not None else np.nan for row in r["by_sector"]])
        lo, hi = scenario["impulse_range"]
        upper = [run for run in measured_runs(v["runs"]) if run["params"]["impulse_Ns"] >= 0.5 * (lo + hi)]
        up = np.full(n, np.nan)
        for j in range(n):
            sel = [run["outcome"]["success"] for run in upper if sector_of(run["params"]["direction_deg"], n) == j]
            up[j] = np.mean(sel) if sel else np.nan
        closed = np.append(theta, theta[0])
        polar.plot(closed, np.append(rates_all, rates_all[0]), "-o", color=c, label=f"{label}: all impulses")
        polar.plot(closed, np.append(up, up[0]), "--s", color=c, ms=4,
                   label=f"{label}: impulse >= {0.5 * (lo + hi):g} N s")
    ax.set_xlabel("push impulse [N s]")
    ax.set_ylabel("success rate")
    ax.set_ylim(-0.05, 1.05)
    ax.grid(True, alpha=0.3)
    ax.legend(loc="lower left", fontsize=8)
    ax.set_title("success rate per impulse bin (95 % Wilson intervals)")
    polar.set_theta_zero_location("N")  # forward (+x) up, left (+y) to the left
    n = next(iter(sweep["variants"].values()))["scenario"]["n_sectors"]
    polar.set_xticks(np.arange(n) * 2 * np.pi / n)
    polar.set_xticklabels(sector_names(n), fontsize=8)
    polar.set_ylim(0, 1.0)
    polar.set_rlabel_position(200)
    polar.set_title("success rate per push direction (forward up, left to the left)", fontsize=10)
    polar.legend(loc="upper left", bbox_to_anchor=(1.02, 1.0), fontsize=7)
    fig.suptitle(f"{sweep['model']} push sweep: {sweep['runs_per_variant']} runs per variant, seed {sweep['seed']}")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def plot_model_error_sweep(sweep: dict, path: Path) -> None:
    """One row per variant. Left: its runs in the ``(d_m, k_f / k_f,crit,stab)`` plane
    (success: circle, failure: cross; runs without lag in the top row) with the analytic
    boundary (46). Right, for the reduced loop and the standing humanoid: measured vs
    closed-form growth rate; for the walking humanoid: the walked runs' DCM error at the
    end vs the prediction (40) + (43), per axis."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import matplotlib.ticker

    variants = list(sweep["variants"].items())
    fig, axes = plt.subplots(len(variants), 2, figsize=(13, 5.0 * len(variants)), squeeze=False)
    for (label, v), (ax, ax2) in zip(variants, axes):
        runs, scenario = measured_runs(v["runs"]), v["scenario"]
        d_m = np.array([r["params"]["d_m"] for r in runs])
        ok = np.array([r["outcome"]["success"] for r in runs], bool)
        ratio = np.array([np.nan if r["params"].get("k_f_ratio") is None else r["params"]["k_f_ratio"]
                          for r in runs], float)
        top = 1.3 * scenario["k_f_ratio_range"][1] if scenario.get("k_f_ratio_range") else 3.0
        y = np.where(np.isnan(ratio), top, ratio)
        walking = "growth_rate_measured" not in (runs[0]["outcome"] if runs else {})
        ax.scatter(d_m[ok], y[ok], marker="o", facecolors="none", edgecolors="tab:green",
                   label="walked" if walking else "stable (measured)")
        ax.scatter(d_m[~ok], y[~ok], marker="x", color="tab:red",
                   label="fell / diverged" if walking else "unstable (measured)")
        ax.axhline(1.0, color="k", lw=1.5, label="analytic: k_f = k_f,crit,stab (46)")
        ax.axhline(top, color="0.7", lw=0.8, ls=":")
        ax.set_yscale("log")
        ax.yaxis.set_major_formatter(matplotlib.ticker.ScalarFormatter())
        ax.yaxis.set_minor_formatter(matplotlib.ticker.NullFormatter())
        ticks = [t for t in (0.5, 0.7, 1.0, 1.5, 2.0, 3.0, 5.0, 10.0, 20.0, 50.0) if t < top / 1.2]
        ax.set_yticks(ticks + [top])
        ax.set_yticklabels([f"{t:g}" for t in ticks] + ["no lag"])
        lo, hi = scenario["d_m_range"]
        ax.set_xlim(lo - 0.02, hi + 0.02)
        ax.set_xlabel("mass estimate error d_m")
        ax.set_ylabel("force lag k_f / k_f,crit,stab")
        ax.grid(True, alpha=0.3, which="both")
        ax.legend(loc="lower right", fontsize=7)
        ax.set_title(f"{label}: the (d_m, k_f) plane (CoM offsets up to {1e3 * scenario['com_offset_max']:g} mm)")
        if not walking:
            a = np.array([r["outcome"]["growth_rate_analytic"] for r in runs])
            m = np.array([r["outcome"]["growth_rate_measured"] for r in runs])
            resolved = np.array([r["outcome"].get("growth_rate_resolved", True) for r in runs], bool)
            ax2.scatter(a[resolved], m[resolved], c=np.where(ok[resolved], "tab:green", "tab:red"), s=14,
                        label="stable (green) / unstable (red)")
            if np.any(~resolved):
                ax2.scatter(a[~resolved], m[~resolved], color="0.65", s=10,
                            label="ended early, or converged below the resolution (not compared)")
            if np.any(resolved):
                span = [min(a[resolved].min(), m[resolved].min()), max(a[resolved].max(), m[resolved].max())]
                ax2.plot(span, span, "k-", lw=0.8, label="measured = closed form")
            ax2.axhline(0, color="0.6", lw=0.6)
            ax2.axvline(0, color="0.6", lw=0.6)
            ax2.set_xlabel("closed-form growth rate max Re(lambda) [1/s]")
            ax2.set_ylabel("measured growth rate of the DCM error envelope [1/s]")
            ax2.set_title(f"{label}: growth rate of the DCM error")
        else:
            measured = np.array([r["outcome"]["dcm_error_end_vector"] for r in runs], float).reshape(-1, 3)
            predicted = np.array([r["outcome"]["predicted_dcm_error_end_vector"] for r in runs],
                                 float).reshape(-1, 3)
            for i, (axis, colour) in enumerate(zip("xyz", ("tab:blue", "tab:orange", "tab:purple"))):
                ax2.scatter(1e3 * predicted[ok, i], 1e3 * measured[ok, i], s=16, color=colour,
                            label=f"walked: {axis}")
            if np.any(ok):
                span = 1e3 * np.array([min(predicted[ok].min(), measured[ok].min()),
                                       max(predicted[ok].max(), measured[ok].max())])
                ax2.plot(span, span, "k-", lw=0.8, label="measured = predicted")
            ax2.set_xlabel("predicted d_m g b / ((1 + d_m) k_xi) z - delta_x (40, 43) [mm]")
            ax2.set_ylabel("measured xi - xi_d at the end [mm]")
            ax2.set_title(f"{label}: stationary DCM error of the walked runs")
        ax2.grid(True, alpha=0.3)
        ax2.legend(loc="best", fontsize=8)
    fig.suptitle(f"{sweep['model']} model-error sweep: {sweep['runs_per_variant']} runs per variant, "
                 f"seed {sweep['seed']}")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
