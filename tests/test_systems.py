"""Drake systems: ports, the walking state machine (Fig. 8), the generator and the
reduced closed loop tracking exactly."""

import math

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder

from dcm_drake.builders.reduced_model import build_reduced_walk, initial_com
from dcm_drake.core.dcm_trajectory import plan_dcm_trajectory
from dcm_drake.core.footstep_plan import Foothold, Side, straight_walk
from dcm_drake.core.walking_phases import Phase, phase_schedule
from dcm_drake.errors import InvalidInputError
from dcm_drake.experiments.fig9 import fig9_plan
from dcm_drake.systems.dcm_controller import DcmController, DcmController_
from dcm_drake.systems.dcm_trajectory_generator import DcmTrajectoryGenerator
from dcm_drake.systems.footstep_source import FootstepSource, StepAdjustment
from dcm_drake.systems.walking_state_machine import WalkingStateMachine


def ports(system):
    ins = {system.get_input_port(i).get_name(): system.get_input_port(i).size()
           for i in range(system.num_input_ports())}
    outs = {system.get_output_port(i).get_name(): system.get_output_port(i).size()
            for i in range(system.num_output_ports())}
    return ins, outs


def test_port_names_and_sizes():
    plan = straight_walk(2, 0.3)
    sm = WalkingStateMachine(plan)
    assert ports(sm)[0] == {"footstep_plan": 0}
    assert set(ports(sm)[1]) == {"phase", "step_index", "time_in_phase", "support", "previewed_steps",
                                 "phase_duration"}
    assert ports(sm)[1]["phase"] == 1 and ports(sm)[1]["time_in_phase"] == 1
    gen = DcmTrajectoryGenerator("ht", 0.8)
    assert ports(gen)[0] == {"phase": 1, "time_in_phase": 1, "support": 0, "previewed_steps": 0}
    assert ports(gen)[1] == {"dcm_desired": 3, "dcm_velocity_desired": 3, "vrp_desired": 3, "ecmp_desired": 3}
    c = DcmController(3.0, 0.8, 60.0)
    assert ports(c)[0] == {"com_position": 3, "com_velocity": 3, "dcm_desired": 3, "dcm_velocity_desired": 3}
    assert ports(c)[1] == {"vrp_command": 3, "ecmp_command": 3, "force_external_desired": 3, "force_total_command": 3}
    assert ports(FootstepSource(plan))[1] == {"footstep_plan": 0}


def test_controller_supports_autodiff_and_rejects_bad_gains():
    k, m = 3.0, 60.0
    c = DcmController(k, 0.8, m)
    assert DcmController_[float] is DcmController
    # The AutoDiffXd copy differentiates the tracking law: with F_c = m/b^2 (x - r_vrp) (36),
    # r_vrp = xi + k b (xi - xi_d) (32) and xi = x + b x_dot (3), dF_c/dx = -m k / b I and
    # dF_c/dx_dot = -m (1 + k b) / b I.
    from pydrake.autodiffutils import AutoDiffXd, ExtractGradient, InitializeAutoDiff

    ad = c.ToAutoDiffXd()
    context = ad.CreateDefaultContext()
    z = InitializeAutoDiff(np.array([0.1, -0.2, 0.8, 0.3, 0.0, -0.1]))[:, 0]
    ad.GetInputPort("com_position").FixValue(context, z[:3])
    ad.GetInputPort("com_velocity").FixValue(context, z[3:])
    for name, value in (("dcm_desired", [0.05, 0.0, 0.8]), ("dcm_velocity_desired", [0.0, 0.0, 0.0])):
        ad.GetInputPort(name).FixValue(context, [AutoDiffXd(v, np.zeros(6)) for v in value])  # constants
    gradient = ExtractGradient(ad.GetOutputPort("force_total_command").Eval(context))
    b = c.b
    np.testing.assert_allclose(gradient, np.hstack([-m * k / b * np.eye(3), -m * (1 + k * b) / b * np.eye(3)]),
                               rtol=1e-12)
    with pytest.raises(InvalidInputError, match="k_xi"):
        DcmController(0.0, 0.8, 60.0)
    with pytest.raises(InvalidInputError, match="delta_z_vrp"):
        DcmController(3.0, 0.0, 60.0)
    with pytest.raises(InvalidInputError, match="mass"):
        DcmController(3.0, 0.8, -1.0)


