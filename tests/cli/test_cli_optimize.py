"""``gaitzmp scenarios`` and ``gaitzmp optimize``: output files, columns, exit codes."""

from __future__ import annotations

import csv
import json
import re
import subprocess
import sys

import mujoco
import numpy as np
import pytest
import yaml

from pipeline.app.cli import main
from pipeline.model.body import COORDINATES, load_body
from tests.optimized import BUILTIN

pytestmark = pytest.mark.slow           # optimizes whole scenarios (see pyproject markers)


def test_scenarios_lists_the_builtins(capsys):
    assert main(["scenarios"]) == 0
    out = capsys.readouterr().out
    for name in BUILTIN:
        assert name in out


@pytest.fixture(scope="module")
def walk_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("walk")
    code = main(["optimize", "walk", "-o", str(out), "--quiet"])
    return code, out


def test_optimize_writes_every_result_file(walk_run):
    code, out = walk_run
    assert code == 0
    result = json.loads((out / "result.json").read_text())
    for key in ("status", "converged", "cost", "max_violation", "violations", "iterations", "evaluations",
                "wall_time_s", "stage_names", "stage_durations_s", "step_lengths_m", "scenario", "versions"):
        assert key in result
    assert result["status"] == "converged" and result["converged"] is True
    assert result["scenario"]["name"] == "walk" and result["scenario"]["mass"] == 80.0
    assert len(result["stage_durations_s"]) == 9 and len(result["step_lengths_m"]) == 5
    # the solve time covers every phase (it once was the last phase's only), and the prediction holds it
    phases = result["phases"]
    assert phases[0]["phase"] == "kinematic" and len(phases) >= 2
    assert result["solve_time_s"] == pytest.approx(sum(p["wall_time_s"] for p in phases), rel=1e-12)
    assert phases[-1]["wall_time_s"] < result["solve_time_s"] <= result["wall_time_s"]


def test_trajectory_csv_has_the_documented_columns(walk_run):
    _, out = walk_run
    with open(out / "trajectory.csv", newline="") as fh:
        rows = list(csv.DictReader(fh))
    cols = rows[0].keys()
    expected = ["t", "stage", "stage_name", *COORDINATES, *(f"d_{c}" for c in COORDINATES),
                *(f"dd_{c}" for c in COORDINATES), "zmp_x", "bs_min", "bs_max", "normal_force"]
    assert list(cols)[:len(expected)] == expected
    for point in load_body().point_names:
        assert f"{point}_x" in cols and f"{point}_y" in cols
    used = json.loads((out / "result.json").read_text())["samples_per_stage_used"]
    assert used == 12                                     # the scenario's 10, rounded up to 4 per span
    assert len(rows) == 9 * (used + 1)
    assert {r["stage_name"] for r in rows} == {"LDS", "LSS", "RDS", "RSS"}
    zmp = np.array([float(r["zmp_x"]) for r in rows])
    lo = np.array([float(r["bs_min"]) for r in rows])
    hi = np.array([float(r["bs_max"]) for r in rows])
    assert np.all(zmp >= lo - 1e-4) and np.all(zmp <= hi + 1e-4)


def test_solution_npz_reproduces_the_trajectory(walk_run):
    from scipy.interpolate import BSpline

    _, out = walk_run
    sol = np.load(out / "solution.npz")
    spline = BSpline(sol["knots"], sol["control_points"], 3)
    with open(out / "trajectory.csv", newline="") as fh:
        rows = list(csv.DictReader(fh))
    t = np.array([float(r["t"]) for r in rows])
    q = np.array([[float(r[c]) for c in COORDINATES] for r in rows])
    np.testing.assert_allclose(spline(t), q, atol=1e-9)
    assert list(sol["coordinates"]) == list(COORDINATES)


def test_model_xml_is_the_scenario_model(walk_run):
    _, out = walk_run
    model = mujoco.MjModel.from_xml_path(str(out / "model.xml"))
    assert model.body_mass.sum() == pytest.approx(80.0)


