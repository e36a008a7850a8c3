"""Monte Carlo sweeps: seeds, sampling, rate tables, every backend (incl. a dask LocalCluster
when dask is installed); slow: the CLI end to end on 10-run sweeps, the humanoid under
MonteCarloSimulation and with model errors, the 200-run push sweeps (humanoid, PIP with
and without step adjustment)."""

import dataclasses
import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from dcm_drake.cli import main
from dcm_drake.errors import InvalidInputError
from dcm_drake.experiments import sweeps
from dcm_drake.formats import strict_json
from dcm_drake.runtime import monte_carlo as mc


def _outcomes(results):
    return [(r["index"], r["seed"], r["params"], {k: v for k, v in r["outcome"].items()}) for r in results]


# ---- seeds, sampling, tables ---------------------------------------------------------------
def test_seeds_are_the_random_generator_draws():
    from pydrake.common import RandomGenerator

    g = RandomGenerator(7)
    assert mc.run_seeds(7, 5) == [g() for _ in range(5)]
    assert mc.run_seeds(7, 3) == mc.run_seeds(7, 5)[:3]
    with pytest.raises(InvalidInputError, match="seed"):
        mc.run_monte_carlo(sweeps.ReducedModelErrorSweep(), 1, 2 ** 32)


@pytest.mark.parametrize("kw, field", [(dict(backend="mpi"), "backend"), (dict(jobs=0), "jobs"),
                                       (dict(runs=0), "runs"), (dict(scheduler="tcp://h:1"), "scheduler")])
def test_runner_options_are_checked(kw, field):
    args = dict(backend="drake", jobs=1, scheduler=None, runs=1) | kw
    with pytest.raises(InvalidInputError) as e:
        mc.check_runner_options(**args)
    assert e.value.field == field


@given(st.floats(0, 50), st.floats(0, 100), st.lists(st.tuples(st.floats(0, 5), st.floats(0.01, 1)), min_size=1,
                                                     max_size=4), st.integers(0, 2 ** 32 - 1))
def test_push_samples_lie_in_their_ranges(lo, width, windows, seed):
    windows = [(t0, t0 + d) for t0, d in windows]
    p = sweeps.sample_push(np.random.default_rng(seed), (lo, lo + width), windows)
    assert lo <= p["impulse_Ns"] <= lo + width
    assert 0.0 <= p["direction_deg"] < 360.0
    assert any(t0 <= p["time_s"] <= t1 for t0, t1 in windows)


def test_sectors_are_centred_on_the_axes():
    assert [sweeps.sector_of(d, 8) for d in (0, 22.4, 22.6, 90, 180, 270, 337.4, 337.6, 359.9, -10)] == \
        [0, 0, 1, 2, 4, 6, 7, 0, 0, 0]
    assert sweeps.sector_names(8)[2] == "left" and sweeps.sector_names(8)[6] == "right"


def test_wilson_interval_and_threshold():
    lo, hi = sweeps.wilson_interval(10, 10)
    assert hi == 1.0 and 0.69 < lo < 0.73  # 10 of 10: [0.722, 1]
    assert sweeps.wilson_interval(0, 0) is None
    t = sweeps.best_threshold([0.5, 0.8, 0.9, 1.1, 1.5], [False, False, False, True, True])
    assert t == {"threshold": 1.0, "misclassified": 0, "n": 5, "one_sided": False}
    every = sweeps.best_threshold([0.2, 0.4, 0.3], [True, True, True])
    assert every["one_sided"] and every["misclassified"] == 0


@pytest.mark.parametrize("d_m", [-0.3, 0.0, 0.3])
def test_growth_rate_closed_form_is_that_of_the_linearized_reduced_loop(d_m):
    """The closed-form growth rate (mass error and force lag together, or the mass error
    alone) against the largest real part of the eigenvalues of Drake's Linearize of the
    reduced loop built with both errors; the Routh-Hurwitz boundary k_f,crit,stab does not
    move with d_m."""
    from dcm_drake.core import robustness as closed
    from dcm_drake.experiments import robustness as exp

    b, k = exp.B, 4.0
    kc = closed.kf_crit_stab(k, b)
    for kf in (0.5 * kc, 0.999 * kc, 1.001 * kc, 1.5 * kc, 10.0, None):
        measured = exp.max_real_part(exp.linearize_loop(k, k_f=kf, d_m=d_m).eigenvalues)
        assert sweeps.growth_rate_closed_form(k, b, kf, d_m) == pytest.approx(measured, abs=1e-8), kf
    assert sweeps.growth_rate_closed_form(k, b, 0.999 * kc, d_m) > 0 > sweeps.growth_rate_closed_form(
        k, b, 1.001 * kc, d_m)


