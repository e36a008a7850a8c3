"""Section VI on the whole-body loop: the standing humanoid's closed loop linearized.

The diagram of :func:`~dcm_drake.builders.humanoid_walk.build_humanoid_walk` (discrete
``MultibodyPlant`` with SAP contact, estimator, DCM controller, force-mapping QP, and
the model errors of ``WalkSettings``) standing in double support is linearized about its
equilibrium, and its spectrum is compared with the closed forms of
:mod:`dcm_drake.core.robustness`.

Method
------
Drake's ``Linearize`` cannot pass through the loop (its Python systems have no AutoDiff
and the QP is solved by an iterative solver), so the *discrete closed-loop map over one
control period* is linearized numerically:

- The map (:class:`ClosedLoopTick`) is Drake's own ``Simulator`` advanced by one control
  period from a tick time, from a context whose state is set (the initialization events
  suppressed): whatever events the diagram holds in that period run as they do in a
  simulation. The replayed tick reproduces a continuous simulation bit for bit (tested).
- The state is all of it: the plant's ``q, v`` and every numeric discrete state of the
  controller, except the mode logic (walking state machine, swing latch), which is held:
  standing in double support, the contact active set is fixed. Controller states that
  influence nothing (logs, the QP's status and planned forces) and states whose value is
  not reproducible (measured solve times) drop out (:func:`~dcm_drake.core.linearization.passive_states`).
- The floating base's quaternion is perturbed in the tangent space: ``q = q* + N(q*) dq``
  then normalized; ``dq = N(q*)^+ (q - q*)`` back (``MapVelocityToQDot`` /
  ``MapQDotToVelocity``), so the state is ``[dq (nv), dv (nv), controller]``.
- Central differences. The QP is solved with Clarabel (interior point, no warm start,
  tolerances ~1e-8) instead of OSQP at 1e-3 (``WalkSettings.solver``): OSQP's error would
  be far above the differences. Steps: ``STEP`` = 3e-6 on the plant's ``dq, dv``;
  ``CONTROLLER_STEP max(1, |x|)`` (1e-3 relative) on the controller's states (torques,
  forces). The latter must be larger: at an equilibrium the plant's contact solver (SAP)
  starts from a velocity that already meets its stopping tolerance when only the applied
  torques change a little and returns it unchanged -- a torque step of 1e-4 N m or less
  moves nothing (a zero difference quotient). Step study at k_xi = 4
  (:func:`step_study`, in the JSON): plant steps 3e-7 / 3e-5 change the Jacobian by
  5e-4 / 2e-3 relative (noise ``~1/h`` below, truncation ``~h^2`` above) and the six
  modes by 6e-6 / 5e-4; controller steps 1e-2 change both by 1e-7, 1e-4 shifts a mode by
  7 % (SAP's dead band).
- Continuous eigenvalues ``log(mu) / T``. The equilibrium is found from a settled
  standing state by Newton on the map in the modal basis; a few modes are *neutral*
  (``|lambda| < NEUTRAL_RATE``): the feet slide under a fixed CoM (SAP's regularized
  friction has no restoring force for the sole position, and the QP constrains the
  feet's acceleration only), and the map has no isolated fixed point along them.
- Modes of (33): identified by residues of a push / a CoM shift per axis
  (:func:`~dcm_drake.core.linearization.identify_modes`), with the pushes and shifts
  contact-consistent (through the inverse inertia with both soles held).

Model errors: the equilibrium shift of the true DCM under a CoM measurement offset (40)
and a mass estimate error (43): one Newton step of the perturbed loop from the nominal
equilibrium with the nominal Jacobian (first order in the error; iterating that chord
step diverged for the 1 cm CoM offset, the QP failing at the fourth step, so the figure
is the first step); ``k_f,crit,stab`` by bisection on the
linearized spectrum of the loop with the force lag (44) against (46). The lag enters the
map only through the lag's own update ``F+ = a F + (1 - a) F_c`` (``a = exp(-k_f T)``), so
the Jacobian at one ``k_f`` gives it at every ``k_f`` (:func:`with_force_lag`; checked
against direct linearizations). Simulation check: for one stable and one unstable
``k_f`` a small DCM perturbation is simulated and its growth rate (matrix-pencil fit of
the simulated DCM error) compared with the dominant DCM-visible eigenvalue.

Measured (the shipped humanoid, b = 0.2914 s; ``dcm-walk robustness --humanoid``)
----------------------------------------------------------------------------------
- After issue 28's load-share change (the double support's split follows the commanded
  eCMP), at k_xi = 4: the DCM modes -4.144 (x), -4.1455 (y), -4.109 (z), within 3.7 %;
  ``k_f,crit,stab`` 1.8640, 0.92 % above (46)'s 1.8471; simulated growth rates +0.3378 and
  -0.7945 1/s against the dominant eigenvalues +0.3371 +- 2.806i and -0.7961 +- 4.860i
  (0.2 %). The y mode now matches x: the 9.9 % anomaly below went with the change. The
  figures below are from before it (the other gains not re-measured).
- The DCM and CoM modes of (33) are within 1 % for k_xi = 2 and 8 (every axis). At
  k_xi = 4 the CoM modes are within 2.1 %, the DCM modes within 3.6 % (x) and 2.7 % (z),
  and the y DCM mode is 9.9 % off (-4.396): it meets a cluster of whole-body modes at
  -4.9..-5.0 1/s, present at every gain, in which the robot tilts on its feet (sole
  rotation about 1 rad per metre of mass-weighted motion, CoM content 0.88-0.93). Only
  at k_xi = 4 does the DCM mode come within 1 1/s of them; the y DCM mode and one of them
  repel (-4.396 and -4.636), and the DCM response to a lateral push splits between the
  two (residue shares 61 % / 35 %, ``dcm_response_modes``). Whole-body (33) of that
  axis, restricted to its two modes (``centroidal_matrix``): ``[[-3.426, 3.418],
  [0.019, -4.328]]`` against ``[[-3.432, 3.432], [0, -4]]``. With the sole spheres' point-contact
  stiffness set to 1e7 N/m (a robot config with a modified URDF) the mode moves by
  0.3 %: the contact compliance does not set it (at 1e5 N/m the x and y DCM modes turn
  complex). x and z are coupled by the legs
  (their DCM responses share the modes -4.144 and -4.109).
- Besides the six: six neutral foot-slip modes (``|lambda| < 1e-5`` 1/s); the slowest
  other mode is the arms' posture at -0.456 1/s. No unstable mode.
- ``k_f,crit,stab`` 2.1-2.6 % above (46) (1.2895 / 1.8861 / 2.4630 against 1.2636 /
  1.8471 / 2.4015 1/s).
- Equilibrium shifts: CoM offset (40) within 1.4 % per component; mass error (43) within
  0.1 % of its first-order term ``d_m g b / k_xi`` (the linearized shift is first order;
  the exact (43) is 4.9 % lower at d_m = 0.05).
- Simulated growth rates (k_xi = 4, k_f = 0.5 and 2 k_f,crit,stab): +0.3344 and
  -0.8143 1/s against the dominant eigenvalues +0.3337 +- 2.819i and -0.8158 +- 4.881i
  (0.2 %).
- Runtime of ``dcm-walk robustness --humanoid``: 78-97 s CPU (one process, one core;
  two runs) for the three gains with the simulation check and the step study; 320-340 s
  wall on a machine whose 2 cores carried a load average of 11 at the time.
"""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np
from matplotlib.ticker import NullFormatter, ScalarFormatter
from pydrake.systems.analysis import InitializeParams, Simulator

