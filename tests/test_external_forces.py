"""External forces known and estimated (Sec. II, eqs. 6-11; Sec. VI, eqs. 40, 43): the
wrench algebra against Drake's, the observer against its closed-form response, the known
force's eCMP shift against eq. (10) from the plant's contact forces, payloads on the
simulated plant only, and the bad inputs."""

import math

import numpy as np
import pytest
from pydrake.multibody.math import SpatialForce
from pydrake.multibody.tree import MultibodyForces

from dcm_drake.builders.humanoid_walk import build_humanoid_walk
from dcm_drake.cli import main
from dcm_drake.core import dcm
from dcm_drake.core.external_wrench import contact_ecmp, observer_step, settling_time, shift_wrench, wrench_about_com
from dcm_drake.core.footstep_plan import straight_walk
from dcm_drake.core.settings import Payload, WalkSettings
from dcm_drake.errors import InvalidInputError
from dcm_drake.runtime.walk import run_walk
from dcm_drake.systems.pushes import KnownExternalWrench, Push

STAND = straight_walk(1, 0.3, 0.19)
STANDING = WalkSettings(start_time=100.0)  # the walk never starts


def test_wrench_about_com_and_shift_agree_with_drake():
    rng = np.random.default_rng(0)
    for _ in range(20):
        f, p, c, o = rng.normal(size=(4, 3))
        w = wrench_about_com(f, p, c)
        drake = SpatialForce(np.zeros(3), f).Shift(c - p)  # the force at p, about c
        np.testing.assert_allclose(w, drake.get_coeffs(), atol=1e-12)
        moved = SpatialForce(w[:3], w[3:]).Shift(o - c)
        np.testing.assert_allclose(shift_wrench(w, c, o), moved.get_coeffs(), atol=1e-12)


def test_contact_ecmp_carries_eq10_less_the_known_force():
    """Eq. (10): the contact forces m / b^2 (x - r_ecmp,contact) are the sum m / b^2 (x - r_ecmp)
    less the known force (dcm.external_force_from_ecmp is eq. 10)."""
    rng = np.random.default_rng(1)
    m, b = 70.2, 0.291
    for _ in range(10):
        x, ecmp, f = rng.normal(size=(3, 3))
        contact = dcm.external_force_from_ecmp(x, contact_ecmp(ecmp, f, m, b), m, b)
        np.testing.assert_allclose(contact, dcm.external_force_from_ecmp(x, ecmp, m, b) - f, atol=1e-10)


def test_observer_step_is_the_first_order_lag_of_its_bandwidth():
    """A constant unknown wrench on a body whose momentum integrates exactly: the estimate is
    W (1 - (1 - K dt)^k) (closed form of the discrete lag), within 2 % after ln(50) / K."""
    K, dt = 20.0, 1e-3
    w_ext = np.array([1.0, -2.0, 0.5, 30.0, -10.0, 5.0])
    applied = np.array([0.0, 0.0, 0.0, 0.0, 0.0, -688.0])
    h = np.zeros(6)
    predicted, estimate = h.copy(), np.zeros(6)
    for k in range(1, 401):
        h = h + dt * (applied + w_ext)
        predicted, estimate = observer_step(predicted, estimate, h, applied, K, dt)
        np.testing.assert_allclose(estimate, w_ext * (1.0 - (1.0 - K * dt) ** k), rtol=1e-9, atol=1e-9)
    k2 = math.ceil(settling_time(K) / dt)
    assert (1.0 - K * dt) ** k2 <= 0.02


@pytest.mark.slow
def test_known_force_moves_the_contact_ecmp_by_eq10_and_not_the_dcm():
    """Standing, 30 N lateral on the torso, known: the eCMP of the contact forces the plant
    reports (eq. 10 applied to them) moves by b^2 F / m, and the DCM stays (eq. 9 with the
    VRP of the total force): under 1 mm from its reference. (The wrench balance alone: the
    plan's lean into the force is off here; with it, tests/test_lean.py.)"""
    force = (0.0, 30.0, 0.0)
    no_lean = WalkSettings(start_time=100.0, external_force_lean_time_constant=0.0)
    result = run_walk(STAND, no_lean, duration=2.0, progress=False, pushes=[Push(1.0, 5.0, force, known=True)])
    walk, logs = result.walk, result.logs
    t, f = logs["foot_forces"]
    _, com = logs["com"]
    b = dcm.dcm_time_constant(walk.delta_z_vrp)
    contact = f[:, :3] + f[:, 3:]
    ecmp = com - (b * b / walk.mass) * contact  # eq. (10) for the measured contact forces
    before, after = np.argmin(abs(t - 0.95)), len(t) - 1
    shift = ecmp[after] - ecmp[before]
    expected = b * b / walk.mass * np.asarray(force)
    # measured: y 36.309 mm vs 36.288 mm, x -0.140 mm, z 0.017 mm (0.39 % of it); the tolerance 1 % (2.6x)
    np.testing.assert_allclose(shift, expected, atol=0.01 * np.linalg.norm(expected))
    _, dcm_d = logs["dcm_desired"]
    _, xi = logs["dcm"]
    err = np.linalg.norm(xi - dcm_d, axis=1)[t >= 1.0]
    assert err.max() < 5.4e-4  # measured 0.180 mm (README: 0.18 mm at most); 3x
    window = result.summary["force_window_dcm_error"][0]
    assert window["known"] and window["body"] == "torso" and window["dcm_error_max"] < 5.4e-4