def test_scenario_fields_are_validated():
    with pytest.raises(InvalidInputError, match="push_steps"):
        sweeps.HumanoidPushSweep(push_steps=(9,))
    with pytest.raises(InvalidInputError, match="impulse_range"):
        sweeps.PipPushSweep(impulse_range=(5.0, 1.0))
    with pytest.raises(InvalidInputError, match="window"):
        sweeps.ReducedModelErrorSweep(horizon=4.0, window=3.0)
    with pytest.raises(InvalidInputError, match="model"):
        sweeps.sweep_scenarios("pushes", "reduced")


def test_controller_mass_estimate_is_applied():
    """WalkSettings.mass_estimate_error d_m: the built controller's desired external force
    (36) scales by (1 + d_m); the plant (the true robot) is unchanged."""
    from dcm_drake.builders.humanoid_walk import build_humanoid_walk

    scenario = sweeps.HumanoidModelErrorSweep()
    forces, masses = [], []
    for d_m in (0.0, -0.2):
        walk = build_humanoid_walk(scenario.plan(), None, scenario.settings(mass_estimate_error=d_m))
        controller = walk.systems["controller"]
        context = controller.CreateDefaultContext()
        for name, value in (("com_position", [0.0, 0.0, walk.delta_z_vrp]), ("com_velocity", [0.1, 0.0, 0.0]),
                            ("dcm_desired", [0.05, 0.02, walk.delta_z_vrp]),
                            ("dcm_velocity_desired", [0.0, 0.0, 0.0])):
            controller.GetInputPort(name).FixValue(context, value)
        forces.append(np.array(controller.GetOutputPort("force_external_desired").Eval(context)))
        masses.append(walk.plant.CalcTotalMass(walk.plant.CreateDefaultContext()))
    np.testing.assert_allclose(forces[1], 0.8 * forces[0], rtol=1e-12)
    assert masses[0] == masses[1]


# ---- the backends agree; 10-run sweeps end to end ------------------------------------------
def test_pip_push_sweep_runs_the_same_on_every_backend(tmp_path):
    """10 PIP pushes (no step adjustment: cheap) on serial, drake (1 and 2 processes) and, when
    installed, a dask LocalCluster: identical runs."""
    scenario = sweeps.PipPushSweep(step_adjustment=False, impulse_range=(0.0, 30.0), n_bins=3)
    serial = mc.run_monte_carlo(scenario, 10, 3, backend="serial")
    assert [r["seed"] for r in serial] == mc.run_seeds(3, 10)
    runs = {"drake": mc.run_monte_carlo(scenario, 10, 3, backend="drake"),
            "drake x2": mc.run_monte_carlo(scenario, 10, 3, backend="drake", jobs=2)}
    if mc.dask_available():
        runs["dask"] = mc.run_monte_carlo(scenario, 10, 3, backend="dask", jobs=2)
    for name, results in runs.items():
        assert _outcomes(results) == _outcomes(serial), name
    # without step adjustment the point-foot PIP has no way to recover from a push
    assert not any(r["outcome"]["success"] for r in serial if r["params"]["impulse_Ns"] > 5.0)
    assert all(0.0 < r["outcome"]["time_to_failure_after_push"] < 2.0 for r in serial if not r["outcome"]["success"])


@pytest.mark.skipif(not mc.dask_available(), reason="dask / distributed not installed (the 'cluster' extra)")
def test_cli_sweep_on_a_dask_local_cluster(tmp_path, capsys):
    assert main(["sweep", "pushes", "--model", "pip", "--step-adjustment", "off", "--runs", "4", "--backend",
                 "dask", "--jobs", "2", "--seed", "5", "--out", str(tmp_path), "--quiet"]) == 0
    sweep = strict_json.loads((tmp_path / "sweep.json").read_text())
    assert sweep["backend"] == "dask" and len(sweep["variants"]["pip_without_step_adjustment"]["runs"]) == 4


