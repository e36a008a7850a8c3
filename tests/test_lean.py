"""The DCM plan leans into a sustained known force (Sec. II, eqs. 8-11): the VRP waypoints
move by -b^2 F / m (eq. 10), checked against the DCM of a constant VRP (eq. 20), the
second-order lean filter against its closed-form step response, the feet's eCMP (load
share, toe-off projection) against eq. (10), and the standing robot against the plant's
contact forces."""

import math

import numpy as np
import pytest
from pydrake.common.value import AbstractValue

from dcm_drake.cli import main
from dcm_drake.core import dcm
from dcm_drake.core.external_wrench import contact_ecmp, contact_force_ecmp, force_line_point, lean_step, lean_vrp_shift
from dcm_drake.core.footstep_plan import FootGeometry, Foothold, Side, straight_walk
from dcm_drake.core.generators import GENERATORS, make_generator
from dcm_drake.core.preview import preview_batch, preview_window
from dcm_drake.core.settings import WalkSettings
from dcm_drake.core.toe_off import contains, project_ecmp, project_into, toe_off_support_polygon
from dcm_drake.core.walking_phases import Phase
from dcm_drake.errors import InvalidInputError
from dcm_drake.runtime.walk import run_walk
from dcm_drake.systems.pushes import Push
from dcm_drake.systems.toe_off import ToeOffEcmpProjection
from dcm_drake.systems.walking_state_machine import SupportState

M, DZ, G = 70.2, 0.833, 9.81  # the humanoid: b = 0.2914 s
B = dcm.dcm_time_constant(DZ, G)
FORCE = np.array([12.0, 30.0, -5.0])


def test_lean_shift_is_eq10_horizontal_and_puts_the_feet_ecmp_back_on_the_foot():
    """The shifted VRP's eCMP (11) is the eCMP of the sum of the external forces; the
    contact forces, that sum less the known force, then have their eCMP (10) on the foot."""
    s = lean_vrp_shift(FORCE, M, B)
    np.testing.assert_allclose(s, [-B * B * 12.0 / M, -B * B * 30.0 / M, 0.0], rtol=1e-15)
    assert abs(s[1]) == pytest.approx(0.03629, abs=5e-5)  # 30 N on 70.2 kg at b = 0.291 s: 36.3 mm
    foot = np.array([0.1, -0.095, 0.0])
    total_ecmp = foot + s
    x = np.array([0.12, -0.06, 0.83])
    f_contact = dcm.external_force_from_ecmp(x, contact_ecmp(total_ecmp, FORCE * [1, 1, 0], M, B), M, B)
    np.testing.assert_allclose(contact_ecmp(total_ecmp, FORCE * [1, 1, 0], M, B), foot, atol=1e-15)
    np.testing.assert_allclose(f_contact, dcm.external_force_from_ecmp(x, foot, M, B), atol=1e-12)


@pytest.mark.parametrize("name", sorted(GENERATORS))
def test_a_shifted_plan_is_the_plan_shifted(name):
    """Every generator is affine in its VRPs with weights summing to one: all VRPs moved by s
    move the DCM reference by s and leave its velocity (what the system relies on when the
    shift changes between plans)."""
    plan = straight_walk(4, 0.3, 0.19)
    s = lean_vrp_shift(FORCE, M, B)
    plain, shifted = make_generator(name, DZ, G), make_generator(name, DZ, G, vrp_shift=s)
    for step in (1, 2, 4):
        window = preview_window(plan, step)
        a, b = plain.step_reference(window), shifted.step_reference(window)
        for spline_a, spline_b in ((a.single_support(0), b.single_support(0)),
                                   (a.double_support(0), b.double_support(0))):
            for t in np.linspace(spline_a.start_time, spline_a.end_time, 7):
                np.testing.assert_allclose(spline_b.evaluate(t), spline_a.evaluate(t) + [s, np.zeros(3)],
                                           atol=1e-12)
                np.testing.assert_allclose(spline_b.vrp(t), spline_a.vrp(t) + s, atol=1e-12)
        if window.final:
            np.testing.assert_allclose(b.end_points[0], a.end_points[0] + s, atol=1e-12)


