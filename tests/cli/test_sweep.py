"""gaitzmp sweep: sweep files, points as full scenarios, Dask execution, faults, resume, tables."""

from __future__ import annotations

import csv
import json
import os
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest
import yaml

from pipeline.app.cli import main
from pipeline.app.sweep import SweepOptions, _Queue, run_sweep
from pipeline.app.sweepfile import label, load_sweep, point_key
from pipeline.errors import InputError
from tests.paths import DATA

BASE = DATA / "short-push.yaml"


def sweep_file(tmp_path: Path, doc: dict, name: str = "sweep.yaml") -> Path:
    path = tmp_path / name
    path.write_text(yaml.safe_dump({"base": str(BASE), **doc}, sort_keys=False))
    return path


# ----------------------------------------------------------------------------- the sweep file (no solves)


def test_grid_expands_every_combination_last_axis_fastest(tmp_path):
    sweep = load_sweep(sweep_file(tmp_path, {"name": "g", "axes": {
        "loads[0].force[0]": {"from": 0.0, "to": -300.0, "step": -100.0}, "ground.slope": [0.0, 0.2]}}))
    assert sweep.shape == (4, 2) and len(sweep.points) == 8
    assert [p.values["loads[0].force[0]"] for p in sweep.points] == [0.0, 0.0, -100.0, -100.0, -200.0, -200.0,
                                                                      -300.0, -300.0]
    p = sweep.points[5]
    assert p.scenario.loads[0].force == (-200.0, 0.0) and p.scenario.slope == 0.2 and p.position == (2, 1)
    assert p.scenario.mass == 75.0                                  # the rest is the base's
    assert len({q.directory for q in sweep.points}) == 8


def test_an_axis_over_the_body_model_gives_each_point_its_body_and_columns(tmp_path):
    """``body.model: [human13, human15]``: the second point has toes, its stages roll over the feet, and the
    sweep's columns include the MTP's torque (a figure may name it)."""
    sweep = load_sweep(sweep_file(tmp_path, {"name": "b", "axes": {"body.model": ["human13", "human15"]},
                                             "figure": "peak_torque_Nm.r_mtp"}))
    rigid, toes = (p.scenario for p in sweep.points)
    assert (rigid.body_model, toes.body_model) == ("human13", "human15")
    assert not rigid.rolls and toes.rolls and len(toes.stages) > len(rigid.stages)


def test_zip_runs_the_axes_side_by_side_and_ranges_are_inclusive_without_drift(tmp_path):
    sweep = load_sweep(sweep_file(tmp_path, {"mode": "zip", "axes": {
        "body.mass": {"from": 60, "to": 80, "step": 10}, "stepping.total_time": {"from": 1.2, "to": 1.4,
                                                                                 "step": 0.1}}}))
    assert [p.values for p in sweep.points] == [{"body.mass": 60, "stepping.total_time": 1.2},
                                                {"body.mass": 70, "stepping.total_time": 1.3},
                                                {"body.mass": 80, "stepping.total_time": 1.4}]
    assert [p.scenario.total_time for p in sweep.points] == [1.2, 1.3, 1.4]
    assert sweep.name == "sweep"                                    # the file's stem when no name is given