@pytest.mark.slow
def test_cli_push_sweep_end_to_end(tmp_path, capsys):
    """``dcm-walk sweep pushes --model pip`` with 10 runs per variant: sweep.json (every run's
    seed, parameters, outcome; the rate tables) and the PNG; the same seeds for both variants."""
    assert main(["sweep", "pushes", "--model", "pip", "--runs", "10", "--seed", "11", "--out", str(tmp_path),
                 "--quiet"]) == 0
    text = capsys.readouterr().out
    assert "pip_with_step_adjustment" in text and "pip_without_step_adjustment" in text and "sweep.png" in text
    sweep = strict_json.loads((tmp_path / "sweep.json").read_text())
    assert (tmp_path / "sweep.png").stat().st_size > 20_000
    with_, without = (sweep["variants"][k] for k in ("pip_with_step_adjustment", "pip_without_step_adjustment"))
    for v in (with_, without):
        assert len(v["runs"]) == 10
        assert [(r["index"], r["seed"]) for r in v["runs"]] == list(enumerate(mc.run_seeds(11, 10)))
        for r in v["runs"]:
            assert isinstance(r["outcome"]["success"], bool)
            assert {"impulse_Ns", "direction_deg", "time_s"} == set(r["params"])
            assert 0.5 <= r["params"]["time_s"] <= 1.0  # the single support of step 2
        rates = v["rates"]
        assert sum(row["n"] for row in rates["by_impulse"]) == 10 == sum(row["n"] for row in rates["by_sector"])
        assert rates["overall"]["successes"] == sum(r["outcome"]["success"] for r in v["runs"])
    assert [r["params"] for r in with_["runs"]] == [r["params"] for r in without["runs"]]
    # step adjustment survives every push the walk without it survives
    for a, b in zip(with_["runs"], without["runs"]):
        assert a["outcome"]["success"] or not b["outcome"]["success"]
    # a run replays from the file
    run = without["runs"][4]
    replay = sweeps.scenario_from_sweep(without).run(run["seed"])
    assert replay["params"] == run["params"] and replay["outcome"] == run["outcome"]


@pytest.mark.slow
def test_cli_model_error_sweep_end_to_end(tmp_path, capsys):
    """The reduced loop, 10 runs: the measured stability matches (46) in every run and the
    measured growth rates the closed form."""
    assert main(["sweep", "model-error", "--model", "reduced", "--runs", "10", "--out", str(tmp_path),
                 "--quiet"]) == 0
    sweep = strict_json.loads((tmp_path / "sweep.json").read_text())
    v = sweep["variants"]["reduced"]
    assert (tmp_path / "sweep.png").is_file()
    for r in v["runs"]:
        o, p = r["outcome"], r["params"]
        assert -0.3 <= p["d_m"] <= 0.3 and np.linalg.norm(p["com_offset_m"]) <= 0.03 + 1e-12
        assert 0.5 <= p["k_f_ratio"] <= 2.0
        assert o["stable_measured"] == o["stable_analytic"]
        # the envelope's rate carries the other modes' transients: within 0.024 1/s on 100 runs
        # (ReducedModelErrorSweep); a 5 % change of k_f near the boundary moves it by 0.04 1/s
        assert o["growth_rate_measured"] == pytest.approx(o["growth_rate_analytic"], abs=0.03)
        if o["growth_rate_analytic"] < -0.3:  # decayed by e^-6 in 20 s: xi -> xi_d - delta_x (40)
            assert o["distance_to_equilibrium_end"] < 1e-3
    b = v["rates"]["boundary"]
    assert b["measured_vs_analytic_stability_agree"] == 10
    assert b["empirical_k_f_ratio"]["misclassified"] == 0


@pytest.mark.slow
def test_humanoid_push_runs_the_same_through_monte_carlo_simulation():
    """The humanoid's own simulators under MonteCarloSimulation: a 55-60 N s push diverges
    and the run ends early; replayed serially with its seed it gives the same outcome; no
    push settles."""
    hard = sweeps.HumanoidPushSweep(impulse_range=(55.0, 60.0))
    [drake] = mc.run_monte_carlo(hard, 1, 2, backend="drake")
    serial = mc.run_scenario(hard, drake["seed"])
    assert drake["params"] == serial["params"] and drake["outcome"] == serial["outcome"]
    assert not drake["outcome"]["success"] and drake["outcome"]["end"] in ("diverged", "fell")
    assert drake["simulated_s"] < hard.final_time
    [calm] = mc.run_monte_carlo(sweeps.HumanoidPushSweep(impulse_range=(0.0, 0.0)), 1, 2, backend="drake")
    assert calm["outcome"]["success"] and calm["outcome"]["end"] == "settled"


# ---- CLI input errors ----------------------------------------------------------------------
@pytest.mark.parametrize("argv, option", [
    (["pushes", "--model", "reduced"], "--model"),
    (["model-error", "--model", "pip"], "--model"),
    (["model-error", "--step-adjustment", "on"], "--step-adjustment"),
    (["pushes", "--runs", "0"], "--runs"),
    (["pushes", "--runs", "100001"], "--runs"),
    (["pushes", "--jobs", "0"], "--jobs"),
    (["pushes", "--seed", "-1"], "--seed"),
    (["pushes", "--seed", str(2 ** 32)], "--seed"),
    (["pushes", "--scheduler", "tcp://host:8786"], "--scheduler"),
    (["pushes", "--backend", "dask", "--scheduler", "not an address"], "--scheduler"),
])
def test_cli_sweep_bad_input_exits_2_naming_the_option(argv, option, capsys, monkeypatch):
    monkeypatch.setattr(mc, "dask_available", lambda: True)
    assert main(["sweep", *argv]) == 2
    err = capsys.readouterr().err
    assert option in err and ("must" in err or "is only" in err), err