from dcm_drake.core import robustness as closed
from dcm_drake.core.linearization import continuous_eigenvalues, matrix_pencil, modal_fixed_point_step, modal_residues
from dcm_drake.errors import InvalidInputError
from dcm_drake.experiments.whole_body_loop import (  # the loop, its linearization and their constants
    AXES,
    CONTROLLER_STEP,
    NEUTRAL_RATE,
    SETTLE_TIME,
    SOLVER,
    STEP,
    FullState,
    Linearization,
    Loop,
    bisect_kf_crit,
    central_jacobian,
    centroidal,
    centroidal_matrices,
    complex_pair,
    describe_mode,
    lag_coefficient,
    linearize,
    true_dcm_error,
    with_force_lag,
)
from dcm_drake.visualization.figures import subplots

K_XI_VALUES = (2.0, 4.0, 8.0)
COM_OFFSET = (0.01, -0.01, 0.005)  # delta_x [m], eq. (37)
MASS_ERROR = 0.05  # d_m, eq. (49)
KF_REFERENCE = 20.0  # [1/s] the lag of the linearized loop from which every k_f is derived
KF_SIM_RATIOS = (0.5, 2.0)  # simulated k_f / k_f,crit,stab (linearized): unstable, stable
SIM_HORIZON = 4.0  # [s]
SIM_SAMPLE = 0.01  # [s]
SIM_FIT_START = 0.3  # [s] the fit starts after the fast transients
SIM_PUSH_DCM = 2e-3  # [m] initial DCM error (x) of the simulated perturbation
PENCIL_ORDER = 8
SIM_K_XI = 4.0