def test_every_shipped_sweep_expands_to_valid_scenarios():
    """Each file of ``models/sweeps`` loads (every point a full scenario through the schema; the handle height's
    grid is checked in ``tests/formulation/test_handle.py``): the push force 0 to 600 N, the slope -0.2 to 0.5 rad on
    climb-0.5's steps, the body's mass x height grid on push-250's 250 N (3 x 3, last axis fastest)."""
    from importlib import resources

    from pipeline.scenario.reader import load_scenario

    sweeps = resources.files("models").joinpath("sweeps")
    loaded = {f.name: load_sweep(str(f)) for f in sweeps.iterdir() if f.name.endswith(".yaml")}
    assert {"push-force.yaml", "handle-height.yaml", "slope.yaml", "body.yaml"} <= set(loaded)
    assert all(len(sweep.points) >= 2 for sweep in loaded.values())
    forces = [p.scenario.loads[0].force[0] for p in loaded["push-force.yaml"].points]
    assert forces == [pytest.approx(-f) for f in range(0, 700, 100)]
    slopes = [p.scenario.slope for p in loaded["slope.yaml"].points]
    assert slopes == [pytest.approx(a) for a in (-0.2, -0.1, 0.0, 0.1, 0.2, 0.3, 0.4, 0.5)]
    assert loaded["slope.yaml"].base.endswith("climb-0.5.yaml") and loaded["body.yaml"].base.endswith("push-250.yaml")
    assert {p.scenario.pattern for p in loaded["slope.yaml"].points} == {load_scenario("climb-0.5").pattern}
    assert {ld.force for p in loaded["body.yaml"].points for ld in p.scenario.loads} == {(-250.0, 0.0)}
    bodies = [(p.scenario.mass, p.scenario.height) for p in loaded["body.yaml"].points]
    assert bodies == [(m, h) for m in (60.0, 80.0, 100.0) for h in (1.6, 1.75, 1.9)]


def test_a_missing_mapping_is_created_and_list_items_are_reached(tmp_path):
    sweep = load_sweep(sweep_file(tmp_path, {"axes": {"ground.friction": [0.6], "boundary[1].x": [1.1]}}))
    sc = sweep.points[0].scenario
    assert sc.friction == 0.6 and sc.boundary[1].x == 1.1           # the base has no ground section


def test_point_directories_are_safe_labels():
    assert label({"loads[0].force[0]": -100.0, "ground.slope": 0.2}) == "force.0_-100_slope_0.2"
    assert label({"body.model": "../../etc/x y"}) == "model_....etcxy"
    assert "/" not in label({"a": "/" * 5}) and not label({"a": ".x"}).startswith(".")