class Recorder:
    """Simulates source + state machine and records the phase at every tick."""

    def __init__(self, plan, period=1e-3, n_preview=4, start_time=0.0):
        b = DiagramBuilder()
        self.source = b.AddSystem(FootstepSource(plan, period))
        self.sm = b.AddSystem(WalkingStateMachine(plan, period, n_preview, start_time))
        b.Connect(self.source.get_output_port(), self.sm.GetInputPort("footstep_plan"))
        self.diagram = b.Build()
        self.sim = Simulator(self.diagram)
        self.ctx = self.sim.get_mutable_context()
        self.period = period

    def run(self, t_end):
        rows = []
        sm_ctx = self.sm.GetMyContextFromRoot(self.ctx)
        t = self.ctx.get_time()
        while t < t_end - 1e-12:
            t = round(t + self.period, 9)
            self.sim.AdvanceTo(t)
            s = self.sm.get_walking_state(sm_ctx)
            # The machine's state at t includes the transition of the tick at t (the
            # update that stores it runs when the simulator steps past t).
            rows.append((t, s.phase, s.step, s.window))
        return rows


def phases_of(rows):
    """(phase, step, start) for each change."""
    out = []
    for t, p, k, _ in rows:
        if not out or out[-1][:2] != (p, k):
            out.append((p, k, t))
    return out


def test_state_machine_follows_fig8_with_nominal_durations():
    plan = fig9_plan()
    rec = Recorder(plan)
    changes = phases_of(rec.run(5.0))
    expected = [(i.phase, i.step, round(i.t_start, 9)) for i in phase_schedule(plan)]
    # The first tick (t = 0) starts the initial transfer; recorded rows start at the first step.
    assert changes[0][:2] == (Phase.INITIAL_TRANSFER, 1)
    assert [(p, k) for p, k, _ in changes] == [(p, k) for p, k, _ in expected]
    for (p, k, t), (_, _, t_exp) in zip(changes[1:], expected[1:]):
        assert t == pytest.approx(t_exp, abs=1e-9), (p, k)
    assert changes[-1][:2] == (Phase.STANCE, plan.n_steps)  # ends in Stance


def test_preview_refreshed_at_each_single_support_start():
    plan = straight_walk(8, 0.3)
    rows = Recorder(plan, n_preview=4).run(9.0)
    windows = {}
    for t, p, k, w in rows:
        if p is Phase.SINGLE_SUPPORT:
            windows.setdefault(k, w)
            assert w is windows[k]  # the same window through the whole SS
            assert w.step == k and w.feet[0].position[0] == pytest.approx(plan.foot_sequence()[k - 1].position[0])
            assert len(w.feet) == min(4, plan.n_steps + 2 - k)
    assert sorted(windows) == list(range(1, 9))


def test_time_in_phase_and_step_index_outputs():
    plan = straight_walk(2, 0.3)
    rec = Recorder(plan)
    rec.run(1.25)
    ctx = rec.sm.GetMyContextFromRoot(rec.ctx)
    assert rec.sm.GetOutputPort("phase").Eval(ctx)[0] == float(Phase.SINGLE_SUPPORT)
    assert rec.sm.GetOutputPort("step_index").Eval(ctx)[0] == 1.0
    assert rec.sm.GetOutputPort("time_in_phase").Eval(ctx)[0] == pytest.approx(1.25 - 0.8, abs=1e-12)
    support = rec.sm.GetOutputPort("support").Eval(ctx)
    assert support.swing_side is Side.RIGHT and not support.right_in_contact and support.left_in_contact
    np.testing.assert_allclose(support.swing_target.position, plan.steps[0].position)