def _rel(value: float, reference: float) -> float:
    return float(abs(value - reference) / abs(reference))


def equilibrium_shift(nominal: Loop, robot=None, **error) -> dict:
    """The true DCM's stationary error under a model error (``WalkSettings`` keyword),
    linearized: one Newton step for the fixed point of the perturbed loop, from the
    nominal equilibrium with the nominal Jacobian, ``dz = -(A_d - I)^-1 (f_err(x*) - x*)``
    (neutral modes left out). ``linearized``: the DCM change ``C_xi dz``; ``evaluated``:
    the true DCM error of the state ``x* + dz``. (Iterating the chord step diverged for
    the 1 cm CoM offset: the QP failed at the fourth step.)"""
    loop = Loop(nominal.k_xi, robot, **error)
    x0 = loop.state_from(nominal, nominal.x)
    r = loop.tick.local(x0, loop.tick.step(x0))[nominal.lin.keep]
    dz, drift = modal_fixed_point_step(nominal.lin.A_d, r, NEUTRAL_RATE * loop.tick.period)
    full = np.zeros(loop.tick.n)
    full[nominal.lin.keep] = dz
    cent = nominal.centroidal()
    _, Cxi = cent.rows(nominal.tick.n, nominal.tick.nv, nominal.lin.keep)
    e0 = nominal.dcm_error(nominal.x)
    return {"linearized": (e0 + Cxi @ dz).tolist(), "evaluated": loop.dcm_error(loop.tick.retract(x0, full)).tolist()}