@pytest.mark.parametrize("doc, field, expected", [
    ({"axes": {"body.mass": [70, 900]}}, "axes.body.mass", "value 900: expected a number <= 250"),
    ({"axes": {"ground.slop": [0.1]}}, "axes.ground.slop", "did you mean 'slope'"),
    ({"axes": {"loads[2].force[0]": [1.0]}}, "axes.loads[2].force[0]", "has 1 item(s), no [2]"),
    ({"axes": {"loads[0].force[": [1.0]}}, "axes.loads[0].force[", "expected a field path"),
    ({"axes": {"body.mass": {"from": 60, "to": 80, "step": -5}}}, "axes.body.mass.step", "expected a step"),
    ({"axes": {"body.mass": {"from": 60, "to": 80}}}, "axes.body.mass.step", "missing required key"),
    ({"axes": {"body.mass": []}}, "axes.body.mass", "at least one value"),
    ({"axes": {"body.mass": ["heavy"]}}, "axes.body.mass", "expected a number"),
    ({"mode": "zip", "axes": {"body.mass": [60, 70], "ground.slope": [0.1]}}, "axes", "zip needs axes of one"),
    ({"mode": "cross", "axes": {"body.mass": [60]}}, "mode", "expected one of: grid, zip"),
    ({"name": "../up", "axes": {"body.mass": [60]}}, "name", "expected a name"),
    ({"axes": {}}, "axes", "at least one axis"),
    ({"axes": {"stepping.total_time": [1.3, 99.0]}}, "axes.stepping.total_time", "value 99.0"),
])
def test_a_bad_sweep_file_is_exit_2_with_one_line_naming_the_file_and_the_axis(tmp_path, capsys, doc, field,
                                                                              expected):
    path = sweep_file(tmp_path, doc)
    with pytest.raises(InputError):
        load_sweep(path)
    assert main(["sweep", str(path), "-o", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and err.startswith(f"gaitzmp: error: {path}: {field}: ")
    assert expected in err
    assert not (tmp_path / "out").exists()                          # nothing ran


def test_a_bad_base_is_named_and_the_base_may_be_relative_to_the_sweep_file(tmp_path, capsys):
    (tmp_path / "mine.yaml").write_text(BASE.read_text())
    path = tmp_path / "s.yaml"
    path.write_text(yaml.safe_dump({"base": "mine.yaml", "axes": {"body.mass": [60]}}))
    assert load_sweep(path).points[0].scenario.mass == 60
    path.write_text(yaml.safe_dump({"base": "nothing-here", "axes": {"body.mass": [60]}}))
    assert main(["sweep", str(path)]) == 2
    assert "base: no scenario file" in capsys.readouterr().err


def test_the_point_key_changes_with_the_scenario_and_the_result_options_only(tmp_path):
    sweep = load_sweep(sweep_file(tmp_path, {"axes": {"body.mass": [60, 61]}}))
    a, b = (p.scenario for p in sweep.points)
    opts = SweepOptions().result_options()
    assert point_key(a, opts) != point_key(b, opts)
    assert point_key(a, opts) != point_key(a, SweepOptions(validate=False).result_options())
    assert point_key(a, opts) != point_key(a, SweepOptions(warm_start="neighbour").result_options())
    assert point_key(a, opts) == point_key(a, SweepOptions(report=False, point_timeout_s=5).result_options())
    moved = load_sweep(sweep_file(tmp_path, {"name": "other", "axes": {"body.mass": [60]}}, "elsewhere.yaml"))
    assert point_key(moved.points[0].scenario, opts) == point_key(a, opts)     # name and source left out


def test_the_point_key_changes_with_the_results_version(tmp_path, monkeypatch):
    """A change that alters results bumps ``POINT_KEY_VERSION``: a resumed sweep then reruns its points."""
    import pipeline.app.sweepfile as sweepfile

    (point,) = load_sweep(sweep_file(tmp_path, {"axes": {"body.mass": [60]}})).points
    opts = SweepOptions().result_options()
    before = point_key(point.scenario, opts)
    monkeypatch.setattr(sweepfile, "POINT_KEY_VERSION", sweepfile.POINT_KEY_VERSION + 1)
    assert point_key(point.scenario, opts) != before


def test_warm_start_order_walks_from_the_solved_points_and_spreads_the_first_ones(tmp_path):
    sweep = load_sweep(sweep_file(tmp_path, {"axes": {"body.mass": [60, 62, 64, 66, 68]}}))
    pts = list(sweep.points)
    q = _Queue(pts, warm=True)
    first, src = q.take({}, [], [])
    second, _ = q.take({}, [first], [])
    assert (first.index, src, second.index) == (0, None, 4)          # the far end next, from its generic guess
    nxt, src = q.take({4: pts[4]}, [first], [pts[4]])
    assert (nxt.index, src.index) == (3, 4)                          # the nearest to a converged point
    plain = _Queue(pts, warm=False)
    assert [plain.take({}, [], [])[0].index for _ in range(5)] == [0, 1, 2, 3, 4]


# ----------------------------------------------------------------------------- the core calls a sweep relies on


def test_a_start_of_another_layout_is_refused_before_any_solve():
    import numpy as np

    from pipeline.predict.strategy import IncompatibleStart, predict
    from pipeline.scenario.reader import load_scenario

    with pytest.raises(IncompatibleStart, match="control points"):
        predict(load_scenario(str(BASE)), start=(np.zeros((10, 13)), np.full(5, 0.26)))


def test_a_solve_past_its_deadline_stops_with_status_timeout_and_keeps_its_best_point():
    from pipeline.predict.steps import build_problem
    from pipeline.scenario.reader import load_scenario
    from pipeline.solve.solver import solve
    from pipeline.solve.status import Status

    problem, x0, _ = build_problem(load_scenario(str(BASE)))
    res = solve(problem, x0, deadline=time.monotonic())
    assert res.status is Status.TIMEOUT and res.iterations <= 2 and res.x is not None
    assert res.message == "stopped at the time limit"


# ----------------------------------------------------------------------------- running sweeps


def _is_number(text: str) -> bool:
    try:
        float(text)
    except ValueError:
        return False
    return True


def read_csv(path: Path) -> list[dict]:
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


@pytest.mark.slow
def test_a_sweep_on_a_two_worker_cluster_writes_points_tables_and_figure_and_resumes(tmp_path, capsys):
    path = sweep_file(tmp_path, {"name": "four", "axes": {"loads[0].force[0]": [0.0, -100.0, -150.0, -3000.0]}})
    out = tmp_path / "out"
    assert main(["sweep", str(path), "-o", str(out), "--workers", "2"]) == 3      # one point cannot pass
    rows = read_csv(out / "sweep.csv")
    assert len(rows) == 4 and (out / "sweep.png").stat().st_size > 10000
    table = json.loads((out / "sweep.json").read_text())
    assert table["format_version"] == 1 and table["points"][0]["dir"] == rows[0]["dir"]
    for row in rows:
        d = out / row["dir"]
        result = json.loads((d / "result.json").read_text())
        assert row["status"] == result["status"] and int(row["iterations"]) == result["iterations"]
        assert float(row["cost"]) == result["cost"] and float(row["solve_s"]) == result["wall_time_s"]
        assert row["loads[0].force[0]"] == repr(result["scenario"]["loads"][0]["force"][0])
        assert float(row["peak_torque_Nm_per_kg.hip"]) == result["realism"]["peak_torque_hip"]["value"]
        for name in ("trajectory.csv", "solution.npz", "model.xml", "point.json", "frames.png"):
            assert (d / name).is_file(), name
    assert [r["passed"] for r in rows] == ["True", "True", "True", "False"]           # the impossible one alone
    # the columns a sweep file's figure may name, known before solving, are every numeric column the rows got
    from pipeline.app.sweepfile import load_sweep
    from pipeline.app.sweeptable import figure_columns

    sweep = load_sweep(path)
    names = set(figure_columns(sweep.axes, [p.scenario for p in sweep.points]))
    numeric = {k for row in rows for k, v in row.items() if _is_number(v)}
    assert numeric and numeric <= names, sorted(numeric - names)
    assert rows[3]["status"] in ("infeasible", "iteration_limit", "failed") and rows[3]["validation_passed"] == ""
    for row in rows[:3]:
        validation = json.loads((out / row["dir"] / "validation.json").read_text())
        assert row["validation_passed"] == "True" and validation["passed"]
        assert float(row["validation.cop_zmp_rms_m"]) == validation["checks"]["cop_zmp_rms_m"]["value"]
    capsys.readouterr()

    stamps = {r["dir"]: (out / r["dir"] / "result.json").stat().st_mtime_ns for r in rows}
    assert main(["sweep", str(path), "-o", str(out), "--workers", "2"]) == 3      # resumed: nothing runs
    assert "ran 0, skipped 4" in capsys.readouterr().out
    assert stamps == {r["dir"]: (out / r["dir"] / "result.json").stat().st_mtime_ns for r in rows}
    assert read_csv(out / "sweep.csv") == rows


@pytest.mark.slow
def test_a_changed_point_reruns_alone_and_options_that_change_results_rerun(tmp_path, capsys):
    path = sweep_file(tmp_path, {"name": "two", "axes": {"loads[0].force[0]": [0.0, -100.0]}})
    out = tmp_path / "out"
    assert main(["sweep", str(path), "-o", str(out), "--serial", "--no-report", "--no-validate"]) == 0
    capsys.readouterr()
    path.write_text(path.read_text().replace("-100.0", "-120.0"))
    assert main(["sweep", str(path), "-o", str(out), "--serial", "--no-report", "--no-validate"]) == 0
    assert "ran 1, skipped 1" in capsys.readouterr().out
    assert main(["sweep", str(path), "-o", str(out), "--serial", "--no-report"]) == 0   # now validated: both
    assert "ran 2, skipped 0" in capsys.readouterr().out
    assert all(r["validation_passed"] == "True" for r in read_csv(out / "sweep.csv"))


@pytest.mark.slow
def test_warm_start_from_a_neighbour_is_recorded_in_the_row(tmp_path):
    sweep = load_sweep(sweep_file(tmp_path, {"axes": {"loads[0].force[0]": [-100.0, -110.0]}}))
    outcome = run_sweep(sweep, tmp_path / "out", SweepOptions(validate=False, report=False,
                                                              warm_start="neighbour"), serial=True)
    first, second = outcome.rows
    assert first["start"] == "generic" and first["strategy"] == "direct"
    assert second["start"] == first["dir"] and second["strategy"] == "warm-start" and second["converged"]
    result = json.loads((tmp_path / "out" / second["dir"] / "result.json").read_text())
    assert [p["phase"] for p in result["phases"]] == ["warm-start"]


@pytest.mark.slow
def test_a_point_at_its_time_limit_is_recorded_and_rerun_only_with_a_longer_limit(tmp_path):
    sweep = load_sweep(sweep_file(tmp_path, {"axes": {"loads[0].force[0]": [-100.0]}}))
    out = tmp_path / "out"
    quick = SweepOptions(validate=False, report=False, point_timeout_s=0.3)
    (row,) = run_sweep(sweep, out, quick, serial=True).rows
    assert row["status"] == "timeout" and not row["passed"] and row["solve_s"] < 5
    assert run_sweep(sweep, out, quick, serial=True).ran == 0
    longer = run_sweep(sweep, out, SweepOptions(validate=False, report=False, point_timeout_s=60.0), serial=True)
    assert longer.ran == 1 and longer.rows[0]["status"] == "converged"


@pytest.mark.slow
def test_a_killed_worker_s_point_is_retried_and_every_point_ends_done(tmp_path):
    import dask
    from distributed import LocalCluster

    sweep = load_sweep(sweep_file(tmp_path, {"axes": {"loads[0].force[0]": [-100.0, -120.0]}}))
    out = tmp_path / "out"
    with dask.config.set({"distributed.scheduler.allowed-failures": 1}):
        cluster = LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None)
    killed = []
    try:
        box = {}
        thread = threading.Thread(target=lambda: box.update(outcome=run_sweep(
            sweep, out, SweepOptions(validate=False, report=False), scheduler=cluster.scheduler_address)))
        thread.start()
        deadline = time.monotonic() + 120
        while not killed and time.monotonic() < deadline and thread.is_alive():
            for p in sweep.points:
                try:
                    record = json.loads((out / p.directory / "point.json").read_text())
                except (OSError, ValueError):
                    continue
                if record.get("status") == "running":
                    time.sleep(0.5)                          # mid-point: in the solve
                    os.kill(record["pid"], signal.SIGKILL)
                    killed.append((p.index, record["pid"]))
                    break
            time.sleep(0.1)
        thread.join(300)
    finally:
        cluster.close()
    assert killed, "no point was seen running"
    rows = box["outcome"].rows
    assert [r["status"] for r in rows] == ["converged", "converged"]
    index, pid = killed[0]
    assert json.loads((out / sweep.points[index].directory / "point.json").read_text())["row"]["status"] == \
        "converged"


@pytest.mark.slow
@pytest.mark.parametrize("where", [["--serial"], ["--workers", "1"]], ids=["serial", "dask"])
def test_ctrl_c_stops_cleanly_keeps_the_finished_points_and_the_same_command_resumes(tmp_path, where):
    path = sweep_file(tmp_path, {"name": "stop", "axes": {"loads[0].force[0]": [0.0, -100.0, -120.0]}})
    out = tmp_path / "out"
    cmd = [sys.executable, "-m", "pipeline.app.cli", "sweep", str(path), "-o", str(out), *where, "--no-report",
           "--no-validate"]
    # its own process group, signalled as a whole: what Ctrl-C at a terminal does (the workers get it too)
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, start_new_session=True,
                            preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))   # as at a terminal
    first = out / load_sweep(path).points[0].directory / "point.json"
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline:
        try:
            if json.loads(first.read_text())["status"] == "converged":
                break
        except (OSError, ValueError, KeyError):
            pass
        time.sleep(0.1)
    time.sleep(0.5)                                          # into the second point's solve
    os.killpg(proc.pid, signal.SIGINT)
    stdout, stderr = proc.communicate(timeout=120)
    assert proc.returncode == 130, stderr
    assert "interrupted" in stderr and "Traceback" not in stderr
    rows = read_csv(out / "sweep.csv")
    assert rows[0]["status"] == "converged" and len(rows) == 3
    # a point cancelled mid-run may still finish in its worker before the cluster closes: the rerun skips what
    # point.json records as finished, whatever the table written at the interruption says
    done = 0
    for p in load_sweep(path).points:
        record = out / p.directory / "point.json"
        done += record.is_file() and json.loads(record.read_text()).get("status") == "converged"
    again = subprocess.run(cmd, capture_output=True, text=True, timeout=300)
    assert again.returncode == 0, again.stderr
    assert f"ran {3 - done}, skipped {done}" in again.stdout