def test_cli_sweep_dask_missing_exits_2(capsys, monkeypatch):
    monkeypatch.setattr(mc, "dask_available", lambda: False)
    assert main(["sweep", "pushes", "--backend", "dask"]) == 2
    assert "--backend" in capsys.readouterr().err


def test_cli_sweep_help_documents_every_option(capsys):
    assert main(["sweep", "--help"]) == 0
    text = capsys.readouterr().out
    for option in ("--model", "--step-adjustment", "--runs", "--seed", "--backend", "--jobs", "--scheduler",
                   "--out", "--quiet", "--debug"):
        assert option in text


# ---- slow: the 200-run push sweeps ---------------------------------------------------------
def _check_push_sweep(sweep, label, runs):
    v = sweep["variants"][label]
    assert len(v["runs"]) == runs
    rows = v["rates"]["by_impulse"]
    assert all(row["n"] > 0 for row in rows)
    return v, [row["rate"] for row in rows]


# The README's humanoid push sweep is ``dcm-walk sweep pushes`` (seed 0, 200 runs; run i's
# seed the i-th draw of RandomGenerator(0)). Its 200 runs with and without step adjustment
# take about 25 CPU-minutes, too long for the suite, so the tests below replay parts of it:
# a random sample (the first runs) without adjustment, and with adjustment the runs the
# README names (the failures) and the hardest of those it says recover.
PUSH_SEED, PUSH_RUNS = 0, 200
PUSH_SAMPLE = 30  # the first 30 runs
PUSH_SAMPLE_RECOVERED = 21  # of them without step adjustment (measured on layout-v1)
# The runs that fail with step adjustment (README: 4 to the left 9-51 ms after liftoff,
# 32.4-35.1 N s; 3 to the right, 248-272 deg, in the last 0.09 s of the single support,
# 31.6-35.9 N s); found from the runs' parameters, which are drawn without simulating.
FAILING_WITH_ADJUSTMENT = {8: "left", 88: "left", 90: "left", 132: "left", 19: "right", 165: "right", 195: "right"}


def wilson(k: int, n: int, z: float = 1.959964) -> tuple[float, float]:
    """The Wilson score interval, written out here (not the code's)."""
    p, q = k / n, z * z / n
    centre, half = (p + q / 2) / (1 + q), z * math.sqrt(p * (1 - p) / n + q / (4 * n)) / (1 + q)
    return centre - half, centre + half


def test_wilson_interval_matches_the_readme_and_the_code():
    lo, hi = wilson(127, 200)  # README: 63.5 %, Wilson 95 % 56.6-69.9 %
    assert (round(100 * lo, 1), round(100 * hi, 1)) == (56.6, 69.9)
    lo, hi = wilson(193, 200)  # 96.5 %, 93.0-98.3 %
    assert (round(100 * lo, 1), round(100 * hi, 1)) == (93.0, 98.3)
    assert sweeps.wilson_interval(21, 30) == pytest.approx(wilson(21, 30), abs=1e-5)  # z = 1.96 there
    lo, hi = wilson(7, 10)  # README, MuJoCo: 7 of the first 10 pushes on each engine, 39.7-89.2 %
    assert (round(100 * lo, 1), round(100 * hi, 1)) == (39.7, 89.2)


@pytest.fixture(scope="module")
def push_sweep():
    """The humanoid push sweep's scenarios, seeds and (cheap: no simulation) parameters."""
    seeds = mc.run_seeds(PUSH_SEED, PUSH_RUNS)
    with_ = sweeps.HumanoidPushSweep(step_adjustment=True)
    return {"plain": sweeps.HumanoidPushSweep(), "adjusting": with_, "seeds": seeds,
            "params": [with_.sample(s) for s in seeds]}


def test_push_sweep_parameters_are_those_the_readme_counts(push_sweep):
    """152 of the 200 pushes are at most 30 N s; the same parameters with and without step
    adjustment (the same seeds)."""
    params, plain = push_sweep["params"], push_sweep["plain"]
    assert sum(p["impulse_Ns"] <= 30.0 for p in params) == 152
    assert all(plain.sample(s) == p for s, p in zip(push_sweep["seeds"], params))