def run_case(k_xi: float, robot=None, guess: tuple | None = None) -> tuple[dict, Loop, Loop]:
    """Every figure of one gain: the nominal spectrum and its modes, ``k_f,crit,stab``,
    the equilibrium shifts. ``guess``: ``(loop, state)`` to start the equilibrium search
    from (otherwise the robot stands ``SETTLE_TIME`` s first)."""
    t0 = time.perf_counter()
    nominal = Loop(k_xi, robot)
    x0 = nominal.settle() if guess is None else nominal.state_from(*guess)
    nominal.solve(x0)
    b = nominal.b
    spectrum = nominal.spectrum()
    cent = nominal.centroidal()
    n, nv = nominal.tick.n, nominal.tick.nv
    dcm, com = spectrum.mode("dcm"), spectrum.mode("com")
    max_other, i_other = spectrum.max_real()
    max_non_neutral, i_non_neutral = spectrum.max_real(exclude_neutral=True)
    lag = Loop(k_xi, robot, force_lag_k_f=KF_REFERENCE)
    lag.solve(lag.state_from(nominal, nominal.x))
    rows = [int(np.flatnonzero(lag.lin.keep == j)[0]) for j in lag.tick.offsets("force_lag")]
    formula_kf = closed.kf_crit_stab(k_xi, b)
    kf = bisect_kf_crit(lag.lin.A_d, rows, KF_REFERENCE, lag.tick.period, formula_kf)
    shift_offset = equilibrium_shift(nominal, robot, com_estimate_offset=COM_OFFSET)
    shift_mass = equilibrium_shift(nominal, robot, mass_estimate_error=MASS_ERROR)
    case = {
        "k_xi": float(k_xi), "b": b,
        "eig_dcm_mode": [complex_pair(z) for z in dcm],
        "eig_com_mode": [complex_pair(z) for z in com],
        "eig_formula": {"dcm": -float(k_xi), "com": -1.0 / b},
        "relative_error_dcm_mode": [_rel(z.real, -k_xi) for z in dcm],
        "relative_error_com_mode": [_rel(z.real, -1.0 / b) for z in com],
        "residue_share_dcm_mode": [spectrum.matches[f"dcm_{a}"].share for a in AXES],
        "residue_share_com_mode": [spectrum.matches[f"com_{a}"].share for a in AXES],
        "dcm_response_modes": [spectrum.response_modes(f"dcm_{a}") for a in AXES],
        "dcm_competing_mode": [describe_mode(nominal.walk, spectrum, nominal.lin, spectrum.competitor(f"dcm_{a}"),
                                             n, nv, cent) for a in AXES],
        "centroidal_matrix": centroidal_matrices(spectrum, nominal.lin, cent, n, nv),
        "centroidal_matrix_formula": closed.nominal_matrix(k_xi, b)[np.ix_([0, 3], [0, 3])].tolist(),
        "max_real_other": max_other,
        "max_real_other_mode": describe_mode(nominal.walk, spectrum, nominal.lin, i_other, n, nv, cent),
        "max_real_other_non_neutral": max_non_neutral,
        "least_damped_non_neutral_mode": describe_mode(nominal.walk, spectrum, nominal.lin, i_non_neutral, n, nv,
                                                       cent),
        "neutral_modes": {"count": int(len(spectrum.neutral)),
                          "max_abs": float(np.max(np.abs(spectrum.eigenvalues[spectrum.neutral])))
                          if len(spectrum.neutral) else 0.0},
        "kf_crit_stab": {"linearized": kf["value"], "formula": formula_kf},
        "equilibrium_shift": {
            "com_offset": {"delta_x": list(COM_OFFSET), **shift_offset,
                           "formula": closed.stationary_error_com_offset(COM_OFFSET, k_xi, b).tolist()},
            "mass_error": {"d_m": MASS_ERROR, **shift_mass,
                           "formula": closed.stationary_error_gravity_compensation(
                               MASS_ERROR, k_xi, b, nominal.walk.settings.controller_g).tolist(),
                           # the linearized shift is first order in d_m: (43) with the unaccounted
                           # force d_m m g against the true mass's spring, d_m g b / k_xi
                           "formula_first_order": closed.stationary_error_force(
                               [0.0, 0.0, MASS_ERROR * nominal.walk.settings.controller_g], 1.0, k_xi, b).tolist()}},
        "states": {"linearized": int(len(nominal.lin.keep)), "total": int(n),
                   "passive": len(nominal.lin.dropped_passive), "unreproducible_or_nonfinite":
                   len(nominal.lin.dropped_unreproducible)},
        "newton_steps": nominal.newton,
        "spectrum": [complex_pair(z) for z in sorted(spectrum.eigenvalues, key=lambda z: -z.real)
                     if np.isfinite(z.real) and z.real > -60.0],
        "cpu_s": time.perf_counter() - t0,
    }
    return case, nominal, lag


# --------------------------------------------------------------------------- simulation check
def dcm_push(loop: Loop, x: FullState, dcm_error: float = SIM_PUSH_DCM, axis: int = 0) -> FullState:
    """``x`` with the true DCM moved by ``dcm_error`` along ``axis`` by a contact-consistent
    CoM velocity (an impulse at the CoM with both soles held)."""
    cent = centroidal(loop.walk, x)
    dv = cent.P @ cent.J[axis]
    dv *= dcm_error / (cent.b * (cent.J[axis] @ dv))
    return FullState(x.q.copy(), x.v + dv, x.extra.copy())


def dominant(eigenvalues, amplitudes, t_end: float) -> int:
    """The mode that contributes most at ``t_end``: ``argmax |amplitude| exp(Re lambda t_end)``
    among the non-neutral ones."""
    lam = np.asarray(eigenvalues, complex)
    weight = np.linalg.norm(np.atleast_2d(amplitudes).reshape(len(lam), -1), axis=1) * np.exp(lam.real * t_end)
    weight[~np.isfinite(weight) | (np.abs(lam) < NEUTRAL_RATE)] = -1.0
    return int(np.argmax(weight))


