"""The torque-controlled humanoid walking diagram (Sections IV-VII).

Plant: discrete ``MultibodyPlant`` (1 ms, SAP, point contact) with the robot of a
:class:`~dcm_drake.robots.config.RobotConfig` on the ground. Controller, at the
control period: footstep source -> walking state machine -> DCM trajectory generator
-> DCM controller -> force-mapping QP -> actuation; the swing-foot trajectory and the
CoM/DCM estimate (from the plant's state output only) are systems of their own. The
controller works on its own model of the robot (a second, continuous plant parsed from
the same file). With ``WalkSettings.sensors`` the simulated IMU, encoders and F/T sensors
are in the diagram (:mod:`dcm_drake.builders.sensing`), and with ``estimator:
kinematic_imu`` every controller system reads the state estimator's ``estimated_state``
instead of the plant's state (the true state is then only logged).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field

import numpy as np
from pydrake.geometry import Meshcat, MeshcatVisualizer, MeshcatVisualizerParams, Rgba, Role
from pydrake.math import RigidTransform, RotationMatrix
from pydrake.multibody.meshcat import ContactVisualizer, ContactVisualizerParams
from pydrake.multibody.plant import MultibodyPlant
from pydrake.systems.framework import Diagram, DiagramBuilder
from pydrake.systems.primitives import Adder, Gain, LogVectorOutput, Multiplexer, VectorLogSink, ZeroOrderHold

from dcm_drake.builders import add_offset, connect_walking_pipeline
from dcm_drake.builders.sensing import add_sensors, add_state_estimator
from dcm_drake.builders.simulated_robot import add_robot_plant, add_simulation
from dcm_drake.core.dcm import dcm_from_com, dcm_time_constant, dcm_tracking_vrp, vrp_to_ecmp
from dcm_drake.core.dcm_trajectory import check_generator_for_plan
from dcm_drake.core.foot_switch import foot_switch_params
from dcm_drake.core.footstep_plan import FootstepPlan
from dcm_drake.core.sensing import SensorSettings
from dcm_drake.core.settings import WalkSettings
from dcm_drake.core.terrain import Terrain
from dcm_drake.errors import InvalidInputError
from dcm_drake.robots.config import RobotConfig, load_robot_config
from dcm_drake.robots.model import RobotModel, non_foot_contacts
from dcm_drake.robots.plant_setup import add_robot
from dcm_drake.robots.standing import standing_configuration_ik
from dcm_drake.systems.centroidal_state_estimator import CentroidalStateEstimator
from dcm_drake.systems.dcm_controller import DcmController
from dcm_drake.systems.dcm_trajectory_generator import DcmTrajectoryGenerator, Lean
from dcm_drake.systems.external_wrench_observer import ExternalWrenchObserver
from dcm_drake.systems.foot_switch import FootSwitch
from dcm_drake.systems.footstep_source import FootstepSource
from dcm_drake.systems.force_mapping_qp import ForceMappingQP
from dcm_drake.systems.humanoid_step_adjuster import HumanoidStepAdjuster
from dcm_drake.systems.pushes import KnownExternalWrench, PushSource, push_bodies
from dcm_drake.systems.sampled_force_lag import SampledForceLag
from dcm_drake.systems.sole_pose_sensor import SolePoseSensor
from dcm_drake.systems.swing_foot import SwingFootTrajectory
from dcm_drake.systems.toe_off import ToeOffEcmpProjection, ToeOffSwitch
from dcm_drake.systems.walking_state_machine import WalkingStateMachine
from dcm_drake.visualization.walk_markers import add_walk_markers, frame_plan_camera


@dataclass
class HumanoidWalk:
    """A built walking diagram, its systems, logs and initial state."""

    diagram: Diagram
    plan: FootstepPlan
    settings: WalkSettings
    plant: MultibodyPlant
    model: RobotModel
    control_plant: MultibodyPlant
    control_model: RobotModel
    q0: np.ndarray
    delta_z_vrp: float
    mass: float
    systems: dict = field(default_factory=dict)
    logger: VectorLogSink | None = None
    log_columns: dict[str, slice] = field(default_factory=dict)
    meshcat: Meshcat | None = None
    terrain: Terrain | None = None  # the world the plant simulates (None: flat ground)
    derived_logs: "DerivedLogs | None" = None
    mujoco: object = None  # the MujocoPlant that simulates the robot (simulation.engine: mujoco), else None
    _scratch: object = field(default=None, repr=False)
    pushes: tuple = ()  # the Push es that act on the simulated robot (known to the controller or not)
    terrain_map: Terrain | None = None  # what the plan, the swing and the step adjuster know

    @property
    def log_names(self) -> list[str]:
        if self.derived_logs is None:
            return list(self.log_columns)
        return self.derived_logs.names(self.log_columns)

    def logs(self, root_context) -> dict[str, tuple[np.ndarray, np.ndarray]]:
        """Every log as ``{name: (times, data (m, n))}``, sampled at the control ticks."""
        entries = self.logger.FindLog(root_context)
        times, data = entries.sample_times(), entries.data().T
        columns = {name: data[:, cols] for name, cols in self.log_columns.items()}
        if self.derived_logs is None:
            return {name: (times, v) for name, v in columns.items()}
        columns.update(self.derived_logs(columns))
        return {name: (times, columns[name]) for name in self.derived_logs.names(self.log_columns)}

    def log(self, root_context, name: str):
        """``(times, data (m, n))`` of log ``name``."""
        if name not in self.log_columns or name.startswith("_"):
            return self.logs(root_context)[name]
        entries = self.logger.FindLog(root_context)
        return entries.sample_times(), entries.data()[self.log_columns[name]].T

    def plant_context(self, root_context):
        """The ``MultibodyPlant``'s context holding the simulated state (MuJoCo engine: a
        context of the plant, which is not in the diagram, set to the MuJoCo state)."""
        if self.mujoco is None:
            return self.plant.GetMyContextFromRoot(root_context)
        if self._scratch is None:
            self._scratch = self.plant.CreateDefaultContext()
        self.plant.SetPositionsAndVelocities(self._scratch, self.mujoco.GetPlantState(
            self.mujoco.GetMyContextFromRoot(root_context)))
        return self._scratch

    def non_foot_contact_names(self, root_context) -> list[str]:
        """The robot's bodies other than the feet that touched something in the last step."""
        if self.mujoco is None:
            results = self.plant.get_contact_results_output_port().Eval(self.plant_context(root_context))
            return non_foot_contacts(self.plant, self.model, results)
        return self.mujoco.non_foot_contact_names()

    def set_initial_state(self, root_context) -> None:
        if self.mujoco is not None:
            self.mujoco.SetPlantState(self.mujoco.GetMyMutableContextFromRoot(root_context),
                                      np.concatenate([self.q0, np.zeros(self.model.nv)]))
        else:
            plant_context = self.plant.GetMyMutableContextFromRoot(root_context)
            self.plant.SetPositions(plant_context, self.model.instance, self.q0)
            self.plant.SetVelocities(plant_context, self.model.instance, np.zeros(self.model.nv))
        if self.systems.get("sensors") is not None:
            self.systems["sensors"].seed(root_context)
        # The logger records its first sample when the simulator is initialized, before the
        # hold's first sampling update: start the hold at the logged ports' initial values.
        mux = self.diagram.GetSubsystemByName("log_multiplexer")
        hold = self.diagram.GetSubsystemByName("log_hold")
        values = mux.get_output_port().Eval(mux.GetMyContextFromRoot(root_context))
        hold.GetMyMutableContextFromRoot(root_context).SetDiscreteState(values)


