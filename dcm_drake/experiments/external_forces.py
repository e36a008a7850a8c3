"""Carry, pull and lean: the acceptance measurements of external forces known, estimated
and unknown (Sec. II eqs. 6-11, Sec. VI eqs. 40 and 43) on the humanoid.

``python -m dcm_drake.experiments.external_forces CASE [CASE ...]`` prints one JSON line
per case (``all``: every case; ``--out FILE`` also writes them as one JSON document).
Each case is a scenario (:func:`case_scenario`, the same keys as a scenario file) run by
:func:`dcm_drake.scenario.setup.walk_setup`, so every figure here is one a user gets
from ``dcm-walk walk --scenario`` with the same keys.
"""

from __future__ import annotations

import argparse
import sys
import tempfile
from dataclasses import replace
from pathlib import Path

import numpy as np

from dcm_drake.core.dcm import dcm_time_constant
from dcm_drake.formats import strict_json
from dcm_drake.runtime.summary import strict_json_summary
from dcm_drake.scenario.files import load_scenario
from dcm_drake.scenario.setup import walk_setup
from dcm_drake.visualization.external_force_plots import ErrorSeries, plot_external_forces

LATERAL = [0.0, 30.0, 0.0]

#: name -> (scenario YAML text, robot, what the case measures)
CASES = {}


def _case(name: str, yaml: str, what: str, robot: str = "humanoid") -> None:
    CASES[name] = (yaml, robot, what)


def _force_cases(prefix: str, template: str, what: str) -> None:
    """``PREFIX_unknown``, ``PREFIX_observer`` (unknown, estimated by the external-force observer)
    and ``PREFIX_known`` (the controller is told): ``template`` with ``{name}``, ``{observer}``,
    ``{known}``."""
    for variant, observer, known in (("unknown", "false", "false"), ("observer", "true", "false"),
                                     ("known", "false", "true")):
        _case(f"{prefix}_{variant}", template.format(name=f"{prefix}_{variant}", observer=observer, known=known),
              what)


_STAND = """
name: {name}
plan: !StraightWalk {{n_steps: 0}}
controller: {{external_force_observer: {observer}}}
simulation: {{duration: 6.0}}
perturbations:
  force_windows:
    - {{t_start: 1.0, t_end: 6.0, force: [0.0, 30.0, 0.0], known: {known}}}
"""
_force_cases("stand", _STAND, "standing, 30 N lateral on the torso from 1 s: stationary DCM error (mean over the "
             "last second) vs eq. (43)")

_PULL = """
name: {name}
plan: !StraightWalk {{n_steps: 10, step_length: 0.3}}
controller: {{external_force_observer: {observer}}}
perturbations:
  force_windows:
    - {{t_start: 3.0, t_end: 7.0, force: [0.0, 30.0, 0.0], known: {known}}}
"""
_force_cases("pull", _PULL, "walking 10 x 0.3 m, 30 N lateral on the torso for 4 s: DCM error rms during the window")

_PULL_FIXED = """
name: {name}
plan: !StraightWalk {{n_steps: 10, step_length: 0.3}}
controller: {{external_force_lean_time_constant: {lean}, step_adjustment: false}}
perturbations:
  force_windows:
    - {{t_start: 3.0, t_end: 7.0, force: [0.0, 30.0, 0.0], known: true}}
"""
for _name, _lean in (("pull_known_fixed_steps", "0.5"), ("pull_known_fixed_steps_no_lean", "0.0")):
    _case(_name, _PULL_FIXED.format(name=_name, lean=_lean),
          "walking 10 x 0.3 m, a known 30 N lateral pull for 4 s, without step adjustment: the plan leaning "
          "into it (0.5 s) or not (0)")

# The walk closes its feet (the last step beside the other foot): in the staggered stance of
# a walk's last step, the rear ankle of the sinking robot (eq. 43: 8 cm lower) rests on its
# pitch limit (-1 rad; -0.85 rad without the payload), a joint-limit torque that neither (40)
# nor (43) contain (measured: the offset then is 10.5 % below their prediction).
_CARRY = """
name: {name}
plan: !StraightWalk {{n_steps: {steps}, close_feet: true}}
controller: {{external_force_observer: {observer}}}
simulation: {{settle: 3.0}}
perturbations:
  payloads:
    - {{body: {body}, mass: {mass}, offset: [0.05, 0.0, 0.0]}}
"""
for _name, _obs in (("carry_unknown", "false"), ("carry_observer", "true")):
    _case(_name, _CARRY.format(name=_name, steps=10, observer=_obs, body="torso", mass=8.0),
          "walking 10 x 0.3 m with an unknown 8 kg payload 5 cm ahead of the torso origin; steady DCM offset "
          "standing at the end (last 0.5 s) vs eqs. (40) and (43)")
