"""dcm-walk: help texts, exit codes 0/1/2, one-line errors for bad input, the files a run
writes. Humanoid walks here are a fraction of a second of simulated time."""

import csv
import os
import signal
import subprocess
import sys
import tomllib
from pathlib import Path

import numpy as np
import pytest

from dcm_drake.cli import experiments as cli_experiments
from dcm_drake.cli import main
from dcm_drake.cli import walk as cli_walk
from dcm_drake.cli.main import build_parser
from dcm_drake.cli.walk import walk_csv_columns
from dcm_drake.formats import strict_json

REPO = Path(__file__).resolve().parent.parent
COMMANDS = ("walk", "pip", "fig9", "robustness", "bench")
SHORT = ["--duration", "0.3", "--quiet"]


def run(capsys, *argv):
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def test_the_entry_point_is_declared():
    project = tomllib.loads((REPO / "pyproject.toml").read_text())
    assert project["project"]["scripts"]["dcm-walk"] == "dcm_drake.cli:main"
    assert "scenarios/*.yaml" in project["tool"]["setuptools"]["package-data"]["dcm_drake"]


def test_top_level_help_lists_the_commands(capsys):
    code, out, _ = run(capsys, "--help")
    assert code == 0
    for command in COMMANDS:
        assert command in out
    code, out, err = run(capsys)
    assert code == 2 and len(err.strip().splitlines()) == 1


@pytest.mark.parametrize("command", COMMANDS)
def test_every_subcommand_help_documents_every_option(command, capsys):
    code, out, _ = run(capsys, command, "--help")
    assert code == 0
    parser = build_parser()
    sub = next(a for a in parser._actions if a.dest == "command").choices[command]
    options = [s for action in sub._actions for s in action.option_strings]
    assert len(options) > 3
    for action in sub._actions:
        for option in action.option_strings:
            assert option in out, f"{command} --help does not list {option}"
        if action.option_strings and action.dest != "help":
            assert action.help, f"{command} {action.option_strings} has no help text"
    if command == "walk":
        for option in ("--scenario", "--generator", "--record", "--meshcat", "--plots", "--log", "--duration",
                       "--seed", "--quiet"):
            assert option in out


def _one_line_error(err: str) -> str:
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    assert "Traceback" not in err
    return lines[0]


BAD_FILES = {
    "unknown_key": ("controller:\n  kxi: 3\n", "controller.kxi", "unknown key"),
    "wrong_type": ("controller:\n  k_xi: fast\n", "controller.k_xi", "must be a number"),
    "nan": ("timing:\n  t_step: .nan\n", "timing.t_step", "finite"),
    "negative_duration": ("simulation:\n  duration: -2.0\n", "simulation.duration", "> 0"),
    "mu": ("simulation:\n  mu: 3\n", "simulation.mu", "(0, 2]"),
    "push_after_the_run": ("simulation:\n  duration: 1.0\nperturbations:\n  pushes:\n"
                           "    - {t_start: 2.0, duration: 0.1, force: [0, 50, 0]}\n",
                           "perturbations.pushes[0].t_start", "within the run"),
    "zero_gain": ("gains:\n  pelvis_kp: 0\n", "gains.pelvis_kp", "> 0"),
    "delta_z_vrp": ("controller:\n  delta_z_vrp: -0.8\n", "controller.delta_z_vrp", "> 0"),
    "syntax": ("plan: {n_steps: 3\n", "", "cannot parse YAML"),
}


@pytest.mark.parametrize("case", sorted(BAD_FILES))
def test_a_bad_scenario_file_exits_2_with_one_line_naming_file_and_key(case, tmp_path, capsys):
    text, key, words = BAD_FILES[case]
    path = tmp_path / f"{case}.yaml"
    path.write_text(text)
    code, out, err = run(capsys, "walk", "--scenario", str(path), "--quiet")
    assert code == 2 and out == ""
    line = _one_line_error(err)
    assert line.startswith("dcm-walk walk: error: ")
    assert f"{path}: {key}" in line and words in line
    # --debug adds the traceback.
    code, _, err = run(capsys, "walk", "--scenario", str(path), "--quiet", "--debug")
    assert code == 2 and "Traceback" in err and f"{path}" in err.strip().splitlines()[-1]


def test_a_missing_scenario_file_exits_2(tmp_path, capsys):
    code, _, err = run(capsys, "walk", "--scenario", str(tmp_path / "nope.yaml"))
    assert code == 2 and "nope.yaml" in _one_line_error(err) and "not found" in err