def test_plan_extended_while_walking_is_taken_up():
    plan = straight_walk(2, 0.3)
    rec = Recorder(plan)
    rec.run(1.2)  # in SS_1
    longer = plan.extended([Foothold([0.9, -0.1, 0], 0, Side.RIGHT), Foothold([1.2, 0.1, 0], 0, Side.LEFT)], 0.8)
    rec.source.set_plan(rec.source.GetMyMutableContextFromRoot(rec.ctx), longer)
    changes = phases_of(rec.run(5.0))
    steps = sorted({k for p, k, _ in changes if p is Phase.SINGLE_SUPPORT})
    assert steps == [1, 2, 3, 4]
    assert changes[-1][:2] == (Phase.STANCE, 4)
    # Extending after the walk ended starts a new initial transfer from Stance.
    even_longer = longer.extended([Foothold([1.5, -0.1, 0], 0, Side.RIGHT)], 0.8)
    rec.source.set_plan(rec.source.GetMyMutableContextFromRoot(rec.ctx), even_longer)
    changes = phases_of(rec.run(7.0))
    assert [c[:2] for c in changes] == [(Phase.INITIAL_TRANSFER, 5), (Phase.SINGLE_SUPPORT, 5),
                                        (Phase.DOUBLE_SUPPORT, 5), (Phase.STANCE, 5)]


def test_no_double_support_no_initial_transfer_and_delayed_start():
    plan = straight_walk(3, 0.3, t_step=0.5, t_ds=0.0, t_initial_transfer=0.0)
    changes = phases_of(Recorder(plan, start_time=0.3).run(2.5))
    assert [c[:2] for c in changes] == [(Phase.STANCE, 0), (Phase.SINGLE_SUPPORT, 1), (Phase.SINGLE_SUPPORT, 2),
                                        (Phase.SINGLE_SUPPORT, 3), (Phase.STANCE, 3)]
    assert [c[2] for c in changes[1:]] == pytest.approx([0.3, 0.8, 1.3, 1.8])


def test_step_adjustment_input_moves_the_landing_foot():
    plan = straight_walk(3, 0.3, t_step=0.5, t_ds=0.0, t_initial_transfer=0.0)
    b = DiagramBuilder()
    source = b.AddSystem(FootstepSource(plan))
    sm = b.AddSystem(WalkingStateMachine(plan))
    b.Connect(source.get_output_port(), sm.GetInputPort("footstep_plan"))
    b.ExportInput(source.GetInputPort("step_adjustment"), "adjust")
    d = b.Build()
    sim = Simulator(d)
    ctx = sim.get_mutable_context()
    moved = Foothold([0.35, -0.15, 0.0], 0.0, Side.RIGHT)
    d.get_input_port(0).FixValue(ctx, StepAdjustment(0, moved))
    sim.AdvanceTo(0.6)
    s = sm.get_walking_state(sm.GetMyContextFromRoot(ctx))
    np.testing.assert_allclose(s.right.position, moved.position)  # landed where adjusted
    np.testing.assert_allclose(s.window.feet[0].position, moved.position)  # and SS_2 plans from there
    with pytest.raises(InvalidInputError, match="feet cross"):
        source.adjust_step(source.GetMyMutableContextFromRoot(ctx), 1, Foothold([0.6, -0.3, 0], 0, Side.LEFT))


def test_generator_cache_recomputes_only_at_phase_changes():
    plan = straight_walk(4, 0.3)
    w = build_reduced_walk(plan, "cds")
    calls = []
    original = w.generator.generator.step_reference
    w.generator.generator.step_reference = lambda window: calls.append(window.step) or original(window)
    sim = Simulator(w.diagram)
    w.plant.set_com(w.plant.GetMyMutableContextFromRoot(sim.get_mutable_context()), initial_com(plan, 0.8))
    sim.AdvanceTo(5.0)
    # The step's reference is computed once per preview window (at the step's first phase:
    # IT or SS_k; DS_k keeps the window), never on the ticks in between.
    assert calls == [1, 2, 3, 4]