def test_bad_scenario_file_exits_2_with_one_line(tmp_path):
    bad = tmp_path / "bad.yaml"
    bad.write_text(yaml.safe_dump({"name": "x", "stepping": {"pattern": ["LDS", "RSS"]},
                                   "boundary": [{"point": "l_toe", "at": "start", "x": 0.0}]}))
    proc = subprocess.run([sys.executable, "-m", "pipeline.app.cli", "optimize", str(bad)],
                          capture_output=True, text=True)
    assert proc.returncode == 2
    assert "stepping.pattern[1]" in proc.stderr and len(proc.stderr.strip().splitlines()) == 1


def test_check_gradients_reports_every_term(tmp_path, capsys):
    scenario = tmp_path / "short.yaml"
    scenario.write_text(yaml.safe_dump({
        "name": "short", "stepping": {"pattern": ["LDS", "LSS", "RDS"], "total_time": 0.8},
        "boundary": [{"point": "l_toe", "at": "start", "x": 0.0}], "samples_per_stage": 4,
        "formulation": {"spans_per_stage": 2}}))
    code = main(["optimize", str(scenario), "-o", str(tmp_path / "out"), "--check-gradients", "--quiet",
                 "--max-iterations", "3"])
    out = capsys.readouterr().out
    assert "gradient check cost" in out and "gradient check zmp_support" in out
    assert "WRONG" not in out
    assert code in (0, 3)


def _default_sigint() -> None:
    """In the child: SIGINT's default action, as a terminal's Ctrl-C finds it (a shell starts background jobs with
    SIGINT ignored, and a child inherits that)."""
    import signal

    signal.signal(signal.SIGINT, signal.SIG_DFL)


def test_sigint_keeps_the_best_point_and_exits_130(tmp_path):
    import signal
    import time

    out = tmp_path / "run"
    long = tmp_path / "long.yaml"
    pattern = (["LDS", "LSS", "RDS", "RSS"] * 6)[:21]
    long.write_text(yaml.safe_dump({
        "name": "long", "loads": [{"point": "shoulder", "force": [-300.0, 0.0]}],
        "stepping": {"pattern": pattern, "total_time": 6.0},
        "boundary": [{"point": "l_toe", "at": "start", "x": 0.0}, {"point": "l_toe", "at": "end", "x": 5.0}]}))
    proc = subprocess.Popen([sys.executable, "-m", "pipeline.app.cli", "optimize", str(long), "-o", str(out),
                             "--quiet"], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            preexec_fn=_default_sigint)
    time.sleep(4.0)                 # well inside the solve of this 21-stage problem (template ~1 s)
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=120)
    if proc.returncode == 0:
        pytest.skip("the solve finished before the signal arrived")
    assert proc.returncode == 130, err
    assert "Traceback" not in err
    result = json.loads((out / "result.json").read_text())
    assert result["status"] == "interrupted"
    assert (out / "solution.npz").is_file() and (out / "trajectory.csv").is_file()