@pytest.mark.slow
def test_observer_converges_to_a_constant_force_within_its_settling_time():
    """Standing, an unknown 30 N lateral force on the torso from 1 s, the observer on: its
    force estimate is within 2 % of the force ln(50) / K after the step (its stated 2 %
    time), and then stays within 2 %; 1.9 s after the step the DCM error is far under the
    issue's 3 mm: 3 x the measured 7.7 um."""
    force = np.array([0.0, 30.0, 0.0])
    settings = WalkSettings(start_time=100.0, external_force_observer=True)
    result = run_walk(STAND, settings, duration=3.0, progress=False, pushes=[Push(1.0, 5.0, tuple(force))])
    t, est = result.logs["external_wrench_estimate"]
    K = settings.external_force_observer_bandwidth
    after = t >= 1.0 + settling_time(K) + 2e-3  # + the sampled contact results and the state's tick
    err = np.linalg.norm(est[after, 3:] - force, axis=1) / np.linalg.norm(force)
    assert err.max() <= 0.02
    assert err[-1] < 1e-3  # measured ~1e-5
    before = (t > 0.5) & (t < 1.0)
    assert np.abs(est[before, 3:]).max() < 0.05  # no force: the estimate stays near zero (measured < 1e-3 N)
    assert result.summary["external_force_estimate_rms_error"] < 5.0
    td, xi_d = result.logs["dcm_desired"]
    _, xi = result.logs["dcm"]
    assert np.linalg.norm(xi - xi_d, axis=1)[td >= 2.9].max() < 2.3e-5


def test_a_payload_changes_the_plant_mass_and_not_the_controllers():
    plain = build_humanoid_walk(STAND, settings=STANDING)
    loaded = build_humanoid_walk(STAND, settings=WalkSettings(start_time=100.0,
                                                              payloads=(Payload("torso", 8.0, (0.05, 0.0, 0.0)),)))
    mass = {name: w.plant.CalcTotalMass(w.plant.CreateDefaultContext()) for name, w in (("plain", plain),
                                                                                        ("loaded", loaded))}
    control = {name: w.control_plant.CalcTotalMass(w.control_plant.CreateDefaultContext())
               for name, w in (("plain", plain), ("loaded", loaded))}
    assert mass["loaded"] == pytest.approx(mass["plain"] + 8.0, abs=1e-9)
    assert control["loaded"] == control["plain"] == pytest.approx(mass["plain"], abs=1e-9)
    assert loaded.mass == plain.mass
    # the payload sits 5 cm ahead of the torso origin: the plant's CoM moves by m_p d / (m + m_p)
    ctx_p, ctx_l = plain.plant.CreateDefaultContext(), loaded.plant.CreateDefaultContext()
    torso = loaded.plant.GetBodyByName("torso").EvalPoseInWorld(ctx_l).translation() + [0.05, 0.0, 0.0]
    com_p = plain.plant.CalcCenterOfMassPositionInWorld(ctx_p)
    expected = (mass["plain"] * com_p + 8.0 * torso) / mass["loaded"]
    np.testing.assert_allclose(loaded.plant.CalcCenterOfMassPositionInWorld(ctx_l), expected, atol=1e-12)


def test_without_known_forces_or_observer_the_diagram_is_todays():
    walk = build_humanoid_walk(STAND, settings=STANDING, pushes=[Push(1.0, 1.0, (0.0, 30.0, 0.0))])
    qp = walk.systems["qp"]
    assert not qp.HasInputPort("external_wrench")
    assert "known_external_wrench" not in walk.systems and "external_wrench_observer" not in walk.systems
    assert "external_wrench" not in walk.log_columns


