import os

import numpy as np
import pytest
from hypothesis import settings

settings.register_profile("default", deadline=None, max_examples=60)
settings.register_profile("ci", deadline=None, max_examples=100, derandomize=True)
settings.load_profile("ci" if os.environ.get("CI") else "default")


@pytest.fixture
def rng():
    return np.random.default_rng(12345)


@pytest.fixture(scope="module")
def standing_robot():
    """The humanoid (the controller's continuous plant) standing on the initial feet of a
    short plan: ``plant, model, plan, q0, x0, com, mass``."""
    from pydrake.multibody.plant import MultibodyPlant

    from dcm_drake.builders.humanoid_walk import initial_standing_configuration
    from dcm_drake.core.footstep_plan import straight_walk
    from dcm_drake.robots.config import load_robot_config
    from dcm_drake.robots.model import RobotModel
    from dcm_drake.robots.plant_setup import add_robot

    config = load_robot_config()
    plant = MultibodyPlant(0.0)
    instance = add_robot(plant, config)
    plant.Finalize()
    model = RobotModel.build(plant, config, instance)
    plan = straight_walk(2, 0.3, 0.19)
    q0 = initial_standing_configuration(plant, model, plan)
    ctx = plant.CreateDefaultContext()
    plant.SetPositions(ctx, q0)
    return dict(plant=plant, model=model, plan=plan, q0=q0, x0=np.concatenate([q0, np.zeros(model.nv)]),
                com=plant.CalcCenterOfMassPositionInWorld(ctx), mass=plant.CalcTotalMass(ctx))


# ---- scheduling on the README's two workers (python -m pytest -n 2) -------------------------
# xdist's default "load" scheduling hands tests out in collection order, so the long walks of
# the modules collected last kept one worker busy while the other idled (measured: the workers
# used 89 % of their 2 x 29 minutes). The heaviest modules go first (their wall time in a
# 2-worker run, seconds: only the order matters, a stale figure costs no correctness), each
# module's tests kept together in their order (module fixtures), and an idle worker steals
# half of the other's queue.
MODULE_COST_S = {
    "tests/test_sweeps.py": 1223, "tests/test_walk.py": 767, "tests/test_mujoco_walks.py": 474,
    "tests/test_robot_scenarios.py": 440, "tests/test_walk_anywhere.py": 215, "tests/test_step_adjustment.py": 112,
    "tests/test_pip.py": 108, "tests/test_humanoid_robustness.py": 81, "tests/test_step_adjustment_reference.py": 50,
    "tests/test_blind_sweep.py": 55, "tests/test_external_forces.py": 40, "tests/test_systems.py": 37,
    "tests/test_state_estimation.py": 34, "tests/test_sensing.py": 31, "tests/test_steering.py": 29,
}


def _module(item) -> str:
    return item.nodeid.split("::")[0]


def pytest_collection_modifyitems(config, items):
    first = {}
    for i, item in enumerate(items):
        first.setdefault(_module(item), i)
    items.sort(key=lambda item: (-MODULE_COST_S.get(_module(item), 0), first[_module(item)]))


def pytest_xdist_make_scheduler(config, log):
    from xdist.scheduler import WorkStealingScheduling

    return WorkStealingScheduling(config, log)