def simulate_growth(loop: Loop, x_eq: FullState, horizon: float = SIM_HORIZON, sample: float = SIM_SAMPLE) -> dict:
    """Simulate the loop ``horizon`` s from its equilibrium with a small DCM push and fit
    the true DCM error with a sum of exponentials (matrix pencil, from ``SIM_FIT_START``):
    the measured poles and the dominant one."""

    walk = loop.walk
    ctx = walk.diagram.CreateDefaultContext()
    ctx.SetTime(SETTLE_TIME)
    e_eq = loop.dcm_error(x_eq)
    loop.tick.write(ctx, dcm_push(loop, x_eq))
    simulator = Simulator(walk.diagram, ctx)
    simulator.Initialize(InitializeParams(suppress_initialization_events=True))
    n = int(round(horizon / sample))
    t, e = [], []
    for k in range(n + 1):
        simulator.AdvanceTo(SETTLE_TIME + k * sample)
        t.append(k * sample)
        e.append(true_dcm_error(walk, ctx) - e_eq)
    t, e = np.array(t), np.array(e)
    start = int(round(SIM_FIT_START / sample))
    poles, amplitudes = matrix_pencil(e[start:], sample, PENCIL_ORDER)
    i = dominant(poles, amplitudes, t[-1] - t[start])
    return {"t": t, "dcm_error": e, "poles": poles, "dominant": complex(poles[i])}


def predicted_dominant(loop: Loop, A_d: np.ndarray, lin: Linearization, t_end: float) -> complex:
    """The dominant mode of the linearized DCM-x response to the simulated push."""
    mu, V = np.linalg.eig(A_d)
    lam = continuous_eigenvalues(mu, lin.period)
    cent = loop.centroidal()
    n, nv = loop.tick.n, loop.tick.nv
    _, Cxi = cent.rows(n, nv, lin.keep)
    dv = cent.P @ cent.J[0]
    dv /= cent.b * (cent.J[0] @ dv)
    B = np.zeros(n)
    B[nv:2 * nv] = dv
    r = modal_residues(V, np.linalg.inv(V), Cxi, B[lin.keep])  # (3, modes)
    shifted = np.exp(lam * SIM_FIT_START)
    return complex(lam[dominant(lam, (r * shifted).T, t_end - SIM_FIT_START)])


def simulation_check(k_xi: float, nominal: Loop, lag: Loop, kf_crit: float, robot=None) -> dict:
    """For ``k_f = ratio k_f,crit,stab`` (``KF_SIM_RATIOS``: one unstable, one stable): the
    growth rate measured in simulation against the dominant eigenvalue of the linearization
    (from the reference lag's Jacobian, and the direct linearization of that loop)."""
    rows = [int(np.flatnonzero(lag.lin.keep == j)[0]) for j in lag.tick.offsets("force_lag")]
    a_ref = lag_coefficient(KF_REFERENCE, lag.tick.period)
    out = []
    for ratio in KF_SIM_RATIOS:
        k_f = ratio * kf_crit
        loop = Loop(k_xi, robot, force_lag_k_f=k_f)
        x = loop.state_from(nominal, nominal.x)
        loop.x = x
        loop.lin = linearize(loop.tick, x)
        derived = with_force_lag(lag.lin.A_d, rows, a_ref, lag_coefficient(k_f, lag.tick.period))
        sim = simulate_growth(loop, x)
        t_end = float(sim["t"][-1])
        lam_direct = predicted_dominant(loop, loop.lin.A_d, loop.lin, t_end)
        lam_derived = predicted_dominant(lag, derived, lag.lin, t_end)
        measured = sim["dominant"]
        out.append({"k_f": k_f, "k_f_ratio": ratio, "stable": bool(lam_direct.real < 0.0),
                    "growth_rate_simulated": float(measured.real), "frequency_simulated": float(abs(measured.imag)),
                    "dominant_eigenvalue": complex_pair(lam_direct), "dominant_eigenvalue_from_reference_lag":
                    complex_pair(lam_derived), "relative_error": _rel(measured.real, lam_direct.real),
                    "dcm_error_start": float(np.linalg.norm(sim["dcm_error"][0])),
                    "dcm_error_end": float(np.linalg.norm(sim["dcm_error"][-1]))})
    return {"k_xi": k_xi, "push_dcm_m": SIM_PUSH_DCM, "horizon_s": SIM_HORIZON, "fit_start_s": SIM_FIT_START,
            "pencil_order": PENCIL_ORDER, "runs": out}