@pytest.mark.parametrize("gen", [pytest.param("disc", marks=pytest.mark.slow), "cds",
                                 pytest.param("ht", marks=pytest.mark.slow)])
def test_reduced_walk_tracks_fig9_plan_exactly(gen):
    plan = fig9_plan()
    w = build_reduced_walk(plan, gen, n_preview=None, k_xi=3.0)
    sim = Simulator(w.diagram)
    ctx = sim.get_mutable_context()
    w.plant.set_com(w.plant.GetMyMutableContextFromRoot(ctx), initial_com(plan, 0.8))
    sim.get_mutable_integrator().set_target_accuracy(1e-10)
    sim.AdvanceTo(5.5)
    t, dcm = w.log(ctx, "dcm")
    _, dcm_d = w.log(ctx, "dcm_desired")
    offline = plan_dcm_trajectory(plan, gen, n_preview=None).sample(t)
    np.testing.assert_allclose(dcm_d, offline["dcm"], atol=1e-12)  # the systems run the core exactly
    assert np.abs(dcm - dcm_d).max() < 1e-6
    np.testing.assert_allclose(dcm[-1], 0.5 * (plan.steps[-1].position + plan.steps[-2].position) + [0, 0, 0.8],
                               atol=1e-6)


def test_sampled_force_lag_is_the_exact_discretization_of_eq44():
    """SampledForceLag: a held step command F_c reaches F_c (1 - exp(-k_f t)) at every sample
    time t = k T (exact discretization of (44)); its output is its state (no feedthrough)."""
    from pydrake.systems.primitives import ConstantVectorSource

    from dcm_drake.systems.sampled_force_lag import SampledForceLag

    k_f, period = 3.0, 1e-3
    builder = DiagramBuilder()
    command = builder.AddSystem(ConstantVectorSource([10.0, -20.0, 700.0]))
    lag = builder.AddSystem(SampledForceLag(k_f, period, initial_force=(0.0, 0.0, 0.0)))
    builder.Connect(command.get_output_port(), lag.GetInputPort("force_command"))
    diagram = builder.Build()
    assert not lag.HasDirectFeedthrough(0, 0)
    simulator = Simulator(diagram)
    for steps in (1, 10, 500):
        simulator.AdvanceTo(steps * period)
        force = lag.GetOutputPort("force").Eval(lag.GetMyContextFromRoot(simulator.get_context()))
        np.testing.assert_allclose(force, np.array([10.0, -20.0, 700.0]) * (1.0 - math.exp(-k_f * steps * period)),
                                   rtol=1e-12)
    with pytest.raises(InvalidInputError, match="k_f"):
        SampledForceLag(0.0, period)
    # From the standing force F0 it moves as F_c + (F0 - F_c) exp(-k_f t).
    builder = DiagramBuilder()
    command = builder.AddSystem(ConstantVectorSource([10.0, -20.0, 700.0]))
    lag = builder.AddSystem(SampledForceLag(k_f, period, initial_force=(0.0, 0.0, 600.0)))
    builder.Connect(command.get_output_port(), lag.GetInputPort("force_command"))
    simulator = Simulator(builder.Build())
    for steps in (1, 7):
        simulator.AdvanceTo(steps * period)
        force = lag.GetOutputPort("force").Eval(lag.GetMyContextFromRoot(simulator.get_context()))
        decay = math.exp(-k_f * steps * period)
        np.testing.assert_allclose(force, [10.0 * (1 - decay), -20.0 * (1 - decay), 700.0 - 100.0 * decay],
                                   rtol=1e-12)