@dataclass(frozen=True)
class DerivedLogs:
    """The DCM law's signals that only the log reads (nothing in the controller evaluates
    them), computed after the run from logged ports that the tick evaluates anyway: the
    same arithmetic as the systems' outputs, on every sample at once (so the same numbers).
    ``vrp_desired`` (24) from the DCM reference, ``dcm`` (3) from the estimated CoM state,
    ``vrp_command`` (32) from the DCM the controller saw, ``ecmp_command`` (11)."""

    b: float  # of the generator, the estimator and the controller (one delta_z_vrp, one g)
    k_xi: float
    delta_z_vrp: float
    # Where each derived log goes among the logged ones (the order the logs had when all
    # were logged): after the named logged port.
    after = {"dcm_desired": ("vrp_desired",), "ecmp_desired": ("dcm",), "com": ("vrp_command", "ecmp_command")}

    def names(self, logged) -> list[str]:
        """The public log names: the logged ports (not those named with "_") and the derived."""
        out = []
        for name in logged:
            if not name.startswith("_"):
                out += [name, *self.after.get(name, ())]
        return out

    def __call__(self, c: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
        b = self.b
        dcm_d, dcm_vel_d = c["dcm_desired"], c["_dcm_velocity_desired"]
        out = {"vrp_desired": dcm_d - b * dcm_vel_d, "dcm": dcm_from_com(c["com"], c["_com_velocity"], b)}
        xi = (out["dcm"] if "_controller_com" not in c
              else dcm_from_com(c["_controller_com"], c["_controller_com_velocity"], b))
        out["vrp_command"] = dcm_tracking_vrp(xi, dcm_d, dcm_vel_d, self.k_xi, b)
        out["ecmp_command"] = vrp_to_ecmp(out["vrp_command"], self.delta_z_vrp)
        return out


def _add_logs(builder: DiagramBuilder, ports: dict, period: float) -> tuple[VectorLogSink, dict]:
    """Log ``ports`` ({name: port}) as the controller saw them: one (C++) Multiplexer and
    ZeroOrderHold sample them all at the control ticks, in the same context as the QP's
    update (their values are cached there, not recomputed after the plant's step), and
    one logger records the hold's state. Returns the logger and each name's columns."""
    sizes = [p.size() for p in ports.values()]
    mux = builder.AddNamedSystem("log_multiplexer", Multiplexer(sizes))
    for i, p in enumerate(ports.values()):
        builder.Connect(p, mux.get_input_port(i))
    hold = builder.AddNamedSystem("log_hold", ZeroOrderHold(period, sum(sizes)))
    builder.Connect(mux.get_output_port(), hold.get_input_port())
    logger = LogVectorOutput(hold.get_output_port(), builder, period)
    logger.set_name("log")
    columns, start = {}, 0
    for name, size in zip(ports, sizes):
        columns[name] = slice(start, start + size)
        start += size
    return logger, columns


def _with_sole(gains, robot):
    """The estimator's gains with the robot config's ``sole_stiffness`` (unless set already)."""
    if gains.sole_stiffness > 0.0 or robot.sole_stiffness <= 0.0:
        return gains
    return dataclasses.replace(gains, sole_stiffness=robot.sole_stiffness)


def initial_standing_configuration(plant, model, plan: FootstepPlan, com_height: float | None = None) -> np.ndarray:
    """Both soles flat on the plan's initial footholds, CoM above their midpoint (at
    ``com_height`` above it, if given; otherwise as the nominal posture puts it)."""
    poses = [RigidTransform(RotationMatrix.MakeZRotation(f.yaw), f.position)
             for f in (plan.initial_left, plan.initial_right)]
    return standing_configuration_ik(plant, model, *poses, com_height=com_height)


def check_plan_for_humanoid(plan: FootstepPlan, terrain: Terrain | None) -> None:
    """Both feet support the robot between steps (``t_ds > 0``), and every foothold lies on
    the ground: the floor (z = 0) or ``terrain``'s surface."""
    if not plan.t_ds > 0.0:
        raise InvalidInputError("FootstepPlan.t_ds", "must be > 0 s for the humanoid (both feet support the robot "
                                "between steps)", plan.t_ds)
    feet = {"initial_left": plan.initial_left, "initial_right": plan.initial_right,
            **{f"steps[{i}]": f for i, f in enumerate(plan.steps)}}
    for name, f in feet.items():
        ground = 0.0 if terrain is None else terrain.height(*f.position[:2])
        if abs(f.position[2] - ground) > 1e-6:
            raise InvalidInputError(f"FootstepPlan.{name}.position",
                                    f"z = {f.position[2]:.4g} m is not on the ground (z = {ground:.4g} m there)",
                                    f.position.tolist())


def build_humanoid_walk(plan: FootstepPlan, robot: RobotConfig | None = None,
                        settings: WalkSettings = WalkSettings(), *, meshcat: Meshcat | None = None,
                        terrain: Terrain | None = None, pushes=(), footstep_source=None,
                        terrain_map: Terrain | None = None) -> HumanoidWalk:
    """The walking diagram for ``plan`` on flat ground, or on ``terrain`` (its boxes as
    collision and visual geometry; the swing feet clear them). ``pushes``
    (:class:`~dcm_drake.systems.pushes.Push`) act on the torso or the body they name; the
    controller is told those marked ``known`` (:class:`KnownExternalWrench`) and, with
    ``settings.external_force_observer``, estimates the rest (:class:`ExternalWrenchObserver`);
    both enter the force-mapping QP's wrench balance. ``settings.payloads`` are added to the
    simulated robot only. ``footstep_source``: a
    system with output ``footstep_plan`` to use instead of a :class:`FootstepSource` of
    ``plan`` (which then gives the initial stance); its inputs ``phase`` and
    ``step_index``, if it has them, are connected to the state machine's outputs (e.g.
    :func:`dcm_drake.systems.steering.steering_diagram`). ``terrain_map``: the terrain the
    controller knows (the plan's footholds lie on it, the swing feet clear it, the step
    adjuster steps on it); default: ``terrain`` itself.

    ``settings.touchdown_detection``: a :class:`FootSwitch` on the measured foot wrenches
    and a :class:`SolePoseSensor` drive the state machine's single supports (the state
    machine and the swing get :meth:`WalkSettings.touchdown_params`); without it neither
    is built and the phases are timed."""
    robot = load_robot_config() if robot is None else robot
    s = settings
    known = terrain if terrain_map is None else terrain_map
    check_plan_for_humanoid(plan, known)
    builder = DiagramBuilder()
    simulated = add_robot_plant(builder, robot, s, terrain)  # the MultibodyPlant, in the diagram for drake
    plant, scene_graph, instance, model = simulated.plant, simulated.scene_graph, simulated.instance, simulated.model
    bodies = push_bodies(plant, instance, model.torso_body, pushes)  # an unknown body is refused here
    control_plant = MultibodyPlant(0.0)
    control_plant.mutable_gravity_field().set_gravity_vector([0.0, 0.0, -s.controller_g])  # the assumed
    control_instance = add_robot(control_plant, robot)
    control_plant.Finalize()
    control_model = RobotModel.build(control_plant, robot, control_instance)
    told = s.external_force_observer or any(p.known for p in pushes)  # the QP is told an external wrench

    q0 = initial_standing_configuration(control_plant, control_model, plan, s.delta_z_vrp)
    plant.SetDefaultPositions(instance, q0)  # the default context is the initial standing state
    add_simulation(builder, simulated)  # the engine (starts from the plant's default state) and contact sensing
    sensor = simulated.sensor
    context = control_plant.CreateDefaultContext()
    control_plant.SetPositions(context, q0)
    mass = control_plant.CalcTotalMass(context)
    com0 = control_plant.CalcCenterOfMassPositionInWorld(context)
    mid = 0.5 * (plan.initial_left.position + plan.initial_right.position)
    dz = float(com0[2] - mid[2]) if s.delta_z_vrp is None else s.delta_z_vrp
    b = dcm_time_constant(dz, s.controller_g)

    if footstep_source is None:
        source = builder.AddNamedSystem("footstep_source", FootstepSource(plan, s.control_period,
                                                                          accept_adjustments=s.step_adjustment))
    else:
        if s.step_adjustment and not footstep_source.HasInputPort("step_adjustment"):
            raise InvalidInputError("WalkSettings.step_adjustment", "needs a footstep source with a "
                                    "step_adjustment input", type(footstep_source).__name__)
        source = builder.AddSystem(footstep_source)
    # Every controller system ticks with the plant: one simulator step per control tick
    # (the state machine's outputs show the tick's transition; see WalkingStateMachine).
    touchdown = s.touchdown_params() if s.touchdown_detection else None
    if touchdown is not None and s.engine != "drake":  # its sole poses come from the MultibodyPlant in the diagram
        raise InvalidInputError("controller.touchdown_detection", "needs the drake engine (simulation.engine: drake)",
                                s.engine)
    sm = builder.AddNamedSystem("walking_state_machine", WalkingStateMachine(
        plan, s.control_period, s.n_preview, s.start_time, follow_plan_in_single_support=s.step_adjustment,
        touchdown=touchdown))
    lean = None  # the plan leans into the known forces (eq. 10): only when one is known
    if any(p.known for p in pushes) and s.external_force_lean_time_constant > 0.0:
        lean = Lean((1.0 + s.mass_estimate_error) * mass, s.external_force_lean_time_constant, s.control_period)
    gen = builder.AddNamedSystem("dcm_trajectory_generator", DcmTrajectoryGenerator(s.generator, dz, s.controller_g,
                                                                                  s.touchdown_detection, lean))
    check_generator_for_plan(gen.generator, plan)
    estimator = builder.AddNamedSystem("centroidal_state_estimator",
                                       CentroidalStateEstimator(control_plant, control_instance, b))
    mass_hat = (1.0 + s.mass_estimate_error) * mass  # the controller's estimate of the mass
    controller = builder.AddNamedSystem("dcm_controller", DcmController(s.k_xi, dz, mass_hat, s.controller_g))
    swing = builder.AddNamedSystem("swing_foot_trajectory", SwingFootTrajectory(
        control_plant, control_model, s.swing_clearance, s.swing_travel, known, plan.foot.length,
        s.control_period, retarget=s.step_adjustment, touchdown=touchdown))
    qp = builder.AddNamedSystem("force_mapping_qp", ForceMappingQP(
        control_plant, control_model, plan.foot, period=s.control_period, weights=s.weights, gains=s.gains,
        mu=s.mu, solver=s.solver, gravity=s.gravity, external_wrench=told))

    true_state = state = simulated.state_port()
    # Sensors (none by default: the controller reads the true state) and the estimator.
    sensors = state_estimator = None
    sensor_settings = s.sensors if s.sensors is not None or s.estimator == "ground_truth" else SensorSettings()
    if sensor_settings is not None:
        if simulated.engine != "drake":  # the IMU is Drake's Gyroscope and Accelerometer on the plant
            raise InvalidInputError("sensors", "are simulated with the drake engine only (simulation.engine: drake)",
                                    type(sensor_settings).__name__)
        sensors = add_sensors(builder, plant, model, control_plant, control_model, robot, sensor_settings,
                              s.control_period, s.g, sensor.GetOutputPort("foot_wrenches"))
    if s.estimator == "kinematic_imu":
        x0 = np.concatenate([q0, np.zeros(control_plant.num_velocities())])
        state_estimator = add_state_estimator(builder, sensors, control_plant, control_model, s.control_period,
                                              s.g, x0, mass, _with_sole(s.estimator_gains, robot), terrain)
        state = state_estimator.GetOutputPort("estimated_state")  # every controller system reads the estimate
    connect_walking_pipeline(builder, source, sm, gen)
    for name in ("phase", "step_index"):
        if footstep_source is not None and source.HasInputPort(name):
            builder.Connect(sm.GetOutputPort(name), source.GetInputPort(name))
    builder.Connect(state, estimator.GetInputPort("plant_state"))
    perturbations = {}  # the model errors of Sec. VI that the settings ask for, by system name
    com_position, com_velocity = estimator.GetOutputPort("com_position"), estimator.GetOutputPort("com_velocity")
    if any(s.com_estimate_offset):
        offset = perturbations["com_measurement_offset"] = add_offset(  # (37): x_hat = x + delta_x
            builder, com_position, s.com_estimate_offset, "com_measurement_offset")
        com_position = offset.get_output_port()  # (the offset is constant: the velocity is the true one)
    builder.Connect(com_position, controller.GetInputPort("com_position"))
    builder.Connect(com_velocity, controller.GetInputPort("com_velocity"))
    builder.Connect(gen.GetOutputPort("dcm_desired"), controller.GetInputPort("dcm_desired"))
    builder.Connect(gen.GetOutputPort("dcm_velocity_desired"), controller.GetInputPort("dcm_velocity_desired"))
    builder.Connect(sm.GetOutputPort("support"), swing.GetInputPort("support"))
    builder.Connect(state, swing.GetInputPort("plant_state"))
    builder.Connect(state, qp.GetInputPort("plant_state"))
    if s.toe_off:
        knees = {1.0: control_model.left_foot.knee_q_index, -1.0: control_model.right_foot.knee_q_index}
        nx = control_plant.num_positions() + control_plant.num_velocities()
        toe = builder.AddNamedSystem("toe_off_switch", ToeOffSwitch(
            plan.foot.length, plan.foot.width, knees, s.control_period, s.toe_off_knee_threshold, n_state=nx,
            external_force=(mass_hat, b) if told else None))
        projection = builder.AddNamedSystem("toe_off_ecmp_projection", ToeOffEcmpProjection(
            plan.foot.length, plan.foot.width, mass_hat, dz, s.controller_g, external_wrench=told))
        builder.Connect(sm.GetOutputPort("support"), toe.GetInputPort("support"))
        builder.Connect(gen.GetOutputPort("ecmp_desired"), toe.GetInputPort("ecmp_desired"))
        builder.Connect(state, toe.GetInputPort("plant_state"))
        builder.Connect(controller.GetOutputPort("vrp_command"), projection.GetInputPort("vrp_command"))
        builder.Connect(com_position, projection.GetInputPort("com_position"))
        builder.Connect(sm.GetOutputPort("support"), projection.GetInputPort("support"))
        builder.Connect(toe.GetOutputPort("toe_off"), projection.GetInputPort("toe_off"))
        builder.Connect(toe.GetOutputPort("toe_off"), qp.GetInputPort("toe_off"))
        force = projection.GetOutputPort("force_external_desired")
    else:
        force = controller.GetOutputPort("force_external_desired")
    if s.force_lag_k_f is not None:
        # ticks with the QP; starts at the standing force
        lag = perturbations["force_lag"] = builder.AddNamedSystem(
            "force_lag", SampledForceLag(s.force_lag_k_f, s.control_period, (0.0, 0.0, mass_hat * s.controller_g)))
        builder.Connect(force, lag.GetInputPort("force_command"))
        force = lag.GetOutputPort("force")
    builder.Connect(force, qp.GetInputPort("force_external_desired"))
    builder.Connect(gen.GetOutputPort("ecmp_desired"), qp.GetInputPort("ecmp_desired"))
    builder.Connect(com_position, qp.GetInputPort("com_position"))
    builder.Connect(sm.GetOutputPort("support"), qp.GetInputPort("support"))
    builder.Connect(swing.GetOutputPort("swing_reference"), qp.GetInputPort("swing_reference"))
    builder.Connect(qp.GetOutputPort("actuation"), simulated.actuation_port())
    if sensor.HasInputPort("body_poses"):  # the Drake engine's contact sensor: the sole frames for foot_wrenches
        builder.Connect(plant.get_body_poses_output_port(), sensor.GetInputPort("body_poses"))
    foot_switch = None
    if touchdown is not None:
        foot_switch = builder.AddNamedSystem("foot_switch", FootSwitch(
            foot_switch_params(robot.foot_switch, plan.foot.length, plan.foot.width, mass * s.controller_g), s.control_period))
        soles = builder.AddNamedSystem("sole_pose_sensor", SolePoseSensor(plant, model))
        builder.Connect(sensor.GetOutputPort("foot_wrenches"), foot_switch.GetInputPort("foot_wrenches"))
        builder.Connect(plant.get_body_poses_output_port(), soles.GetInputPort("body_poses"))
        builder.Connect(foot_switch.GetOutputPort("foot_contact"), sm.GetInputPort("foot_contact"))
        builder.Connect(soles.GetOutputPort("sole_poses"), sm.GetInputPort("sole_poses"))
    adjuster = None
    if s.step_adjustment:
        adjuster = builder.AddNamedSystem("step_adjuster", HumanoidStepAdjuster(
            plan, generator=s.generator, delta_z_vrp=dz, g=s.controller_g, n_preview=s.n_preview, terrain=known,
            period=s.control_period, params=s.step_adjustment_params))
        dcm_port = estimator.GetOutputPort("dcm")
        if lean is not None:  # the adjuster plans on the plan without the lean: it sees xi - s (C++ systems)
            relative = builder.AddNamedSystem("dcm_relative_to_lean", Adder(2, 3))
            minus = builder.AddNamedSystem("minus_vrp_shift", Gain(-1.0, 3))
            builder.Connect(gen.GetOutputPort("vrp_shift"), minus.get_input_port())
            builder.Connect(dcm_port, relative.get_input_port(0))
            builder.Connect(minus.get_output_port(), relative.get_input_port(1))
            dcm_port = relative.get_output_port()
        builder.Connect(dcm_port, adjuster.GetInputPort("dcm"))
        builder.Connect(sm.GetOutputPort("support"), adjuster.GetInputPort("support"))
        builder.Connect(source.GetOutputPort("footstep_plan"), adjuster.GetInputPort("footstep_plan"))
        builder.Connect(adjuster.GetOutputPort("step_adjustment"), source.GetInputPort("step_adjustment"))
    if pushes:
        push = builder.AddNamedSystem("pushes", PushSource(bodies, pushes))
        builder.Connect(push.get_output_port(), simulated.applied_spatial_force_port())
    external, told_wrench = {}, None
    if told:
        external, told_wrench = _add_external_wrench(builder, s, pushes, plant, sensor, control_plant,
                                                     control_model, state, com_position, qp)
    if lean is not None:
        builder.Connect(external["known_external_wrench"].GetOutputPort("external_wrench"),
                        gen.GetInputPort("external_wrench"))
    if told and s.toe_off:  # the feet's eCMP in the toe-off support polygon (eq. 10)
        builder.Connect(told_wrench, toe.GetInputPort("external_wrench"))
        builder.Connect(told_wrench, projection.GetInputPort("external_wrench"))

    # The logs. vrp_desired, dcm, vrp_command and ecmp_command are derived afterwards
    # (DerivedLogs) from the ports named with "_": no Python call per tick for them.
    ports = {}
    for name, port in (("dcm_desired", gen.GetOutputPort("dcm_desired")),
                       ("_dcm_velocity_desired", gen.GetOutputPort("dcm_velocity_desired")),
                       ("ecmp_desired", gen.GetOutputPort("ecmp_desired")),
                       ("com", estimator.GetOutputPort("com_position")),
                       ("_com_velocity", estimator.GetOutputPort("com_velocity")),
                       ("force_external_desired", controller.GetOutputPort("force_external_desired")),
                       ("phase", sm.GetOutputPort("phase")),
                       ("step_index", sm.GetOutputPort("step_index")),
                       ("qp_status", qp.GetOutputPort("qp_status")),
                       ("contact_forces_planned", qp.GetOutputPort("contact_forces_planned")),
                       ("foot_forces", sensor.GetOutputPort("foot_forces")),
                       ("non_foot_contacts", sensor.GetOutputPort("non_foot_contacts")),
                       ("swing_position_desired", swing.GetOutputPort("swing_position_desired")),
                       ("state", true_state)):
        ports[name] = port
    if perturbations.get("com_measurement_offset") is not None:  # the CoM state the controller saw
        ports["_controller_com"], ports["_controller_com_velocity"] = com_position, com_velocity
    truth = None
    if state_estimator is not None:  # the truth, for the logs and summaries only
        truth = builder.AddNamedSystem("centroidal_state_truth",
                                       CentroidalStateEstimator(control_plant, control_instance, b))
        builder.Connect(true_state, truth.GetInputPort("plant_state"))
        ports["estimated_state"] = state
        ports["dcm_true"] = truth.GetOutputPort("dcm")
        ports["com_true"] = truth.GetOutputPort("com_position")
    if sensors is not None:
        ports["foot_wrenches_measured"] = sensors.ports["foot_wrenches"]
    if s.toe_off:
        ports["toe_off"] = toe.GetOutputPort("toe_off")
    if adjuster is not None:
        ports["step_adjustment"] = adjuster.GetOutputPort("adjustment_log")
    derived = DerivedLogs(b, s.k_xi, dz)
    if told:
        ports["external_wrench"] = told_wrench
    if "external_wrench_observer" in external:
        ports["external_wrench_estimate"] = external["external_wrench_observer"].GetOutputPort(
            "external_wrench_estimate")
    if foot_switch is not None:
        ports["foot_wrenches"] = sensor.GetOutputPort("foot_wrenches")
        ports["foot_contact"] = foot_switch.GetOutputPort("foot_contact")
        ports["phase_duration"] = sm.GetOutputPort("phase_duration")
    logger, log_columns = _add_logs(builder, ports, s.log_period)
    if meshcat is not None:
        # Meshcat only (AddDefaultVisualization would also publish LCM messages, and
        # draws contact forces at 10 N/m: metres-long arrows for this robot).
        MeshcatVisualizer.AddToBuilder(builder, scene_graph, meshcat, MeshcatVisualizerParams(
            role=Role.kIllustration, prefix="illustration"))
        MeshcatVisualizer.AddToBuilder(builder, scene_graph, meshcat, MeshcatVisualizerParams(
            role=Role.kProximity, prefix="proximity", default_color=Rgba(0.8, 0.0, 0.0, 0.5),
            visible_by_default=False))
        if simulated.engine == "drake":  # (it draws the MultibodyPlant's contact results)
            ContactVisualizer.AddToBuilder(builder, plant, meshcat, ContactVisualizerParams(
                newtons_per_meter=1000.0, radius=0.004))  # 0.1 m per 100 N
        marked = dict(generator=gen, estimator=estimator, controller=controller, state_machine=sm)
        if s.step_adjustment:
            marked["source"] = source
        add_walk_markers(builder, meshcat, marked, plan, dz)
        frame_plan_camera(meshcat, plan)
    diagram = builder.Build()
    diagram.set_name("humanoid_walk")
    systems = dict(sensors=sensors, state_estimator=state_estimator, centroidal_truth=truth, source=source, state_machine=sm, generator=gen, estimator=estimator, controller=controller,
                   swing=swing, qp=qp, sensor=sensor, scene_graph=scene_graph)
    if foot_switch is not None:
        systems.update(foot_switch=foot_switch, sole_pose_sensor=soles)
    if s.toe_off:
        systems.update(toe_off_switch=toe, toe_off_ecmp_projection=projection)
    systems.update(perturbations)
    systems.update(external)
    if adjuster is not None:
        systems["step_adjuster"] = adjuster
    return HumanoidWalk(diagram, plan, s, plant, model, control_plant, control_model, q0, dz, mass, systems,
                        logger, log_columns, meshcat, terrain, derived_logs=derived,
                        mujoco=None if simulated.engine == "drake" else sensor,
                        pushes=tuple(pushes), terrain_map=known)


def _add_external_wrench(builder, s: WalkSettings, pushes, plant, sensor, control_plant, control_model, state,
                         com_position, qp) -> dict:
    """What the QP is told of the external wrench (Sec. II: the eCMP encodes every
    external force): the known pushes (:class:`KnownExternalWrench`) and, with the
    observer, its estimate of the rest (:class:`ExternalWrenchObserver`, the known part
    included). Returns the systems added, by name, and the port the QP reads."""
    added = {}
    source = None
    if any(p.known for p in pushes):
        source = added["known_external_wrench"] = builder.AddNamedSystem("known_external_wrench", KnownExternalWrench(
            control_plant, push_bodies(control_plant, control_model.instance, control_model.torso_body, pushes),
            pushes))
        builder.Connect(state, source.GetInputPort("plant_state"))
        builder.Connect(com_position, source.GetInputPort("com_position"))
        wrench = source.GetOutputPort("external_wrench")
    if s.external_force_observer:
        observer = added["external_wrench_observer"] = builder.AddNamedSystem(
            "external_wrench_observer", ExternalWrenchObserver(
                control_plant, control_model, bandwidth=s.external_force_observer_bandwidth,
                period=s.control_period, g=s.g))
        builder.Connect(sensor.GetOutputPort("foot_wrenches"), observer.GetInputPort("foot_wrenches"))
        builder.Connect(state, observer.GetInputPort("plant_state"))
        if source is not None:
            builder.Connect(wrench, observer.GetInputPort("known_wrench"))
            builder.Connect(source.GetOutputPort("external_generalized_force"),
                            observer.GetInputPort("known_generalized_force"))
        source, wrench = observer, observer.GetOutputPort("external_wrench_estimate")
    builder.Connect(wrench, qp.GetInputPort("external_wrench"))
    builder.Connect(source.GetOutputPort("external_generalized_force"), qp.GetInputPort("external_generalized_force"))
    return added, wrench