def kf_sweep(lag: Loop, kf_crit: float, count: int = 40, slowest: int = 12) -> dict:
    """The ``slowest`` non-neutral eigenvalues of the loop with the lag over ``k_f`` from
    ``0.3`` to ``10 k_f,crit,stab`` (Fig. 11 left on the whole body)."""
    rows = [int(np.flatnonzero(lag.lin.keep == j)[0]) for j in lag.tick.offsets("force_lag")]
    a_ref = lag_coefficient(KF_REFERENCE, lag.tick.period)
    grid = np.geomspace(0.3 * kf_crit, 10.0 * kf_crit, count)
    rows_out = []
    for k_f in grid:
        A = with_force_lag(lag.lin.A_d, rows, a_ref, lag_coefficient(k_f, lag.tick.period))
        lam = continuous_eigenvalues(np.linalg.eigvals(A), lag.tick.period)
        lam = lam[np.abs(lam) >= NEUTRAL_RATE]
        lam = lam[np.argsort(-lam.real)][:slowest]
        rows_out.append([complex_pair(z) for z in lam])
    return {"k_xi": lag.k_xi, "b": lag.b, "k_f": grid.tolist(), "eigenvalues": rows_out}


# --------------------------------------------------------------------------- step study
def step_study(loop: Loop, factors=(0.1, 10.0)) -> dict:
    """The Jacobian's and the six modes' change when the steps are scaled by ``factors``
    (plant steps and controller steps separately), relative to the report's steps."""
    base = loop.lin.A_d
    modes = loop.spectrum()
    names = sorted(modes.matches)

    def compare(A):
        lam = continuous_eigenvalues(np.linalg.eigvals(A), loop.tick.period)
        shift = max(float(np.min(np.abs(lam - modes.matches[k].eigenvalue)) / abs(modes.matches[k].eigenvalue))
                    for k in names)
        return {"jacobian_relative_change": float(np.abs(A - base).max() / np.abs(base).max()),
                "mode_relative_shift": shift}

    out = {"h": STEP, "h_controller": CONTROLLER_STEP, "plant_steps": {}, "controller_steps": {}}
    for f in factors:
        A = central_jacobian(loop.tick, loop.lin.ref, loop.lin.keep, STEP * f, CONTROLLER_STEP)
        out["plant_steps"][f"{STEP * f:.0e}"] = compare(A)
        A = central_jacobian(loop.tick, loop.lin.ref, loop.lin.keep, STEP, CONTROLLER_STEP * f)
        out["controller_steps"][f"{CONTROLLER_STEP * f:.0e}"] = compare(A)
    return out


# --------------------------------------------------------------------------- report
def humanoid_robustness_report(k_xi_values=K_XI_VALUES, robot=None, *, simulate: bool = True,
                               steps: bool = True) -> tuple[dict, list]:
    """``(json_dict, loops)``: every case of :func:`run_case`, the simulation check and the
    step study (on ``SIM_K_XI``, or the given gain closest to it). ``robot``: a
    :class:`~dcm_drake.robots.config.RobotConfig` (default: the shipped humanoid)."""
    wall0, cpu0 = time.perf_counter(), time.process_time()
    k_xi_values = tuple(float(k) for k in k_xi_values)
    if not k_xi_values or len(set(k_xi_values)) != len(k_xi_values):
        raise InvalidInputError("k_xi", "give one or more distinct gains", list(k_xi_values))
    # the checks run on SIM_K_XI if it is one of the gains, else on the gain closest to it
    check_k = min(k_xi_values, key=lambda k: abs(k - SIM_K_XI))
    order = sorted(k_xi_values, key=lambda k: abs(k - check_k))  # the settled state once, then reused
    cases, loops, guess = {}, {}, None
    for k in order:
        case, nominal, lag = run_case(k, robot, guess)
        guess = (nominal, nominal.x)
        cases[k], loops[k] = case, (nominal, lag)
    report = {"method": {"map": "one control period of the diagram's Simulator from a tick time",
                         "solver": SOLVER, "period_s": loops[order[0]][0].tick.period, "step": STEP,
                         "controller_step_relative": CONTROLLER_STEP, "neutral_rate": NEUTRAL_RATE,
                         "k_f_reference": KF_REFERENCE},
              "cases": [cases[k] for k in k_xi_values]}
    report["kf_sweep"] = kf_sweep(loops[check_k][1], cases[check_k]["kf_crit_stab"]["linearized"])
    if simulate:
        nominal, lag = loops[check_k]
        report["simulation_check"] = simulation_check(check_k, nominal, lag,
                                                      cases[check_k]["kf_crit_stab"]["linearized"], robot)
    if steps:
        report["step_study"] = {"k_xi": check_k, **step_study(loops[check_k][0])}
    report["runtime"] = {"wall_s": time.perf_counter() - wall0, "cpu_s": time.process_time() - cpu0}
    return report, loops