@pytest.mark.slow
def test_humanoid_push_sweep_sample_without_step_adjustment(push_sweep):
    """The first 30 runs of the sweep, without step adjustment, through MonteCarloSimulation:
    21 of 30 recover (70 %, Wilson 95 % 52.1-83.3 %; the earlier 200-run figure 63.5 % lies
    inside); every push up to 15 N s recovers, none above 35 N s. About 90 CPU-s."""
    runs = mc.run_monte_carlo(push_sweep["plain"], PUSH_SAMPLE, PUSH_SEED, backend="drake")
    assert [r["seed"] for r in runs] == push_sweep["seeds"][:PUSH_SAMPLE]
    ok = [r["outcome"]["success"] for r in runs]
    impulse = [r["params"]["impulse_Ns"] for r in runs]
    assert sum(ok) == PUSH_SAMPLE_RECOVERED, [(round(i, 1), o) for i, o in zip(impulse, ok)]
    assert all(o for o, i in zip(ok, impulse) if i <= 15.0)
    assert not any(o for o, i in zip(ok, impulse) if i > 35.0)
    lo, hi = wilson(sum(ok), PUSH_SAMPLE)
    assert lo < 127 / 200 < hi
    table = sweeps.rates(runs, push_sweep["plain"])
    assert table["overall"]["successes"] == PUSH_SAMPLE_RECOVERED and table["overall"]["n"] == PUSH_SAMPLE
    assert all(r["outcome"]["end"] in ("fell", "diverged", "end") for r in runs if not r["outcome"]["success"])


@pytest.mark.slow
def test_humanoid_push_sweep_failures_with_step_adjustment_are_where_the_readme_says(push_sweep):
    """The 7 runs the README describes fail with step adjustment, and lie where it says:
    above 30 N s; to the left (towards the stance foot, the left foot stands in step 1's
    single support) 9-51 ms after liftoff; to the right (248-272 deg) in the last 0.09 s."""
    scenario, seeds = push_sweep["adjusting"], push_sweep["seeds"]
    (t0, t1), = scenario.push_windows()  # the single support of step 1
    for i, where in FAILING_WITH_ADJUSTMENT.items():
        r = mc.run_scenario(scenario, seeds[i])
        p, o = r["params"], r["outcome"]
        assert not o["success"] and o["end"] in ("fell", "diverged"), (i, o)
        assert 30.0 < p["impulse_Ns"] < 36.0, i
        if where == "left":
            assert sweeps.sector_names(8)[sweeps.sector_of(p["direction_deg"], 8)] == "left", i
            assert 0.009 <= p["time_s"] - t0 <= 0.052 and 32.3 <= p["impulse_Ns"] <= 35.1, i
        else:
            assert 247.5 <= p["direction_deg"] <= 272.0 and t1 - p["time_s"] <= 0.09, i
            assert 31.6 <= p["impulse_Ns"] <= 35.95, i


@pytest.mark.slow
def test_humanoid_push_sweep_hardest_pushes_up_to_30_Ns_recover_with_step_adjustment(push_sweep):
    """All 12 pushes of 27.5-30 N s among the 200 (the hardest of the 152 the README says
    all recover) recover with step adjustment, every direction and time; the soles stay
    apart (README: smallest distance 1.5 cm over all runs). 12 of 12: Wilson 95 % lower
    bound 75.8 % for that band."""
    scenario, seeds, params = push_sweep["adjusting"], push_sweep["seeds"], push_sweep["params"]
    band = [i for i, p in enumerate(params) if 27.5 <= p["impulse_Ns"] <= 30.0]
    assert len(band) == 12
    distances = []
    for i in band:
        o = mc.run_scenario(scenario, seeds[i])["outcome"]
        assert o["success"] and not o["fell"] and o["qp_failures"] == 0, (i, params[i], o)
        distances.append(o["min_foot_distance"])
    assert min(distances) >= 0.015 - 0.0005, distances  # README: 1.5 cm, to its printed digit


@pytest.mark.slow
def test_humanoid_push_on_sensors_fails_where_it_fails_on_the_true_state(push_sweep):
    """README, "Sensing": of the first 10 pushes with step adjustment, the one that fails on
    the true state (run 8: 33.9 N s to the left 0.73 s after the start) fails on !Typical
    sensors with the estimator in the loop too, and the hardest one that recovers (run 1,
    33.2 N s) recovers on sensors too. The other 8 runs are not replayed (12.7 CPU-s each)."""
    from dcm_drake.core.sensing import typical_sensors

    sensed = sweeps.HumanoidPushSweep(step_adjustment=True, sensors=typical_sensors(), estimator="kinematic_imu")
    seeds, params = push_sweep["seeds"], push_sweep["params"]
    assert round(params[8]["impulse_Ns"], 1) == 33.9 and round(params[8]["time_s"], 2) == 0.73
    assert sweeps.sector_names(8)[sweeps.sector_of(params[8]["direction_deg"], 8)] == "left"
    assert max(p["impulse_Ns"] for i, p in enumerate(params[:10]) if i != 8) == params[1]["impulse_Ns"]
    failed = mc.run_scenario(sensed, seeds[8])["outcome"]
    assert not failed["success"] and failed["end"] in ("fell", "diverged"), failed
    recovered = mc.run_scenario(sensed, seeds[1])["outcome"]
    assert recovered["success"] and recovered["qp_failures"] == 0, recovered