def test_shifted_single_support_is_the_dcm_of_a_constant_vrp_eq20():
    """The discontinuous generator's single support under a known force: the DCM of the
    constant VRP r = foot + [0, 0, dz] - b^2 F / m (eqs. 10, 11), eq. (20)
    ``xi(t) = r + exp((t - T) / b) (xi_eos - r)``, velocity (12)."""
    plan = straight_walk(3, 0.3, 0.19, t_ds=0.0)
    s = lean_vrp_shift(FORCE, M, B)
    gen = make_generator("disc", DZ, G, vrp_shift=s)
    batch = preview_batch(plan)
    refs = gen.references(batch)
    for k in range(plan.n_steps):
        foot = batch.positions[k, 0]
        r = foot + [0.0, 0.0, DZ] + s
        ss = refs.single_support(k)
        T = ss.end_time
        xi_eos = ss.evaluate(T)[0]
        for t in np.linspace(0.0, T, 9):
            xi, xi_dot = ss.evaluate(t)
            np.testing.assert_allclose(xi, r + math.exp((t - T) / B) * (xi_eos - r), atol=1e-12)
            np.testing.assert_allclose(xi_dot, (xi - r) / B, atol=1e-11)


def test_generator_refuses_a_bad_shift():
    with pytest.raises(InvalidInputError, match="DcmGenerator.vrp_shift"):
        make_generator("cds", DZ, G, vrp_shift=[0.0, np.nan, 0.0])
    with pytest.raises(InvalidInputError, match="DcmGenerator.vrp_shift"):
        make_generator("cds", DZ, G, vrp_shift=[0.0, 1.0])


def test_lean_filter_is_the_critically_damped_step_response():
    """From rest, a step target d: s(t) = d (1 - (1 + t/T) e^{-t/T}), s'(t) = d t / T^2 e^{-t/T}
    (closed form), at every tick; the feet's eCMP offset d - (s - b s') ... peaks at
    k e^{-(k-1)/k} d with k = 1 + b / T (1.09 d at T = 0.5 s)."""
    T, dt = 0.5, 1e-3
    d = lean_vrp_shift(FORCE, M, B)
    s, v = np.zeros(3), np.zeros(3)
    offset = []
    for i in range(1, 4001):
        s, v = lean_step(s, v, d, T, dt)
        t = i * dt
        np.testing.assert_allclose(s, d * (1.0 - (1.0 + t / T) * math.exp(-t / T)), atol=1e-14)
        np.testing.assert_allclose(v, d * t / T ** 2 * math.exp(-t / T), atol=1e-13)
        offset.append(np.linalg.norm((s - B * v - d)[:2]) / np.linalg.norm(d[:2]))
    k = 1.0 + B / T
    assert max(offset) == pytest.approx(k * math.exp(-(k - 1.0) / k), rel=1e-5)
    assert max(offset) < 1.1


def test_contact_force_ecmp_is_eq10_for_a_horizontal_known_force():
    rng = np.random.default_rng(3)
    for _ in range(10):
        x = rng.normal(size=3) * 0.05 + [0.0, 0.0, DZ]
        ecmp = np.array([*rng.normal(size=2) * 0.1, 0.0])
        f = np.array([*rng.normal(size=2) * 30.0, 0.0])
        fd = dcm.external_force_from_ecmp(x, ecmp, M, B)  # (34): the force through the commanded eCMP
        np.testing.assert_allclose(contact_force_ecmp(x, ecmp, fd, f), contact_ecmp(ecmp, f, M, B), atol=1e-12)
        np.testing.assert_allclose(contact_force_ecmp(x, ecmp, fd, np.zeros(3)), ecmp, atol=1e-12)


def test_toe_off_projects_the_feet_ecmp_not_the_commanded_one():
    """With a known force the feet's eCMP (commanded + b^2 f / m, eq. 10) is what lies in the
    toe-off support polygon; the shift is taken off again."""
    foot = FootGeometry()
    rear, front = Foothold((0.0, -0.095, 0.0), 0.0, Side.RIGHT), Foothold((0.3, 0.095, 0.0), 0.0, Side.LEFT)
    polygon = toe_off_support_polygon(rear, front, foot.length, foot.width)
    shift = contact_ecmp(np.zeros(3), [0.0, 30.0, 0.0], M, B)
    rng = np.random.default_rng(4)
    for _ in range(50):
        ecmp = np.array([*rng.uniform([-0.1, -0.2], [0.4, 0.2]), 0.0])
        out = project_ecmp(ecmp, polygon, shift)
        feet = out + shift
        assert contains(polygon, feet, 1e-12)
        np.testing.assert_allclose(feet[:2], project_into(polygon, (ecmp + shift)[:2]), atol=1e-15)
        assert out[2] == ecmp[2]
        if contains(polygon, ecmp + shift):
            np.testing.assert_allclose(out, ecmp, atol=1e-15)
    np.testing.assert_array_equal(project_ecmp(ecmp, polygon, None), project_ecmp(ecmp, polygon))