@pytest.mark.parametrize("argv, words", [
    (["walk", "--duration", "-1"], "--duration"),
    (["walk", "--duration", "nan"], "--duration"),
    (["walk", "--duration", "abc"], "--duration"),
    (["walk", "--generator", "zmp"], "--generator"),
    (["walk", "--seed", "-2"], "--seed"),
    (["walk", "--log", "run.txt"], "--log"),
    (["walk", "--record", "run.mp4"], "--record"),
    (["walk", "--set", "controller.k_xi"], "--set"),
    (["walk", "--set", "controller.k_xi=-3"], "controller.k_xi"),
    (["walk", "--set", "simulation.mu=5"], "simulation.mu"),
    (["walk", "flat", "--scenario", "stairs"], "--scenario"),
    (["walk", "--frobnicate"], "--frobnicate"),
    (["pip", "--n-steps", "1"], "--n-steps"),
    (["pip", "--k-xi", "0"], "--k-xi"),
    (["pip", "--set", "pip.mass=-60"], "pip.mass"),
    (["pip", "--set", "pip.nonsense=1"], "pip.nonsense"),
    (["robustness", "--k-xi", "-1"], "--k-xi"),
    (["robustness", "--k-xi", "2", "--fig11-k-xi", "3"], "--fig11-k-xi"),
    (["bench", "--only", "everything"], "--only"),
])
def test_bad_options_exit_2_with_one_line(argv, words, capsys, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    code, _, err = run(capsys, *argv)
    assert code == 2
    assert words in _one_line_error(err)


def test_bad_output_paths_exit_2_before_anything_runs(tmp_path, capsys):
    blocker = tmp_path / "file"
    blocker.write_text("")
    for argv in (["walk", "--plots", str(blocker)], ["walk", "--out", str(blocker / "sub")],
                 ["walk", "--log", str(tmp_path)], ["fig9", "--plots", str(blocker)]):
        code, _, err = run(capsys, *argv)
        assert code == 2, argv
        _one_line_error(err)


def test_print_scenario_is_a_loadable_scenario_with_the_options_applied(tmp_path, capsys):
    code, out, _ = run(capsys, "walk", "stairs", "--generator", "cds", "--set", "controller.k_xi=3",
                       "--print-scenario")
    assert code == 0
    path = tmp_path / "s.yaml"
    path.write_text(out)
    from dcm_drake.scenario.files import load_scenario

    scenario = load_scenario(path)
    assert scenario.controller.generator == "cds" and scenario.controller.k_xi == 3.0
    assert type(scenario.terrain).__name__ == "Staircase"


def test_a_short_walk_writes_npz_log_plots_summary_and_recording(tmp_path, capsys):
    log, plots, out, record = tmp_path / "walk.npz", tmp_path / "plots", tmp_path / "out", tmp_path / "w.html"
    code, stdout, err = run(capsys, "walk", "flat", *SHORT, "--log", str(log), "--plots", str(plots),
                            "--out", str(out), "--record", str(record))
    assert code == 0, err
    assert "walk summary (flat, cds):" in stdout and "real-time factor" not in stdout.split("walk summary")[0]
    for path in (log, plots / "flat_tracking.png", plots / "flat_foot_forces.png", out / "walk_summary.json",
                 out / "scenario.yaml", record):
        assert path.is_file() and f"wrote {path}" in stdout
    from dcm_drake.runtime.summary import SUMMARY_KEYS

    summary = strict_json.loads((out / "walk_summary.json").read_text())
    assert list(summary)[:len(SUMMARY_KEYS)] == list(SUMMARY_KEYS)  # the interface, in its order
    assert summary["fell"] is False and summary["scenario"] == "flat"
    assert summary["steps_completed"] == 0 and summary["qp_failures"] == 0  # 0.3 s: before the walk starts
    arrays = np.load(log)
    t = arrays["time"]
    assert t[0] == 0.0 and t[-1] == pytest.approx(0.3, abs=1e-3) and np.all(np.diff(t) > 0)
    for name, width in (("dcm_desired", 3), ("dcm", 3), ("vrp_desired", 3), ("vrp_command", 3), ("ecmp_desired", 3),
                        ("ecmp_command", 3), ("com", 3), ("phase", 1), ("foot_forces", 6)):
        assert arrays[name].reshape(len(t), -1).shape == (len(t), width), name
    assert arrays["state"].shape[0] == len(t)
    # standing: both feet in contact, pushing on the ground
    assert np.all(arrays["foot_forces"][t > 0.1][:, [2, 5]] > 0.0)
    assert "<html" in record.read_text()[:2000].lower()


def test_a_short_walk_on_stairs_writes_the_csv_log_and_the_3d_view(tmp_path, capsys, monkeypatch):
    served = []

    def interrupt(meshcat):  # Ctrl-C as soon as the server waits
        served.append(meshcat.web_url())
        raise KeyboardInterrupt

    monkeypatch.setattr(cli_walk, "serve_forever", interrupt)
    log, plots = tmp_path / "walk.csv", tmp_path / "plots"
    code, stdout, err = run(capsys, "walk", "stairs", *SHORT, "--log", str(log), "--plots", str(plots),
                            "--meshcat", "--seed", "3")
    assert code == 0, err
    assert served and f"Meshcat: {served[0]}" in stdout and "Ctrl-C" in stdout and "stopped" in stdout
    assert (plots / "stairs_3d.png").is_file()
    with open(log) as fh:
        rows = list(csv.reader(fh))
    assert rows[0] == walk_csv_columns()
    assert rows[0][:3] == ["t", "phase", "step_index"] and rows[0][-6:] == [
        "left_force_x", "left_force_y", "left_force_z", "right_force_x", "right_force_y", "right_force_z"]
    table = np.array(rows[1:], dtype=float)
    assert table.shape[1] == 3 + 3 * 7 + 6 and len(table) >= 250
    assert np.all(np.diff(table[:, 0]) > 0) and set(np.unique(table[:, 1])) <= {0, 1, 2, 3}
    standing = table[-1]
    assert standing[-4] + standing[-1] > 300  # both feet carry the robot's weight (~690 N)
    assert 0.7 < standing[walk_csv_columns().index("com_z")] < 0.9


def test_a_fall_exits_1_and_prints_the_summary(capsys):
    code, out, err = run(capsys, "walk", "flat", "--duration", "1", "--quiet", "--set",
                         "perturbations.pushes=[{t_start: 0.0, duration: 0.1, force: [0, 0, -30000]}]")
    assert code == 1, err
    assert "fell                     True" in out and "fell at t = " in out


def test_fig9_writes_the_table_samples_and_figures(tmp_path, capsys):
    code, out, err = run(capsys, "fig9", "--plots", str(tmp_path), "--out", str(tmp_path), "--log",
                         str(tmp_path / "samples.csv"))
    assert code == 0, err
    assert "Section IV-D table" in out
    for name in ("fig9.png", "fig10.png", "fig9_table.json", "samples.csv"):
        assert (tmp_path / name).is_file() and f"wrote {tmp_path / name}" in out
    table = strict_json.loads((tmp_path / "fig9_table.json").read_text())
    assert table["ht"]["after_first_step"]["F_ext_x_max"] == pytest.approx(90.2, abs=0.1)
    code, out, err = run(capsys, "fig9", "--quiet", "--log", str(tmp_path / "samples.npz"))
    assert code == 0 and "ht_dcm_x" in np.load(tmp_path / "samples.npz").files


def test_a_short_pip_walk(tmp_path, capsys):
    log = tmp_path / "pip.csv"
    code, out, err = run(capsys, "pip", "--quiet", "--step-adjustment", "on", "--n-steps", "2",
                         "--set", "pip.force_N=0", "--set", "pip.lateral_push_mps=0", "--set",
                         "pip.vertical_push_mps=0", "--set", "pip.terrain=flat", "--log", str(log),
                         "--out", str(tmp_path))
    assert code == 0, err
    assert "PIP summary (pip):" in out and "with_step_adjustment" in out
    header = log.read_text().splitlines()[0].split(",")
    assert header[0] == "t" and "dcm_x" in header and "dcm_desired_z" in header
    summary = strict_json.loads((tmp_path / "pip_summary.json").read_text())
    assert summary["with_step_adjustment"]["fell"] is False and summary["without_step_adjustment"] is None


def test_robustness_for_one_gain(tmp_path, capsys):
    code, out, err = run(capsys, "robustness", "--quiet", "--k-xi", "3", "--out", str(tmp_path))
    assert code == 0, err
    assert (tmp_path / "robustness.json").is_file()


def test_the_bench_sections_are_importable():
    sections = cli_experiments.bench_sections()
    assert {"reference", "systems"} <= set(sections)
    for run_, fmt in sections.values():
        assert callable(run_) and callable(fmt)


def test_ctrl_c_ends_the_meshcat_server_cleanly(tmp_path):
    """The real thing: a subprocess serving Meshcat after a walk gets SIGINT."""
    env = dict(os.environ, PYTHONUNBUFFERED="1")
    # Ctrl-C as a user's terminal delivers it: SIGINT at its default disposition in the child.
    # Python turns SIGINT into KeyboardInterrupt only if the parent left it at the default, and
    # a test process may have it ignored (a worker or an earlier test that set SIG_IGN), which
    # the child would inherit and never stop.
    proc = subprocess.Popen([sys.executable, "-m", "dcm_drake.cli", "walk", "flat", "--duration", "0.1",
                             "--quiet", "--meshcat"], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            env=env, cwd=tmp_path,
                            preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    lines = []
    try:
        for line in proc.stdout:
            lines.append(line)
            if "Ctrl-C" in line:
                proc.send_signal(signal.SIGINT)
                break
        out, err = proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            proc.kill()
    out = "".join(lines) + out
    assert proc.returncode == 0, err
    assert "Meshcat: http" in out and "stopped" in out and "Traceback" not in err