def test_the_version_is_printed(capsys):
    from importlib.metadata import version

    with pytest.raises(SystemExit) as exc:
        main(["--version"])
    assert exc.value.code == 0 and capsys.readouterr().out.strip() == f"gaitzmp {version('gaitzmp')}"


def _worker_environment():
    return {k: os.environ.get(k) for k in ("MALLOC_TRIM_THRESHOLD_",)}


@pytest.mark.slow
def test_closing_the_local_cluster_mutes_dask_s_own_shutdown_logs_in_its_processes():
    """A Ctrl-C sweep once printed a worker's "Failed to communicate with scheduler during heartbeat" traceback
    (the cluster's shutdown racing a heartbeat): before the local cluster is closed, its workers' and nannies'
    (these live in this process) ``distributed`` loggers go to CRITICAL (the control: ERROR or lower before, which
    shows errors), and this process's level is given back after the close."""
    import logging

    from pipeline.app.cluster import dask_client, mute_shutdown

    here = logging.getLogger("distributed")
    with dask_client(None, None, 1) as client:
        probe = logging.getLogger("distributed.worker").getEffectiveLevel      # a bound method pickles by name
        before = list(client.run(probe).values()) + list(client.run(probe, nanny=True).values())
        previous = mute_shutdown(client)
        after = list(client.run(probe).values()) + list(client.run(probe, nanny=True).values())
        here.setLevel(previous)             # as before this test's own call: the close mutes and restores again
    assert len(before) == 2 and max(before) <= logging.ERROR and after == [logging.CRITICAL, logging.CRITICAL]
    assert previous < logging.CRITICAL and here.level == previous        # given back as it was before the mute