@pytest.mark.slow
def test_standing_under_a_known_force_leans_into_it():
    """Standing, 30 N lateral on the torso, known, from 1 s: the DCM reference and the DCM
    move by -b^2 F / m (eq. 10; 36.3 mm) and the eCMP of the contact forces the plant
    reports (eq. 10 applied to them) comes back to where it stood (the feet's midpoint)."""
    force = np.array([0.0, 30.0, 0.0])
    settings = WalkSettings(start_time=100.0)
    result = run_walk(straight_walk(1, 0.3, 0.19), settings, duration=3.0, progress=False,
                      pushes=[Push(1.0, 5.0, tuple(force), known=True)])
    walk, logs = result.walk, result.logs
    b = dcm.dcm_time_constant(walk.delta_z_vrp, settings.g)
    expected = -(b * b / walk.mass) * force
    t, dcm_d = logs["dcm_desired"]
    _, xi = logs["dcm"]
    _, f = logs["foot_forces"]
    _, com = logs["com"]
    before, end = np.argmin(abs(t - 0.95)), len(t) - 1
    T = settings.external_force_lean_time_constant
    u = (t[end] - 1.0) / T
    # the lean filter's closed form at the end (2 s into the force: 9.2 % short of the shift),
    # to a few ticks of its rate (5.3 um per tick there; measured within 1e-5 m)
    np.testing.assert_allclose(dcm_d[end, :2] - dcm_d[before, :2], expected[:2] * (1.0 - (1.0 + u) * math.exp(-u)),
                               atol=3e-5)
    assert np.linalg.norm(xi - dcm_d, axis=1)[t >= 1.0].max() < 1e-3  # measured 0.15 mm
    contact = f[:, :3] + f[:, 3:]
    ecmp = com - (b * b / walk.mass) * contact
    drift = (ecmp - ecmp[before])[:, 1]
    k = 1.0 + b / T
    d = -expected[1]  # where the feet's eCMP goes without the lean (b^2 F / m)
    # The feet's eCMP offset d e^{-u} (1 + k u): its peak k e^{-(k-1)/k} d (39.5 mm; measured
    # 39.9), 3 s in 0.95 mm (measured 0.96), 2 s in 4.9 mm
    assert abs(drift).max() == pytest.approx(k * math.exp(-(k - 1.0) / k) * d, abs=1.5e-3)
    assert drift[end] == pytest.approx(d * math.exp(-u) * (1.0 + k * u), abs=3e-4)


def test_force_line_point_is_the_commanded_ecmp():
    """The load share's point: the line of the desired force (34) through the CoM meets the
    commanded eCMP's height at the commanded eCMP (eqs. 11, 34)."""
    rng = np.random.default_rng(5)
    for _ in range(10):
        x = rng.normal(size=3) * 0.05 + [0.0, 0.0, DZ]
        vrp = np.array([*rng.normal(size=2) * 0.1, DZ + 0.01 * rng.normal()])
        fd = dcm.desired_external_force(x, vrp, M, DZ, G)
        ecmp = dcm.vrp_to_ecmp(vrp, DZ)
        np.testing.assert_allclose(force_line_point(x, ecmp, fd), ecmp[:2], atol=1e-14)
    assert force_line_point(x, ecmp, [1.0, 2.0, 0.0]) == (ecmp[0], ecmp[1])  # no upward force: the point