_case("carry_standing_unknown", """
name: carry_standing_unknown
plan: !StraightWalk {n_steps: 0}
simulation: {duration: 4.0}
perturbations:
  payloads:
    - {body: torso, mass: 8.0, offset: [0.05, 0.0, 0.0]}
""", "standing 4 s with an unknown 8 kg payload 5 cm ahead of the torso origin: steady DCM offset (last 0.5 s) "
      "vs eqs. (40) and (43)")
for _name, _obs in (("talos_carry_unknown", "false"), ("talos_carry_observer", "true")):
    _case(_name, _CARRY.format(name=_name, steps=6, observer=_obs, body="torso_2_link", mass=10.0),
          "Talos walking 6 steps (its own step length) carrying an unknown 10 kg at its torso", robot="talos")

_HAND = """
name: {name}
plan: !StraightWalk {{n_steps: 10, step_length: 0.3}}
controller: {{external_force_observer: {observer}, step_adjustment: true}}
perturbations:
  force_windows:
    - {{t_start: 3.05, t_end: 4.05, force: [40.0, 0.0, 0.0], body: l_forearm, point: [0.0, 0.0, -0.29],
       known: {known}}}
"""
_force_cases("hand", _HAND, "walking, 40 N forward at the left hand for 1 s from a single support, step adjustment on")

for _name, _obs in (("flat_off", "false"), ("flat_observer", "true")):
    _case(_name, f"name: {_name}\nplan: !StraightWalk {{n_steps: 10, step_length: 0.3}}\n"
          f"controller: {{external_force_observer: {_obs}}}\n",
          "the unperturbed flat walk, 10 x 0.3 m: today's figures with and without the observer")


def case_scenario(name: str):
    """The validated scenario of case ``name`` (as ``dcm-walk walk --scenario FILE --robot
    ROBOT`` reads it)."""
    yaml, robot, _ = CASES[name]
    with tempfile.TemporaryDirectory() as folder:
        path = Path(folder) / f"{name}.yaml"
        path.write_text(yaml)
        return load_scenario(path, where=f"case {name}", robot=None if robot == "humanoid" else robot)


def true_dcm(walk, logs) -> tuple[np.ndarray, np.ndarray]:
    """``(times, DCM of the simulated robot)``: its CoM and CoM velocity (payloads included)
    from the logged states, eq. (3) with the walk's ``b``."""
    t, x = logs["state"]
    plant, ctx, instance = walk.plant, walk.plant.CreateDefaultContext(), walk.model.instance
    b = dcm_time_constant(walk.delta_z_vrp, walk.settings.g)
    out = np.full((len(t), 3), np.nan)
    for i, xi in enumerate(x):
        if not np.any(xi) or not np.all(np.isfinite(xi)):
            continue
        plant.SetPositionsAndVelocities(ctx, instance, xi)
        out[i] = (plant.CalcCenterOfMassPositionInWorld(ctx, [instance])
                  + b * plant.CalcCenterOfMassTranslationalVelocityInWorld(ctx, [instance]))
    return t, out


def run_case(name: str, series: dict | None = None) -> dict:
    """Run case ``name``: the walk's summary figures and the case's own. With ``series`` (a
    dict), ``series[name]`` gets the :class:`ErrorSeries` of the controller's DCM error and,
    for the carry cases, ``series[name + "_true"]`` that of the simulated robot's DCM."""
    setup = walk_setup(case_scenario(name), where=f"case {name}")
    result = setup.run(progress=False)
    walk, logs, summary = result.walk, result.logs, result.summary
    s = walk.settings
    b = dcm_time_constant(walk.delta_z_vrp, s.g)
    row = {"case": name, "what": CASES[name][2]}
    for key in ("fell", "fall_time", "steps_completed", "dcm_error_rms", "dcm_error_max", "foothold_error_max",
                "foothold_yaw_error_max", "final_position_error", "qp_failures", "max_foot_force_jump_N",
                "steps_adjusted", "real_time_factor", "external_force_estimate_rms_error", "force_window_dcm_error"):
        if key in summary:
            row[key] = summary[key]
    t, dcm = logs["dcm"]
    _, dcm_d = logs["dcm_desired"]
    if name.startswith("stand_"):
        last = t >= t[-1] - 1.0
        e = (dcm - dcm_d)[last].mean(axis=0)
        row["stationary_dcm_error"] = e.tolist()
        row["eq43_prediction"] = [0.0, b * 30.0 / (walk.mass * s.k_xi), 0.0]
        row["ratio_to_eq43"] = e[1] / row["eq43_prediction"][1]
    if "carry" in name:
        last = t >= t[-1] - 0.5
        tt, xi = true_dcm(walk, logs)
        row["steady_dcm_offset_controller"] = (dcm - dcm_d)[last].mean(axis=0).tolist()  # the model's DCM
        row["steady_dcm_offset_true"] = (xi - dcm_d)[last].mean(axis=0).tolist()  # the simulated robot's
        row.update(_carry_prediction(walk, logs, b))
        if series is not None:
            series[name + "_true"] = ErrorSeries(name, tt, xi - dcm_d, summary.get("fall_time"))
    if series is not None:
        series[name] = ErrorSeries(name, t, dcm - dcm_d, summary.get("fall_time"))
    return row