@pytest.mark.slow
def test_the_local_cluster_s_workers_keep_glibc_s_own_malloc_tuning(monkeypatch):
    """Dask's nannies set MALLOC_TRIM_THRESHOLD_=65536 (a solve 1.3 x slower, docs/decisions.md#sweeps); ours leave it
    unset.  (A nanny sets its variables in its own process too, so
    an earlier default cluster in this test session left it here: removed first, or the workers inherit it.)"""
    from pipeline.app.cluster import dask_client

    monkeypatch.delenv("MALLOC_TRIM_THRESHOLD_", raising=False)
    for key in ("OMP_NUM_THREADS", "MKL_NUM_THREADS", "OPENBLAS_NUM_THREADS", "PYTHONHASHSEED"):
        if key in os.environ:                      # the nanny writes these here too: restored after the test
            monkeypatch.setenv(key, os.environ[key])
        else:
            monkeypatch.delenv(key, raising=False)
    with dask_client(None, None, 1) as client:
        env = client.submit(_worker_environment, pure=False).result()
    assert env["MALLOC_TRIM_THRESHOLD_"] is None


def test_a_row_carries_each_object_s_inertial_force():
    from pipeline.app.sweeptable import summary_row
    from pipeline.scenario.reader import load_scenario

    summary = {"status": "converged", "converged": True, "message": "", "strategy": {"name": "direct"},
               "iterations": 9, "wall_time_s": 1.0, "cost": 0.5, "max_violation": 0.0, "total_time_s": 2.6,
               "stage_durations_s": [1.3, 1.3], "step_lengths_m": [0.5],
               "objects": [{"name": "box", "mass_kg": 25.5, "inertial_force_peak_N": 224.0,
                            "inertial_force_rms_N": 90.0, "zmp_shift_peak_m": 0.1}]}
    row = summary_row(summary, load_scenario("pickup-250"))
    assert row["object.box.mass_kg"] == 25.5 and row["object.box.inertial_force_peak_N"] == 224.0
    assert row["object.box.inertial_force_rms_N"] == 90.0 and row["object.box.zmp_shift_peak_m"] == 0.1
    assert row["free_ends_probe"] is None                        # not probed: an empty cell
    failed = {**summary, "status": "infeasible", "converged": False,
              "free_ends_probe": {"status": "converged", "converged": True}}
    assert summary_row(failed, load_scenario("pickup-250"))["free_ends_probe"] == "converged"