# The README's model-error sweep is ``dcm-walk sweep model-error`` (seed 0, 100 runs per
# variant, about 30 CPU-minutes); the tests replay its first runs.
MODEL_ERROR_SAMPLE_WALKING, MODEL_ERROR_SAMPLE_STANDING = 4, 2


@pytest.mark.slow
def test_humanoid_model_error_sample_walking():
    """The first 4 walking runs, through MonteCarloSimulation (the default backend): a run
    walks only with k_f > 4.0 k_f,crit,stab, and then iff d_m > -0.18 (README; the 100-run
    sweep has 2 of 38 fast-lag runs on the other side of the d_m boundary; this sample has
    none). Each run's seed is the generator's next draw and its result the serial one (the
    force lag was a Drake LinearSystem, which draws from the generator in SetRandomContext:
    from the second run on the seeds shifted and the drake backend refused the sweep)."""
    sweep = sweeps.HumanoidModelErrorSweep()
    runs = mc.run_monte_carlo(sweep, MODEL_ERROR_SAMPLE_WALKING, 0, backend="drake")
    assert [r["seed"] for r in runs] == mc.run_seeds(0, MODEL_ERROR_SAMPLE_WALKING)
    serial = mc.run_scenario(sweep, runs[1]["seed"])  # the first run whose seed the lag shifted
    assert serial["params"] == runs[1]["params"] and serial["outcome"] == runs[1]["outcome"]
    rows = [(r["params"]["k_f_ratio"], r["params"]["d_m"], r["outcome"]["success"]) for r in runs]
    print("WALKING", [(round(k, 2), round(d, 3), ok) for k, d, ok in rows])
    assert all(k > 4.0 for k, _, ok in rows if ok), rows
    assert all(ok == (d > -0.18) for k, d, ok in rows if k > 4.0), rows
    assert any(ok for *_, ok in rows) and not all(ok for *_, ok in rows)


@pytest.mark.slow
def test_humanoid_model_error_sample_standing():
    """The first 2 standing runs (the default backend, its seeds the generator's draws): the measured stability is (46)'s (README: 98 of 100 runs
    agree, every run with k_f < k_f,crit,stab unstable), and where the growth rate is
    resolved it is the reduced loop's closed form within 0.06 1/s (README: median 0.021 1/s
    over 26 runs)."""
    runs = mc.run_monte_carlo(sweeps.HumanoidStandingModelErrorSweep(), MODEL_ERROR_SAMPLE_STANDING, 0,
                              backend="drake")
    assert [r["seed"] for r in runs] == mc.run_seeds(0, MODEL_ERROR_SAMPLE_STANDING)
    rows = [(r["params"]["k_f_ratio"], r["params"]["d_m"], r["outcome"]) for r in runs]
    print("STANDING", [(round(k, 2), round(d, 3), o["stable_measured"], o["stable_analytic"],
                        o["growth_rate_resolved"], o["growth_rate_measured"], o["growth_rate_analytic"]) for k, d, o in rows])
    for k, d, o in rows:
        assert o["stable_measured"] == o["stable_analytic"] == (k > 1.0), (k, d)
        if o["growth_rate_resolved"]:
            assert o["growth_rate_measured"] == pytest.approx(o["growth_rate_analytic"], abs=0.06), (k, d)


@pytest.mark.slow
def test_pip_push_sweeps_200_with_and_without_step_adjustment(tmp_path):
    """200 pushes on the PIP, the same 200 with and without step adjustment (about 2.5 CPU-minutes):
    the README's 56.5 % (113 of 200) and 0 % recover. Each run is a pure function of its seed,
    so the counts are exact, not a rate within a band."""
    sweep = sweeps.run_sweep("pushes", "pip", 200, 0, backend="drake")
    sweeps.write_sweep(sweep, tmp_path)
    with_, rate = _check_push_sweep(sweep, "pip_with_step_adjustment", 200)
    without, rate_without = _check_push_sweep(sweep, "pip_without_step_adjustment", 200)
    assert np.mean(rate[:4]) >= 0.9  # up to 80 N s (1.3 m/s) step adjustment recovers (nearly) always
    assert np.mean(rate[-3:]) <= 0.2  # beyond 260 N s the steps would exceed the leg length
    assert sum(r["outcome"]["success"] for r in with_["runs"]) == 113  # README: 56.5 %
    # without adjustment the point feet cannot recover from any of these pushes (README: 0 %)
    assert sum(r["outcome"]["success"] for r in without["runs"]) == 0
    for a, b in zip(with_["runs"], without["runs"]):
        assert a["params"] == b["params"]
        assert a["outcome"]["success"] or not b["outcome"]["success"]