@pytest.mark.parametrize("when", ["building the problem", "between the two phases"])
def test_a_sigint_between_solves_ends_the_prediction_with_its_best_point(when, monkeypatch):
    """A SIGINT outside a solve (here: right after the problem is built, or after the kinematic phase) is kept
    for the next solve, which stops at once: status interrupted, the best point so far, no KeyboardInterrupt.
    (Otherwise a signal between two solves would end the command with exit 130 and no result files.)"""
    import os
    import signal

    import pipeline.predict.run as R
    import pipeline.predict.strategy as P
    from pipeline.scenario.reader import parse_scenario

    scenario = parse_scenario({"name": "short", "stepping": {"pattern": ["LDS", "LSS", "RDS"], "total_time": 0.8},
                               "boundary": [{"point": "l_toe", "at": "start", "x": 0.0}],
                               "samples_per_stage": 4, "formulation": {"spans_per_stage": 2}}, "inline")
    seen = {}
    solve = R.solve
    before = signal.getsignal(signal.SIGINT)      # the test process's own (ignored when started in the background)

    def solve_then_sigint(problem, x, **kw):
        seen.setdefault("start", np.clip(x, *problem.bounds()))            # the first solve's start
        res = solve(problem, x, **kw)
        if when == "between the two phases" and "first" not in seen:
            seen["first"] = res
            os.kill(os.getpid(), signal.SIGINT)
        return res
    monkeypatch.setattr(R, "solve", solve_then_sigint)
    if when == "building the problem":
        build = P.build_problem

        def build_then_sigint(sc):
            out = build(sc)
            os.kill(os.getpid(), signal.SIGINT)
            return out
        monkeypatch.setattr(P, "build_problem", build_then_sigint)
    pred = P.predict(scenario)
    assert pred.result.status.value == "interrupted"
    if when == "building the problem":
        # stopped at its first iterate: the start, as IPOPT took it (bound_push moves a start on a bound 0.01 in)
        assert pred.result.iterations == 0 and np.abs(pred.result.x - seen["start"]).max() <= 0.0101
    else:
        assert seen["first"].status.value != "interrupted"      # the kinematic phase ran to its end
        assert np.allclose(pred.result.x, seen["first"].x)       # its point is the best one kept
    assert signal.getsignal(signal.SIGINT) is before                          # restored


def test_same_scenario_gives_byte_identical_files(tmp_path, walk_run):
    _, first = walk_run
    assert main(["optimize", "walk", "-o", str(tmp_path), "--quiet"]) == 0
    for name in ("trajectory.csv", "solution.npz"):
        assert (tmp_path / name).read_bytes() == (first / name).read_bytes(), name


def test_a_target_out_of_reach_is_diagnosed_by_the_kinematic_phase(tmp_path, capsys):
    """The walk with its right hand asked 2.5 m ahead of the left toe and 1 m up at the start: 2.69 m away, beyond
    the 2.26 m of the chain from that toe through the leg, the trunk and the arm (no posture reaches it), so even
    the kinematic phase (no ground reaction) ends infeasible, and the likely cause says so, naming the boundary
    targets still off (after the end states, also off, with the way out of them),
    instead of the ground's limits (``binding`` empty: relaxing friction or the ZMP margin
    would not help), and the search over standing postures finds none that reaches it.  (A target 1.6 m
    ahead is within reach, so it would not test this: there the kinematic phase ended infeasible from one
    template and converged from another.)  The control: a converged walk has no such sentence."""
    from pipeline.predict.diagnosis import kinematic_failure
    from pipeline.scenario.reader import scenario_path
    from tests.optimized import optimized

    doc = yaml.safe_load(scenario_path("walk").read_text())
    doc["name"] = "walk-reach"
    doc["boundary"].append({"point": "r_hand", "at": "start", "x": 2.5, "y": 1.0})
    scenario = tmp_path / "walk-reach.yaml"
    scenario.write_text(yaml.safe_dump(doc))
    assert main(["optimize", str(scenario), "-o", str(tmp_path / "out")]) == 3
    result = json.loads((tmp_path / "out" / "result.json").read_text())
    assert result["phases"][0]["phase"] == "kinematic" and result["phases"][0]["status"] != "converged"
    ends, cause, reach = result["diagnosis"]
    # the walk's steady ends are among the families still off, so they are named first, with the way out
    assert ends.startswith("the end states (boundary_states: {start: steady, end: steady}") and "free" in ends
    assert cause.startswith("even without the ground reaction no motion meets")
    assert reach.startswith("at the start, a search over standing postures") and "r_hand at x 2.5 m" in reach, reach
    assert re.search(r"still off at the end: .*boundary 0\.\d+ m", cause), cause
    assert result["binding"] == []
    assert "likely cause: even without the ground reaction" in capsys.readouterr().out
    walk = optimized("walk")
    assert kinematic_failure(walk.problem, walk.template, walk.result, walk.phases) == []