@pytest.mark.slow
def test_standing_under_an_unknown_force_the_stationary_error_is_eq43():
    """Standing, an unknown 30 N lateral force on the torso from 1 s, no observer: the
    stationary DCM error (mean over the last 0.5 s) is b dF / (m k_xi) of eq. (43) (31.1 mm)
    to the issue's 10 % (measured 33.2 mm, +6.7 %: the QP's model lacks the force, so the
    accelerations it plans for the legs do not happen and the feet deliver 2 N less)."""
    force = np.array([0.0, 30.0, 0.0])
    settings = WalkSettings(start_time=100.0)
    result = run_walk(straight_walk(1, 0.3, 0.19), settings, duration=3.0, progress=False,
                      pushes=[Push(1.0, 5.0, tuple(force))])
    walk, logs = result.walk, result.logs
    b = dcm.dcm_time_constant(walk.delta_z_vrp, settings.g)
    t, xi = logs["dcm"]
    _, xi_d = logs["dcm_desired"]
    e = (xi - xi_d)[t >= t[-1] - 0.5].mean(axis=0)
    eq43 = b * force / (walk.mass * settings.k_xi)
    assert e[1] / eq43[1] == pytest.approx(1.0, abs=0.10)
    assert abs(e[0]) < 1e-3 and abs(e[2]) < 1e-3


@pytest.mark.parametrize("value, words", [("-0.1", ">= 0"), (".nan", "finite")])
def test_a_bad_lean_time_constant_exits_2_naming_the_key(value, words, tmp_path, capsys):
    path = tmp_path / "bad.yaml"
    path.write_text(f"plan: {{n_steps: 0}}\nsimulation: {{duration: 1.0}}\n"
                    f"controller: {{external_force_lean_time_constant: {value}}}\n")
    code = main(["walk", "--scenario", str(path), "--quiet"])
    _, err = capsys.readouterr()
    assert code == 2
    assert f"{path}: controller.external_force_lean_time_constant" in err and words in err
    with pytest.raises(InvalidInputError, match="external_force_lean_time_constant"):
        WalkSettings(external_force_lean_time_constant=float(value.replace(".nan", "nan")))


def test_toe_off_projection_system_is_told_the_known_force():
    """ToeOffEcmpProjection with a known 30 N lateral force: its eCMP plus b^2 f / m (the
    feet's, eq. 10) lies in the TOSP and is the projection of the commanded one's; its force
    is (34) of that eCMP. Without the input the system has no such port."""
    foot = FootGeometry()
    rear, front = Foothold((0.0, -0.095, 0.0), 0.0, Side.RIGHT), Foothold((0.3, 0.095, 0.0), 0.0, Side.LEFT)
    support = SupportState(Phase.DOUBLE_SUPPORT, 1, front, rear, True, True, None, None, 0.0, 0.1,
                           landed_side=Side.LEFT)
    system = ToeOffEcmpProjection(foot.length, foot.width, M, DZ, G, external_wrench=True)
    assert not ToeOffEcmpProjection(foot.length, foot.width, M, DZ, G).HasInputPort("external_wrench")
    ctx = system.CreateDefaultContext()
    f = np.array([0.0, 30.0, 0.0])
    com = np.array([0.15, 0.0, DZ])
    system.GetInputPort("com_position").FixValue(ctx, com)
    system.GetInputPort("support").FixValue(ctx, AbstractValue.Make(support))
    system.GetInputPort("toe_off").FixValue(ctx, np.array([1.0, -1.0, 1.0]))
    system.GetInputPort("external_wrench").FixValue(ctx, np.concatenate([np.zeros(3), f]))
    polygon = toe_off_support_polygon(rear, front, foot.length, foot.width)
    shift = (B * B / M) * f
    for ecmp in ([-0.05, -0.08, 0.0], [0.15, 0.0, 0.0], [0.4, 0.05, 0.0]):
        system.GetInputPort("vrp_command").FixValue(ctx, np.array(ecmp) + [0.0, 0.0, DZ])
        out = system.GetOutputPort("ecmp_projected").Eval(ctx)
        assert contains(polygon, out + shift, 1e-12)
        np.testing.assert_allclose((out + shift)[:2], project_into(polygon, (np.array(ecmp) + shift)[:2]), atol=1e-15)
        force = system.GetOutputPort("force_external_desired").Eval(ctx)
        np.testing.assert_allclose(force, dcm.desired_external_force(com, out + [0.0, 0.0, DZ], M, DZ, G), atol=1e-9)