@pytest.mark.slow
def test_humanoid_mass_estimate_error():
    """Mass estimate error on the humanoid: over-estimated by 20-30 % it walks, its vertical
    DCM error near the prediction d_m g b / ((1 + d_m) k_xi); under-estimated by 25-30 %
    the gravity compensation is 30 cm short and the walk fails."""
    mass_only = {"com_offset_max": 0.0, "k_f_ratio_range": None}
    heavy = mc.run_monte_carlo(sweeps.HumanoidModelErrorSweep(d_m_range=(0.2, 0.3), **mass_only), 2, 0)
    for r in heavy:
        o = r["outcome"]
        assert o["success"] and o["steps_completed"] == 3
        # ~0.15 m predicted; the rest of the walk's transient after 0.8 s of standing is a few mm
        # (measured 0.5 and 3.4 mm)
        assert o["dcm_error_z_end"] == pytest.approx(o["predicted_dcm_error_z"], abs=6e-3)
    [light] = mc.run_monte_carlo(sweeps.HumanoidModelErrorSweep(d_m_range=(-0.3, -0.25), **mass_only), 1, 0)
    assert not light["outcome"]["success"] and light["outcome"]["end"] in ("fell", "diverged")


def test_humanoid_model_error_sample_draws_the_three_errors():
    """The humanoid sweep draws d_m, a CoM offset and k_f / k_f,crit,stab within their ranges,
    k_f from (46) with the walk's b; k_f_ratio_range None draws no lag."""
    from dcm_drake.builders.humanoid_walk import build_humanoid_walk

    scenario = sweeps.HumanoidModelErrorSweep()
    # b is the time constant of the robot as it is simulated: its CoM height above the feet
    # in the simulated plant's initial state (the controller's model is a second plant)
    walk = build_humanoid_walk(scenario.plan(), None, scenario.settings(force_lag_k_f=5.0))
    context = walk.plant.CreateDefaultContext()
    com = walk.plant.CalcCenterOfMassPositionInWorld(context, [walk.model.instance])
    feet = 0.5 * (walk.plan.initial_left.position + walk.plan.initial_right.position)
    assert scenario.b == pytest.approx(math.sqrt((com[2] - feet[2]) / walk.settings.g), rel=1e-12)
    assert 0.28 < scenario.b < 0.30
    # k_f,crit,stab: where Drake's linearization of the reduced loop with this b and k_xi
    # (gravity g, so delta_z_vrp = b^2 g) turns unstable
    from dcm_drake.experiments import robustness as exp

    dz = scenario.b ** 2 * walk.settings.g
    for ratio, unstable in ((1 - 1e-6, True), (1 + 1e-6, False)):
        lin = exp.linearize_loop(scenario.k_xi, k_f=ratio * scenario.k_f_crit, delta_z_vrp=dz, g=walk.settings.g)
        assert (exp.max_real_part(lin.eigenvalues) > 0) is unstable, ratio
    draws = [scenario.sample(seed) for seed in range(200)]
    offsets = np.array([np.linalg.norm(p["com_offset_m"]) for p in draws])
    ratios = np.array([p["k_f_ratio"] for p in draws])
    assert offsets.max() <= scenario.com_offset_max and offsets.max() > 0.9 * scenario.com_offset_max
    assert all(scenario.d_m_range[0] <= p["d_m"] <= scenario.d_m_range[1] for p in draws)
    assert ratios.min() >= 0.5 and ratios.max() <= 20.0 and np.mean(ratios < 1.0) > 0.05
    # every draw's k_f is its ratio times the one boundary checked above
    assert np.ptp([p["k_f"] / p["k_f_ratio"] for p in draws]) < 1e-12 * scenario.k_f_crit
    no_lag = sweeps.HumanoidModelErrorSweep(k_f_ratio_range=None).sample(3)
    assert no_lag["k_f"] is None and no_lag["k_f_ratio"] is None
    with pytest.raises(InvalidInputError, match="com_offset_max"):
        sweeps.HumanoidModelErrorSweep(com_offset_max=-0.01)