def plot_spectrum(report: dict, path: Path) -> None:
    """Fig. 11 style. Left: the humanoid's slow eigenvalues over ``k_xi`` with the
    identified DCM and CoM modes and the lines of (33). Middle: the loop with the force lag
    over ``k_f`` (real parts) against the roots of (45). Right: the bisected
    ``k_f,crit,stab`` against (46)."""

    cases = report["cases"]
    k = np.array([c["k_xi"] for c in cases])
    b = cases[0]["b"]
    fig, axes = subplots(1, 3, figsize=(15, 4.6))
    grid = np.geomspace(min(k) / 1.5, max(k) * 1.5, 200)
    ax = axes[0]
    for c in cases:
        sp = np.array(c["spectrum"])
        ax.plot(np.full(len(sp), c["k_xi"]), sp[:, 0], "_", ms=14, color="0.6")
    ax.plot([], [], "_", color="0.6", label="whole-body spectrum")
    dcm = np.array([c["eig_dcm_mode"] for c in cases])
    com = np.array([c["eig_com_mode"] for c in cases])
    for a, marker in enumerate("o^s"):
        ax.plot(k, dcm[:, a, 0], marker, mfc="none", color="tab:red", label=f"DCM mode {AXES[a]}")
        ax.plot(k, com[:, a, 0], marker, mfc="none", color="tab:blue", label=f"CoM mode {AXES[a]}")
    ax.plot(grid, -grid, "r--", lw=0.8, label="(33): -k_xi")
    ax.axhline(-1.0 / b, color="b", ls="--", lw=0.8, label="(33): -1/b")
    ax.set_ylim(-1.6 * max(k), 0.5)
    ax.set_xlabel("k_xi [1/s]")
    ax.set_ylabel("Re(lambda) [1/s]")
    ax.set_title("humanoid standing: eigenvalues over k_xi")
    ax.legend(fontsize=6, loc="lower left", ncol=2)
    sweep = report.get("kf_sweep")
    ax = axes[1]
    if sweep:
        kf = np.array(sweep["k_f"])
        for k_f, lam in zip(kf, sweep["eigenvalues"]):
            lam = np.array(lam)
            ax.plot(np.full(len(lam), k_f), lam[:, 0], "o", mfc="none", ms=4, color="k")
        ax.plot([], [], "ko", mfc="none", ms=4, label="whole body (slowest 12)")
        dense = np.geomspace(kf[0], kf[-1], 400)
        roots = np.array([np.roots(closed.force_lag_characteristic_polynomial(sweep["k_xi"], sweep["b"], v))
                          for v in dense])
        ax.plot(np.repeat(dense, 3), roots.real.ravel(), ".", ms=1.2, color="tab:blue", label="roots of (45)")
        crit = next(c for c in cases if c["k_xi"] == sweep["k_xi"])["kf_crit_stab"]
        ax.axvline(crit["linearized"], color="tab:red", label=f"bisected {crit['linearized']:.3f}")
        ax.axvline(crit["formula"], color="k", ls=":", label=f"(46) {crit['formula']:.3f}")
        ax.axhline(0.0, color="0.5", lw=0.6)
        ax.set_xlabel("k_f [1/s]")
        ax.set_ylabel("Re(lambda) [1/s]")
        ax.set_ylim(-1.6 * max(k), 2.0)
        ax.set_title(f"Fig. 11 left on the humanoid, k_xi = {sweep['k_xi']:g}")
        ax.legend(fontsize=7, loc="lower left")
    ax = axes[2]
    ax.plot(grid, [closed.kf_crit_stab(g, b) for g in grid], color="tab:red", label="k_f,crit,stab (46)")
    ax.axhline(1.0 / b, color="tab:red", ls="--", lw=0.8, label="1/b (Remark 6)")
    ax.plot(k, [c["kf_crit_stab"]["linearized"] for c in cases], "ko", mfc="none", label="bisected, whole body")
    sim = report.get("simulation_check")
    if sim:
        for r in sim["runs"]:
            ax.plot(sim["k_xi"], r["k_f"], "g^" if r["stable"] else "rv",
                    label=f"simulated k_f: growth {r['growth_rate_simulated']:+.3f} 1/s")
    ax.set_xlabel("k_xi [1/s]")
    ax.set_ylabel("k_f [1/s]")
    ax.set_title(f"critical force lag (b = {b:.4f} s)")
    ax.legend(fontsize=7)
    for ax in axes:
        ax.set_xscale("log")
        ax.xaxis.set_major_formatter(ScalarFormatter())
        ax.xaxis.set_minor_formatter(NullFormatter())
        ax.grid(True, which="both", alpha=0.3)
    for ax in (axes[0], axes[2]):
        ax.set_xticks(k)
    fig.tight_layout()
    fig.savefig(path, dpi=120)