#: the runs of the figure (``--plot``): the pull three ways and the carry two ways
PLOT_CASES = ("pull_unknown", "pull_observer", "pull_known", "carry_unknown", "carry_observer")


def plot(path: str | Path, series: dict, rows: dict) -> None:
    """The figure of :data:`PLOT_CASES` from their ``series`` and ``rows`` (``run_case``)."""
    pull = [replace(series[c], label=label) for c, label in
            (("pull_unknown", "unknown"), ("pull_observer", "observer estimates it"), ("pull_known", "known: true"))]
    carry = [replace(series[c + "_true"], label=label) for c, label in
             (("carry_unknown", "no observer"), ("carry_observer", "observer"))]
    predictions = {"(40) + (43)": rows["carry_unknown"]["prediction"][2],
                   "(40) alone: the payload's CoM height": rows["carry_observer"]["eq40_prediction"][2]}
    plot_external_forces(pull, (3.0, 7.0), carry, predictions, Path(path))


def _carry_prediction(walk, logs, b: float) -> dict:
    """Eqs. (40) and (43) for the payloads at the final state: the controller's CoM is off by
    ``delta_x = x_model - x_true`` (40: ``e = -delta_x``) and the payloads' weight is an
    unknown force ``dF = -m_p g z`` (43: ``e = b dF / (m k_xi)``, ``m`` the model's mass)."""
    s = walk.settings
    _, x = logs["state"]
    q = x[-1]
    plant, ctx, inst = walk.plant, walk.plant.CreateDefaultContext(), walk.model.instance
    plant.SetPositionsAndVelocities(ctx, inst, q)
    x_true = plant.CalcCenterOfMassPositionInWorld(ctx, [inst])
    cplant, cctx = walk.control_plant, walk.control_plant.CreateDefaultContext()
    cplant.SetPositionsAndVelocities(cctx, q)
    x_model = cplant.CalcCenterOfMassPositionInWorld(cctx)
    m_p = sum(p.mass for p in s.payloads)
    dF = np.array([0.0, 0.0, -m_p * s.g])
    e40 = -(x_model - x_true)
    e43 = b * dF / (walk.mass * s.k_xi)
    return {"eq40_prediction": e40.tolist(), "eq43_prediction": e43.tolist(), "prediction": (e40 + e43).tolist()}


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog="python -m dcm_drake.experiments.external_forces", description=__doc__)
    parser.add_argument("cases", nargs="+", help=f"case names ({', '.join(CASES)}) or 'all'")
    parser.add_argument("--out", help="write the rows as one JSON document here")
    parser.add_argument("--plot", metavar="PNG", help=f"also run {', '.join(PLOT_CASES)} (if not among the "
                        "cases) and draw their DCM errors into this PNG")
    args = parser.parse_args(argv)
    names = list(CASES) if args.cases == ["all"] else args.cases
    if args.plot:
        names += [c for c in PLOT_CASES if c not in names]
    unknown = [n for n in names if n not in CASES]
    if unknown:
        parser.error(f"unknown cases {unknown}; known: {list(CASES)}")
    rows, series = [], {}
    for name in names:
        row = run_case(name, series if args.plot else None)
        rows.append(row)
        print(strict_json.dumps(strict_json_summary(row), indent=None), flush=True)
    if args.out:
        strict_json.write_json(args.out, [strict_json_summary(r) for r in rows], indent=1)
    if args.plot:
        plot(args.plot, series, {r["case"]: r for r in rows})
        print(f"wrote {args.plot}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