@pytest.mark.parametrize("bad, key, words", [
    ("force_windows: [{t_start: 0.2, t_end: 0.5, force: [0, 30, 0], body: l_hand, known: true}]",
     "perturbations.force_windows[0].body", "must be a body of the robot"),
    ("pushes: [{t_start: 0.2, duration: 0.1, force: [0, .nan, 0]}]", "perturbations.pushes[0].force", "finite"),
    ("force_windows: [{t_start: 0.2, t_end: 0.5, force: [0, .inf, 0]}]", "perturbations.force_windows[0].force",
     "finite"),
    ("payloads: [{body: torso, mass: -1.0}]", "perturbations.payloads[0].mass", "> 0"),
    ("payloads: [{body: torso, mass: .nan}]", "perturbations.payloads[0].mass", "finite"),
    ("payloads: [{body: hand, mass: 2.0}]", "perturbations.payloads[0].body", "must be a body of the robot"),
])
def test_bad_external_forces_exit_2_naming_the_key(bad, key, words, tmp_path, capsys):
    path = tmp_path / "bad.yaml"
    path.write_text(f"plan: {{n_steps: 0}}\nsimulation: {{duration: 1.0}}\nperturbations:\n  {bad}\n")
    code = main(["walk", "--scenario", str(path), "--quiet"])
    _, err = capsys.readouterr()
    assert code == 2
    assert f"{path}: {key}" in err and words in err


def test_payload_and_push_bodies_are_checked_by_the_builder_too():
    with pytest.raises(InvalidInputError, match=r"payloads\[0\]\.body"):
        build_humanoid_walk(STAND, settings=WalkSettings(payloads=(Payload("hand", 1.0),)))
    with pytest.raises(InvalidInputError, match=r"pushes\[0\]\.body"):
        build_humanoid_walk(STAND, settings=STANDING, pushes=[Push(1.0, 1.0, (1.0, 0.0, 0.0), body="hand")])
    with pytest.raises(InvalidInputError, match="Payload.mass"):
        Payload("torso", -2.0)


def test_known_wrench_and_its_generalized_forces_agree_with_drake():
    """KnownExternalWrench at a hand point, at a random state: its generalized forces are
    Drake's (RigidBody.AddInForce + CalcGeneralizedForces), its wrench the force about the CoM."""
    walk = build_humanoid_walk(STAND, settings=STANDING)
    plant = walk.control_plant
    hand = plant.GetBodyByName("l_forearm")
    push = Push(0.0, 1.0, (40.0, -5.0, 3.0), body="l_forearm", point=(0.0, 0.0, -0.29), known=True)
    system = KnownExternalWrench(plant, [hand], [push])
    context = system.CreateDefaultContext()
    rng = np.random.default_rng(2)
    q = walk.q0 + 0.1 * rng.normal(size=len(walk.q0))
    q[:4] /= np.linalg.norm(q[:4])
    v = rng.normal(size=plant.num_velocities())
    com = np.array([0.01, -0.02, 0.8])
    system.GetInputPort("plant_state").FixValue(context, np.concatenate([q, v]))
    system.GetInputPort("com_position").FixValue(context, com)
    tau = system.GetOutputPort("external_generalized_force").Eval(context)
    wrench = system.GetOutputPort("external_wrench").Eval(context)
    ctx = plant.CreateDefaultContext()
    plant.SetPositionsAndVelocities(ctx, np.concatenate([q, v]))
    forces = MultibodyForces(plant)
    R_WB = hand.body_frame().CalcRotationMatrixInWorld(ctx)
    hand.AddInForce(ctx, R_WB.multiply(np.array([0.0, 0.0, -0.29])), SpatialForce(np.zeros(3), np.array(push.force)),
                    plant.world_frame(), forces)  # the point from Bo, and the force, in the world frame
    np.testing.assert_allclose(tau, plant.CalcGeneralizedForces(ctx, forces), atol=1e-10)
    p = hand.body_frame().CalcPoseInWorld(ctx).multiply(np.array([0.0, 0.0, -0.29]))
    np.testing.assert_allclose(wrench, SpatialForce(np.zeros(3), np.array(push.force)).Shift(com - p).get_coeffs(),
                               atol=1e-10)
    context.SetTime(1.5)  # after the push: nothing
    assert not system.GetOutputPort("external_wrench").Eval(context).any()