@pytest.mark.slow
def test_humanoid_com_offset_and_force_lag():
    """A CoM measurement offset delta_x (37) moves the humanoid's true DCM by -delta_x at rest
    (40); a force lag (44) below k_f,crit,stab (46) makes the walk fail, a fast one (20 k_f,crit)
    leaves it walking with the same stationary error."""
    scenario = sweeps.HumanoidModelErrorSweep()
    delta = [0.02, -0.02, 0.01]
    offset = scenario.run_params({"d_m": 0.0, "com_offset_m": delta, "k_f": None, "k_f_ratio": None})["outcome"]
    assert offset["success"] and offset["steps_completed"] == 3
    np.testing.assert_allclose(offset["dcm_error_end_vector"], -np.array(delta), atol=1e-3)  # measured 0.2 mm
    k_f_crit = scenario.k_f_crit
    slow = scenario.run_params({"d_m": 0.0, "com_offset_m": [0.0, 0.0, 0.0], "k_f": 0.8 * k_f_crit,
                                "k_f_ratio": 0.8})["outcome"]
    assert not slow["success"] and slow["end"] in ("fell", "diverged")
    fast = scenario.run_params({"d_m": 0.1, "com_offset_m": delta, "k_f": 20.0 * k_f_crit,
                                "k_f_ratio": 20.0})["outcome"]
    assert fast["success"] and fast["steps_completed"] == 3
    assert fast["stationary_error_difference"] < 3e-3  # measured 1.7 mm (the lag's and the mass error's transients)


@pytest.mark.slow
def test_humanoid_standing_force_lag_matches_eq46():
    """The standing humanoid with a force lag (44): just below k_f,crit,stab (46) its DCM error
    grows, just above it decays, each at the closed-form growth rate of the reduced loop
    (within 0.03 1/s; the whole-body plant, the QP and the 1 kHz tick are in the loop)."""
    scenario = sweeps.HumanoidStandingModelErrorSweep()
    assert [s.label for s in sweeps.sweep_scenarios("model-error", "humanoid")] == ["humanoid", "humanoid_standing"]
    k_f_crit = scenario.k_f_crit
    for ratio, stable in ((0.8, False), (1.3, True)):
        o = scenario.run_params({"d_m": 0.05, "com_offset_m": [0.02, 0.0, 0.01], "k_f": ratio * k_f_crit,
                                 "k_f_ratio": ratio})["outcome"]
        assert o["stable_analytic"] is stable and o["success"] is stable, ratio
        assert o["growth_rate_resolved"], ratio
        assert (o["growth_rate_analytic"] > 0) is not stable
        # measured 0.168 vs 0.145 and -0.251 vs -0.231 1/s: the whole-body loop (QP task dynamics,
        # 1 kHz tick) is not the point mass of (45); the reduced sweep agrees to 0.024 1/s
        assert o["growth_rate_measured"] == pytest.approx(o["growth_rate_analytic"], abs=0.03), ratio


@dataclasses.dataclass(frozen=True)
class _RaisingReducedSweep(sweeps.ReducedModelErrorSweep):
    """The reduced sweep with runs that raise: while built, while simulated, while evaluated."""

    raise_in_prepare: int = -1
    raise_in_simulation: int = -1
    raise_in_finish: int = -1

    def prepare(self, seed):
        if seed == self.raise_in_prepare:
            raise RuntimeError("cannot build this run")
        prepared = super().prepare(seed)
        if seed == self.raise_in_simulation:
            def monitor(context):
                if context.get_time() > 0.3:
                    raise RuntimeError("blew up at 0.3 s")
                from pydrake.systems.framework import EventStatus
                return EventStatus.DidNothing()
            prepared.simulator.set_monitor(monitor)
        if seed == self.raise_in_finish:
            return mc.PreparedRun(prepared.simulator, lambda context: 1 / 0)
        return prepared

    def run(self, seed):
        prepared = self.prepare(seed)
        prepared.simulator.AdvanceTo(self.final_time)
        return prepared.finish(prepared.simulator.get_context())


def test_a_run_that_raises_does_not_end_the_sweep():
    """On every backend a run that raises while it is built, simulated or evaluated is
    recorded as an error (its parameters kept), the other runs are those of the sweep without
    it, and the rate tables leave it out and list it."""
    seeds = mc.run_seeds(3, 6)
    plain = sweeps.ReducedModelErrorSweep(horizon=2.0, window=0.5)
    raising = _RaisingReducedSweep(horizon=2.0, window=0.5, raise_in_prepare=seeds[1],
                                   raise_in_simulation=seeds[3], raise_in_finish=seeds[4])
    reference = mc.run_monte_carlo(plain, 6, 3, backend="serial")
    for backend in ("drake", "serial"):
        runs = mc.run_monte_carlo(raising, 6, 3, backend=backend)
        assert [r["seed"] for r in runs] == seeds, backend
        errors = [r["index"] for r in runs if mc.is_error(r)]
        assert errors == [1, 3, 4], backend
        assert "blew up at 0.3 s" in runs[3]["outcome"]["error"] and "ZeroDivisionError" in runs[4]["outcome"]["error"]
        assert runs[1]["params"] == plain.sample(seeds[1])
        for i in (0, 2, 5):
            assert runs[i]["outcome"] == reference[i]["outcome"], (backend, i)
        table = sweeps.rates(runs, raising)
        assert table["overall"]["n"] == 3 and [e["index"] for e in table["errors"]] == [1, 3, 4]