def test_a_row_says_whether_every_joint_stayed_within_strength():
    """``within_strength``: every joint's peak torque within the body's strength (True), one beyond it (False), a
    body without strengths (None); the progress line tells a pass within strength from one beyond it."""
    from pipeline.app.console import SweepProgress
    from pipeline.app.sweeptable import summary_row
    from pipeline.scenario.reader import load_scenario

    summary = {"status": "converged", "converged": True, "message": "", "strategy": {"name": "direct"},
               "iterations": 9, "wall_time_s": 1.0, "cost": 0.5, "max_violation": 0.0, "total_time_s": 2.6,
               "stage_durations_s": [1.3, 1.3], "step_lengths_m": [0.5]}

    def realism(ankle):
        return {"realism": {"peak_torque_ankle": {"value": 3.0 * ankle, "strength_fraction": ankle},
                            "peak_torque_hip": {"value": 1.2, "strength_fraction": 0.4}}}

    scenario = load_scenario("push-500")
    assert summary_row({**summary, **realism(0.81)}, scenario)["within_strength"] is True
    beyond = summary_row({**summary, **realism(1.41)}, scenario)
    assert beyond["within_strength"] is False
    assert summary_row(summary, scenario)["within_strength"] is None
    import contextlib
    import io

    text = io.StringIO()
    with contextlib.redirect_stdout(text):
        SweepProgress(1)({"done": 1, "total": 1, "running": 0, "failed": 0, "elapsed_s": 1.0, "skipped": 0},
                         {**beyond, "passed": True, "dir": "000-f"})
    assert "passed, beyond strength" in text.getvalue()


def test_a_sweep_axis_is_labelled_with_its_quantity_and_a_resisting_force_grows_to_the_right():
    from validate.report.sweep_figure import axis_label

    label, sign = axis_label("loads[0].force[0]", [0.0, -100.0, -600.0])
    assert sign == -1.0 and label.startswith("force along the ground, its magnitude [N]")
    assert axis_label("loads[0].force[0]", [-100.0, 100.0]) == ("force along the ground [N]  (loads[0].force[0])",
                                                                 1.0)
    assert axis_label("body.mass", [60, 80])[0] == "body mass [kg]  (body.mass)"
    assert axis_label("ground.slope", [0.1])[0] == "ground slope [rad]  (ground.slope)"
    assert axis_label("formulation.effort_weight", [1.0])[0] == "cost weight  (formulation.effort_weight)"