def _standing_with_payload(observer: bool):
    """Standing 4 s (the walk never starts) with an unknown 8 kg payload 5 cm ahead of the
    torso origin: the steady offset of the simulated robot's DCM from the reference (mean of
    the last 0.5 s), the offset of the controller's own DCM, and (40) + (43) at the final
    state, written here from Drake's mass queries: the controller's CoM is off by
    ``dx = x_model - x_true`` (40: ``e = -dx``), the payload's weight is an unknown force
    ``dF = -m_p g z`` (43: ``e = b dF / (m k_xi)``, m the model's mass)."""
    payload = Payload("torso", 8.0, (0.05, 0.0, 0.0))
    settings = WalkSettings(start_time=100.0, payloads=(payload,), external_force_observer=observer)
    result = run_walk(STAND, settings, duration=4.0, progress=False)
    walk, logs = result.walk, result.logs
    assert not result.summary["fell"]
    b = dcm.dcm_time_constant(walk.delta_z_vrp, settings.g)
    t, x = logs["state"]
    plant, ctx = walk.plant, walk.plant.CreateDefaultContext()
    last = t >= t[-1] - 0.5
    xi_true = []
    for state in x[last]:
        plant.SetPositionsAndVelocities(ctx, walk.model.instance, state)
        xi_true.append(plant.CalcCenterOfMassPositionInWorld(ctx, [walk.model.instance])
                       + b * plant.CalcCenterOfMassTranslationalVelocityInWorld(ctx, [walk.model.instance]))
    x_true = plant.CalcCenterOfMassPositionInWorld(ctx, [walk.model.instance])
    control, cctx = walk.control_plant, walk.control_plant.CreateDefaultContext()
    control.SetPositionsAndVelocities(cctx, x[-1])
    x_model = control.CalcCenterOfMassPositionInWorld(cctx)
    tl, xi_d = logs["dcm_desired"]
    _, xi = logs["dcm"]
    ref = xi_d[tl >= tl[-1] - 0.5].mean(axis=0)
    true_offset = np.mean(xi_true, axis=0) - ref
    controller_offset = (xi - xi_d)[tl >= tl[-1] - 0.5].mean(axis=0)
    e40 = x_true - x_model
    e43 = b * np.array([0.0, 0.0, -payload.mass * settings.g]) / (walk.mass * settings.k_xi)
    return true_offset, controller_offset, e40, e43


@pytest.mark.slow
def test_an_unknown_payload_leaves_the_offset_of_eqs_40_and_43():
    """Without the observer the robot sinks: the simulated DCM's steady offset equals (40) +
    (43) (75.1 mm down, 0.8 mm back) to the issue's 10 % of that offset (measured 76.4 mm down,
    2.9 mm back: 3.4 % of it off, the vertical part +1.8 %)."""
    true_offset, _, e40, e43 = _standing_with_payload(observer=False)
    predicted = e40 + e43
    assert np.linalg.norm(predicted) == pytest.approx(0.0751, abs=1e-3)  # b m_p g / (m k_xi) less the CoM rise
    assert np.linalg.norm(true_offset - predicted) <= 0.10 * np.linalg.norm(predicted)
    assert true_offset[2] / predicted[2] == pytest.approx(1.0, abs=0.10)


@pytest.mark.slow
def test_with_the_observer_a_payload_leaves_only_its_cog_height():
    """With the observer the controller's DCM settles on its reference (measured 6 um) and
    the simulated DCM's horizontal offset is under the issue's 5 mm (measured 0.21 mm); what
    remains is (40)'s vertical part, the payload raising the CoM (8.2 mm), which no wrench
    measurement can see: a weight's line of action fixes its point only horizontally."""
    true_offset, controller_offset, e40, _ = _standing_with_payload(observer=True)
    assert np.linalg.norm(controller_offset) < 2e-5  # 3 x the measured 6.1 um
    assert np.linalg.norm(true_offset[:2]) < 5e-3
    np.testing.assert_allclose(true_offset, e40, atol=2e-5)  # 3 x the measured 6.1 um (x: 0.214 vs 0.208 mm)


def test_the_external_force_figure_draws_every_series(tmp_path):
    """The figure of ``python -m dcm_drake.experiments.external_forces --plot``: a PNG with
    one line per pull run, per carry run and per prediction (drawn from synthetic series)."""
    from matplotlib.image import imread

    from dcm_drake.visualization.external_force_plots import ErrorSeries, plot_external_forces

    t = np.linspace(0.0, 10.0, 201)
    e = np.column_stack([np.zeros_like(t), 0.05 * np.sin(t), -0.07 * (1.0 - np.exp(-t))])
    pull = [ErrorSeries("unknown", t, e, 8.19), ErrorSeries("observer", t, e / 10), ErrorSeries("known", t, e / 20)]
    carry = [ErrorSeries("no observer", t, e), ErrorSeries("observer", t, -e / 9)]
    path = tmp_path / "f.png"
    plot_external_forces(pull, (3.0, 7.0), carry, {"(40) + (43)": -0.075, "(40)": 0.0082}, path)
    image = imread(path)
    assert image.shape[0] > 400 and image.shape[1] > 1000  # 13 x 4.6 in at 110 dpi
    assert image[..., :3].std() > 0.05  # not blank