def format_table(report: dict) -> str:
    lines = ["Whole-body closed loop, standing (linearized over one control tick)",
             f"  {'k_xi':>5}  {'axis':>4}  {'DCM mode':>18}  {'-k_xi':>7}  {'err':>6}  {'CoM mode':>18}  "
             f"{'-1/b':>7}  {'err':>6}"]
    for c in report["cases"]:
        for a in range(3):
            d, m = c["eig_dcm_mode"][a], c["eig_com_mode"][a]
            lines.append(f"  {c['k_xi'] if a == 0 else '':>5}  {AXES[a]:>4}  {d[0]:9.4f}{d[1]:+8.4f}i  "
                         f"{c['eig_formula']['dcm']:7.3f}  {c['relative_error_dcm_mode'][a]:6.1%}  "
                         f"{m[0]:9.4f}{m[1]:+8.4f}i  {c['eig_formula']['com']:7.3f}  "
                         f"{c['relative_error_com_mode'][a]:6.1%}")
        kf = c["kf_crit_stab"]
        sh = c["equilibrium_shift"]
        lines.append(f"  {'':>5}  k_f,crit,stab {kf['linearized']:.4f} vs (46) {kf['formula']:.4f} "
                     f"({_rel(kf['linearized'], kf['formula']):.1%}); max Re other {c['max_real_other']:.2e} "
                     f"({c['neutral_modes']['count']} neutral), non-neutral {c['max_real_other_non_neutral']:.3f} "
                     f"({', '.join(c['least_damped_non_neutral_mode']['largest_coordinates'][:2])})")
        lines.append(f"  {'':>5}  shift (40) " + " ".join(f"{1e3 * v:+.3f}" for v in sh["com_offset"]["linearized"])
                     + " mm vs " + " ".join(f"{1e3 * v:+.3f}" for v in sh["com_offset"]["formula"])
                     + f"; (43) z {1e3 * sh['mass_error']['linearized'][2]:+.3f} mm vs "
                     f"{1e3 * sh['mass_error']['formula'][2]:+.3f}")
    sim = report.get("simulation_check")
    if sim:
        for r in sim["runs"]:
            lines.append(f"  simulated k_xi {sim['k_xi']:g}, k_f {r['k_f']:.4f} ({r['k_f_ratio']:g} k_f,crit): growth "
                         f"{r['growth_rate_simulated']:+.4f} 1/s vs eigenvalue {r['dominant_eigenvalue'][0]:+.4f}"
                         f"{r['dominant_eigenvalue'][1]:+.4f}i ({r['relative_error']:.1%})")
    rt = report.get("runtime")
    if rt:
        lines.append(f"  computed in {rt['wall_s']:.1f} s wall, {rt['cpu_s']:.1f} s CPU")
    return "\n".join(lines)