def test_force_lag_is_eq44():
    """force_lag: a step command F_c reaches F_c (1 - exp(-k_f t)) (the continuous (44));
    its output is its state."""
    from pydrake.systems.primitives import ConstantVectorSource

    from dcm_drake.builders.perturbations import force_lag

    k_f = 3.0
    builder = DiagramBuilder()
    command = builder.AddSystem(ConstantVectorSource([10.0, -20.0, 700.0]))
    lag = builder.AddSystem(force_lag(k_f))
    builder.Connect(command.get_output_port(), lag.get_input_port())
    assert not lag.HasDirectFeedthrough(0, 0)
    simulator = Simulator(builder.Build())
    simulator.get_mutable_integrator().set_target_accuracy(1e-10)
    for t in (0.1, 0.5, 2.0):
        simulator.AdvanceTo(t)
        force = lag.get_output_port().Eval(lag.GetMyContextFromRoot(simulator.get_context()))
        np.testing.assert_allclose(force, np.array([10.0, -20.0, 700.0]) * (1.0 - math.exp(-k_f * t)), rtol=1e-7)
    with pytest.raises(InvalidInputError, match="k_f"):
        force_lag(-1.0)


def test_immutable_values_are_shared_by_drake_instead_of_copied():
    """The frozen values that travel through Drake's abstract ports and states come back
    from its copies (AbstractValue.Clone, copy.deepcopy) as the same object; a plain
    Python object is copied."""
    import copy

    from pydrake.common.value import AbstractValue

    from dcm_drake.core.preview import preview_batch, preview_window
    from dcm_drake.core.terrain import BlockField
    from dcm_drake.systems.step_adjuster import AdjusterState

    plan = straight_walk(3, 0.3)
    values = [plan, plan.steps[0], plan.foot, plan.limits, StepAdjustment(0, plan.steps[0]), AdjusterState(),
              BlockField(n_columns=2), preview_window(plan, 1), preview_batch(plan)]
    for value in values:
        assert AbstractValue.Make(value).Clone().get_value() is value, type(value).__name__
        assert copy.deepcopy(value) is value, type(value).__name__
    plain = {"a": [1.0]}
    assert AbstractValue.Make(plain).Clone().get_value() is not plain


def test_force_windows_sum_the_active_pushes():
    """ForceWindows: the sum of the pushes with t_start <= t < t_start + duration; the
    PushSource applies the same force to its body."""
    from pydrake.multibody.plant import MultibodyPlant
    from pydrake.multibody.tree import SpatialInertia

    from dcm_drake.systems.pushes import ForceWindows, Push, PushSource

    pushes = [Push(0.1, 0.2, (1.0, 0.0, 0.0)), Push(0.2, 0.05, (0.0, 2.0, -3.0))]
    plant = MultibodyPlant(0.0)
    body = plant.AddRigidBody("box", SpatialInertia.SolidBoxWithMass(1.0, 0.1, 0.1, 0.1))
    plant.Finalize()
    windows, source = ForceWindows(pushes), PushSource(body, pushes)
    assert source.num_output_ports() == 1
    windows_context, source_context = windows.CreateDefaultContext(), source.CreateDefaultContext()
    for t, expected in ((0.05, [0, 0, 0]), (0.1, [1, 0, 0]), (0.2, [1, 2, -3]), (0.26, [1, 0, 0]), (0.31, [0, 0, 0])):
        windows_context.SetTime(t)
        source_context.SetTime(t)
        np.testing.assert_array_equal(windows.get_output_port().Eval(windows_context), expected)
        (applied,) = source.get_output_port().Eval(source_context)
        assert applied.body_index == body.index()
        np.testing.assert_array_equal(applied.F_Bq_W.translational(), expected)
        np.testing.assert_array_equal(applied.F_Bq_W.rotational(), [0, 0, 0])
    with pytest.raises(InvalidInputError, match="Push.duration"):
        Push(0.1, 0.0, (1.0, 0.0, 0.0))


def test_phase_numbers_decode_to_the_enum_and_bad_numbers_are_refused():
    from dcm_drake.core.walking_phases import Phase, phase_from_number

    for p in Phase:
        assert phase_from_number(float(p)) is Phase(int(p))
        assert phase_from_number(np.float64(p) + 1e-9) is p
    for bad in (-1.0, 4.0, 1.5, float("nan")):
        with pytest.raises(ValueError):
            phase_from_number(bad)
