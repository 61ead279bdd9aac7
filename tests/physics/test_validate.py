"""MuJoCo validation: the plan files, the inverse-dynamics ZMP check and its negative control, the replay."""

from __future__ import annotations

import json
import shutil

import numpy as np
import pytest

from pipeline.app.run import write_run
from pipeline.errors import InputError
from tests.optimized import optimized
from validate.compare import DEFAULT_THRESHOLDS, inverse_check, replay_metrics
from validate.mjcf import write_mjcf
from validate.plan import load_plan
from validate.replay import replay

pytestmark = pytest.mark.slow           # optimizes whole scenarios (see pyproject markers)


@pytest.fixture(scope="module")
def walk_dir(tmp_path_factory):
    out = tmp_path_factory.mktemp("walk")
    write_run(optimized("walk"), out)
    return out


@pytest.mark.parametrize("name", ["walk", "push-250", "climb-0.5"])
def test_mujoco_inverse_dynamics_zmp_equals_the_prediction(name, tmp_path):
    write_run(optimized(name), tmp_path)
    worst, parts = inverse_check(load_plan(tmp_path))
    assert worst <= DEFAULT_THRESHOLDS["zmp_inverse_max_err_m"]
    assert set(parts) == {"samples", "dense"}


def test_inverse_check_fails_for_a_model_with_other_masses(walk_dir, tmp_path):
    """Negative control: a model of a 1.85 m body labelled as the 1.75 m one must not agree.

    (A uniformly heavier body would agree: without loads the ZMP does not depend on the mass scale.)"""
    shutil.copytree(walk_dir, tmp_path / "run")
    plan = load_plan(tmp_path / "run")
    from dataclasses import replace

    scenario = replace(plan.scenario, height=1.85)
    xml = write_mjcf(scenario.body(), scenario, tmp_path / "heavy.xml")
    relabelled = xml.replace("&quot;height&quot;: 1.85", "&quot;height&quot;: 1.75")
    assert relabelled != xml
    (tmp_path / "run" / "model.xml").write_text(relabelled)
    assert load_plan(tmp_path / "run").model.body_mass.sum() == pytest.approx(80.0)
    worst, _ = inverse_check(load_plan(tmp_path / "run"))
    assert worst > 1e-3


def test_plan_refuses_inconsistent_directories(walk_dir, tmp_path):
    run = tmp_path / "run"
    shutil.copytree(walk_dir, run)
    (run / "solution.npz").write_bytes((run / "solution.npz").read_bytes()[:100])
    with pytest.raises(InputError, match="solution.npz"):
        load_plan(run)
    shutil.copy(walk_dir / "solution.npz", run / "solution.npz")
    from dataclasses import replace

    plan = load_plan(run)
    other = replace(plan.scenario, slope=0.2)
    write_mjcf(other.body(), other, run / "model.xml")
    with pytest.raises(InputError, match="slope"):
        load_plan(run)
    (run / "result.json").unlink()
    with pytest.raises(InputError, match="result.json"):
        load_plan(run)


def test_replay_records_every_step(walk_dir):
    plan = load_plan(walk_dir)
    rec = replay(plan)
    n = int(round(plan.total_time / plan.model.opt.timestep)) + 1
    assert rec.q.shape == (n, 13) and rec.cop.shape == (n,) and rec.grf.shape == (n, 2)
    assert np.all(np.isfinite(rec.q))
    metrics = replay_metrics(plan, rec)
    assert set(metrics) | {"zmp_inverse_max_err_m"} == set(DEFAULT_THRESHOLDS)
    assert np.isfinite(metrics["cop_zmp_rms_m"])


def test_validate_command_writes_validation_json(walk_dir, tmp_path):
    from pipeline.app.cli import main

    run = tmp_path / "run"
    shutil.copytree(walk_dir, run)
    code = main(["validate", str(run)])
    doc = json.loads((run / "validation.json").read_text())
    assert code == (0 if doc["passed"] else 3)
    assert set(doc["checks"]) == set(DEFAULT_THRESHOLDS)
    assert doc["checks"]["zmp_inverse_max_err_m"]["passed"]


# --- negative controls: a physically wrong trajectory must fail the replay checks --------------

@pytest.fixture(scope="module")
def push_dir(tmp_path_factory):
    out = tmp_path_factory.mktemp("push")
    write_run(optimized("push-250"), out)
    return out


def _copy(src, dst):
    shutil.copytree(src, dst)
    return dst


def _rewrite_solution(run, **changes):
    sol = dict(np.load(run / "solution.npz"))
    sol.update(changes)
    np.savez(run / "solution.npz", **sol)


def test_the_positive_control_passes(push_dir):
    """The push-250 solution passes every check; the controls below start from it."""
    from validate.compare import validate_plan

    validation = validate_plan(load_plan(push_dir))
    assert validation.passed, validation.failed()


def _failed(run) -> list[str]:
    from validate.compare import validate_plan

    return validate_plan(load_plan(run)).failed()


def test_played_30_percent_faster_fails(push_dir, tmp_path, capsys):
    """Played 30 % faster the motion's accelerations grow by half again: the replay's CoP leaves the plan's ZMP
    (in single and in double support, and at its worst instant) and the feet need more friction than the
    ground has."""
    from pipeline.app.cli import main

    run = _copy(push_dir, tmp_path / "fast")
    sol = np.load(run / "solution.npz")
    _rewrite_solution(run, knots=sol["knots"] * 0.7, stage_durations=sol["stage_durations"] * 0.7)
    assert main(["validate", str(run)]) == 3
    err = capsys.readouterr().err
    assert "validation failed:" in err and "cop_zmp_rms" in err
    failed = _failed(run)
    assert {"cop_zmp_rms_m", "cop_zmp_rms_single_support_m", "cop_zmp_rms_double_support_m", "cop_zmp_max_m",
            "required_friction"} <= set(failed), failed


def test_trunk_leaned_back_fails(push_dir, tmp_path, capsys):
    from pipeline.app.cli import main
    from pipeline.model.body import COORDINATES

    run = _copy(push_dir, tmp_path / "back")
    ctrl = np.load(run / "solution.npz")["control_points"].copy()
    ctrl[:, COORDINATES.index("trunk")] += 0.3
    _rewrite_solution(run, control_points=ctrl)
    assert main(["validate", str(run)]) == 3
    assert "validation failed:" in capsys.readouterr().err
    failed = _failed(run)       # 0.3 rad back against a 250 N push from behind: the body falls over backwards
    assert {"fell", "replay_completed", "grf_rms_rel_err"} <= set(failed), failed


def test_a_pushing_motion_validated_without_its_load_fails(push_dir, tmp_path, capsys):
    """The motion planned against 250 N at the shoulder, in a consistent directory that claims no load."""
    from dataclasses import replace

    from pipeline.app.cli import main

    run = _copy(push_dir, tmp_path / "unloaded")
    result = json.loads((run / "result.json").read_text())
    result["scenario"]["loads"] = []
    (run / "result.json").write_text(json.dumps(result))
    plan_scenario = load_plan(push_dir).scenario
    unloaded = replace(plan_scenario, loads=())
    write_mjcf(unloaded.body(), unloaded, run / "model.xml")
    assert main(["validate", str(run)]) == 3
    assert "validation failed:" in capsys.readouterr().err
    failed = _failed(run)       # leaning into a push that is not there: the root drifts off the plan
    assert {"root_drift_m", "grf_rms_rel_err"} <= set(failed), failed


def test_a_push_replayed_on_a_slippery_floor_slides_and_fails(push_dir, tmp_path):
    """Negative control of the slip check (and of the stiffer friction of the elliptic cone at impratio 10: it
    must not glue the feet): push-250's plan needs |F_t|/F_n 0.44; on a floor of friction 0.3 (a consistent
    directory: the scenario and the model both say 0.3) the stance feet slide."""
    from dataclasses import replace

    from validate.compare import validate_plan

    run = _copy(push_dir, tmp_path / "ice")
    result = json.loads((run / "result.json").read_text())
    result["scenario"]["friction"] = 0.3
    (run / "result.json").write_text(json.dumps(result))
    icy = replace(load_plan(push_dir).scenario, friction=0.3)
    write_mjcf(icy.body(), icy, run / "model.xml")
    validation = validate_plan(load_plan(run))
    failed = validation.failed()
    assert "slip_max_m" in failed, failed          # (the realized |F_t|/F_n cannot exceed the floor's 0.3)


def test_a_plan_past_a_joints_range_fails(push_dir, tmp_path):
    """Negative control of ``joint_range_excess_rad``: the replay runs without MuJoCo's joint limits (a plan
    that holds a joint at its bound met a stiff stop there; ``validate.replay``), so the ranges are checked on
    the plan.  push-250's left ankle moved 0.05 rad past its dorsiflexion limit (in a consistent directory)
    fails it; the positive control above has 0 there."""
    from pipeline.model.body import COORDINATES
    from validate.compare import joint_range_excess, validate_plan

    run = _copy(push_dir, tmp_path / "past")
    body = load_plan(push_dir).body
    ankle = COORDINATES.index("l_ankle")
    ctrl = np.load(run / "solution.npz")["control_points"].copy()
    ctrl[:, ankle] += body.upper[ankle] + 0.05 - ctrl[:, ankle].max()
    _rewrite_solution(run, control_points=ctrl)
    plan = load_plan(run)
    q = plan.state(np.linspace(0.0, plan.total_time, 2001))[0]
    assert joint_range_excess(body, q) == pytest.approx(0.05, abs=2e-3)
    assert joint_range_excess(body, load_plan(push_dir).state(np.linspace(0.0, plan.total_time, 2001))[0]) == 0.0
    validation = validate_plan(plan)
    assert "joint_range_excess_rad" in validation.failed(), validation.failed()


def test_joint_range_excess_reads_both_bounds_and_skips_free_coordinates():
    from pipeline.model.body import COORDINATES, load_body
    from validate.compare import joint_range_excess

    body = load_body()
    q = np.clip(np.zeros((3, len(COORDINATES))), body.lower, body.upper)
    assert joint_range_excess(body, q) == 0.0
    knee = COORDINATES.index("r_knee")
    q[1, knee] = body.lower[knee] - 0.2
    q[2, COORDINATES.index("pelvis_x")] = 1e6                       # no range: free
    assert joint_range_excess(body, q) == pytest.approx(0.2)
    q[0, knee] = body.upper[knee] + 0.3
    assert joint_range_excess(body, q) == pytest.approx(0.3)


@pytest.mark.parametrize("name", ["walk", "push-250"])
def test_run_optimizes_then_validates_end_to_end(name, tmp_path):
    """What CI runs: optimize + validate from the scenario name, every check passing."""
    from pipeline.app.cli import main

    assert main(["run", name, "-o", str(tmp_path), "--quiet"]) == 0
    doc = json.loads((tmp_path / "validation.json").read_text())
    assert doc["passed"] is True, doc["failed"]
    assert json.loads((tmp_path / "result.json").read_text())["converged"] is True


@pytest.mark.parametrize("name", ["push-500", "climb-0.5", "pickup-250"])
def test_every_builtin_scenario_passes_validation(name, tmp_path):
    from validate.compare import validate_plan

    write_run(optimized(name), tmp_path)
    validation = validate_plan(load_plan(tmp_path))
    assert validation.passed, validation.failed()
    assert validation.replay.diverged_at_s is None


def test_a_replay_that_cannot_follow_its_plan_stops_and_fails(push_dir, tmp_path):
    """A plan the body cannot follow (here a 0.3 rad backward trunk lean) stops early and says so."""
    from pipeline.model.body import COORDINATES
    from validate.compare import validate_plan

    run = _copy(push_dir, tmp_path / "back")
    ctrl = np.load(run / "solution.npz")["control_points"].copy()
    ctrl[:, COORDINATES.index("trunk")] += 0.3
    _rewrite_solution(run, control_points=ctrl)
    validation = validate_plan(load_plan(run))
    assert validation.replay.diverged_at_s is not None
    failed = validation.failed()
    assert "replay_completed" in failed and "tracking_max_err_rad" in failed
    assert any(name.startswith("cop_zmp_rms") for name in failed), failed
    assert len(validation.replay.t) < len(np.arange(0, load_plan(run).total_time, 2.5e-4))


def test_thresholds_come_from_the_scenario_then_the_command_line(walk_dir, tmp_path):
    from pipeline.app.cli import main

    run = _copy(walk_dir, tmp_path / "run")
    result = json.loads((run / "result.json").read_text())
    result["scenario"]["validation"] = {"root_drift_m": 1e-9}
    (run / "result.json").write_text(json.dumps(result))
    assert main(["validate", str(run)]) == 3
    doc = json.loads((run / "validation.json").read_text())
    assert doc["checks"]["root_drift_m"]["threshold"] == 1e-9 and not doc["checks"]["root_drift_m"]["passed"]
    main(["validate", str(run), "--threshold", "root_drift_m=10"])
    doc = json.loads((run / "validation.json").read_text())
    assert doc["checks"]["root_drift_m"]["threshold"] == 10.0 and doc["checks"]["root_drift_m"]["passed"]


def _strict(text: str):
    """Parse JSON as strict parsers do (JavaScript, Go, serde, jq): NaN and Infinity are errors."""
    def refuse(name):
        raise ValueError(f"not JSON: {name}")
    return json.loads(text, parse_constant=refuse)


def test_every_json_written_is_strict_json_with_null_for_no_threshold(walk_dir, tmp_path):
    """Both result.json and validation.json parse with a strict parser; an info check's infinite
    threshold is null (negative control: Python's default dump of the same document is refused)."""
    import shutil

    from pipeline.app.cli import main

    run = tmp_path / "run"
    shutil.copytree(walk_dir, run)
    assert main(["validate", str(run)]) == 0
    for path in run.glob("*.json"):
        _strict(path.read_text())
    doc = _strict((run / "validation.json").read_text())
    assert doc["checks"]["contact_friction_max"]["threshold"] is None
    with pytest.raises(ValueError, match="Infinity"):
        _strict(json.dumps({"threshold": float("inf")}))


def test_written_files_get_the_permissions_open_would_give(tmp_path):
    """A new file gets 0666 less the umask (not mkstemp's 0600); an existing file keeps its mode."""
    import os
    import stat

    from pipeline.files.atomic import atomic_write_json, atomic_write_text

    saved = os.umask(0o022)
    try:
        atomic_write_text(tmp_path / "a.txt", "x")
        assert stat.S_IMODE((tmp_path / "a.txt").stat().st_mode) == 0o644
        os.umask(0o077)
        atomic_write_json(tmp_path / "b.json", {"v": float("nan")})
        assert stat.S_IMODE((tmp_path / "b.json").stat().st_mode) == 0o600
        assert _strict((tmp_path / "b.json").read_text()) == {"v": None}
        os.chmod(tmp_path / "a.txt", 0o640)
        atomic_write_text(tmp_path / "a.txt", "y")
        assert stat.S_IMODE((tmp_path / "a.txt").stat().st_mode) == 0o640
    finally:
        os.umask(saved)


def test_a_carried_object_must_be_in_the_model_the_plan_is_validated_in(tmp_path, capsys):
    """pickup-250's box is a body of model.xml: a model built without it (the object left out, or replaced by
    its weight as a force) is refused with the loads named, before any replay."""
    from dataclasses import replace

    from pipeline.app.cli import main
    from pipeline.model.zmp import weights_of

    run = tmp_path / "pickup"
    write_run(optimized("pickup-250"), run)
    model = load_plan(run).model
    assert {model.body(i).name for i in range(model.nbody)} >= {"box_r_hand", "box_l_hand"}
    scenario = load_plan(run).scenario
    for other in (replace(scenario, loads=()),
                  replace(scenario, loads=weights_of(scenario.loads, np.array([0.0, -9.81])))):
        write_mjcf(other.body(), other, run / "model.xml")
        assert main(["validate", str(run)]) == 2
        err = capsys.readouterr().err
        assert "loads" in err and err.count("\n") == 1, err


def _force_record(t: np.ndarray, fz: np.ndarray, cop: np.ndarray):
    """The fields of a ``ReplayRecord`` that ``compare.filtered_force`` reads: a purely normal ground force
    ``fz`` [N] at the CoP ``cop`` [m], at the times ``t``."""
    from types import SimpleNamespace

    return SimpleNamespace(t=t, grf=np.column_stack([np.zeros_like(t), fz]), cop=cop, cop_moment=cop * fz)


@pytest.mark.parametrize("scipy_default", [False, True])
def test_the_filtered_cop_follows_a_fast_swing_to_the_last_instant(scipy_default, monkeypatch):
    """A CoP that swings 20 cm in the last 60 ms (a plan that comes to rest, its ZMP moving up to 6 m/s), under a
    constant 800 N: the zero-phase filter's output stays within 1 cm of it up to the last instant with the ends
    padded over three cutoff periods; with SciPy's default padding (15 samples here: the control) it is off by
    3 cm there (on replays of plans ending at rest, by up to 16 cm)."""
    import validate.compare as compare

    dt = 2.5e-4
    if scipy_default:                     # 3 x max(len(a), len(b)) = 15 samples, as cutoff periods
        monkeypatch.setattr(compare, "FILTER_PAD_PERIODS", 15 * compare.FORCE_FILTER_HZ * dt)
    t = np.arange(0.0, 1.0, dt)
    s = np.clip((t - 0.94) / 0.06, 0.0, 1.0)
    cop = 0.05 * np.sin(2 * np.pi * t) - 0.2 * s ** 3 * (10 - 15 * s + 6 * s ** 2)
    rec = _force_record(t, np.full_like(t, 800.0), cop)
    _, filtered = compare.filtered_force(rec)
    end = np.abs(filtered - cop)[t > 0.9].max()
    assert (end > 0.02) if scipy_default else (end < 0.01), end


@pytest.mark.parametrize("with_start", [False, True])
def test_the_contacts_first_impulse_does_not_ring_into_the_filtered_cop(with_start):
    """A replay's first milliseconds, shaped as a stand-walk-stand replay's (its normal force and raw CoP at
    13 instants, then 785 N at -0.18 m): a 4200 N impulse as the soft contacts settle, the raw CoP swinging
    over 25 cm.  Filtered from after the settling window the CoP follows the raw one from there on; filtered
    from the start (the control) the impulse's ringing carries the CoP 8 mm off after the window
    (6 cm with the start reflected about its first sample, SciPy's padding; on that replay, where the ringing
    took the filtered normal force down to 44 N: 1.1 m)."""
    import validate.compare as compare

    t = np.arange(0.0, 1.0, 2.5e-4)
    at = [0, 0.0008, 0.0015, 0.0023, 0.003, 0.0045, 0.006, 0.0082, 0.009, 0.0098, 0.0105, 0.012, 0.0135, 1.0]
    fz = np.interp(t, at, [2534, 4201, 1854, 1358, 748, 572, 474, 443, 287, 276, 611, 692, 694, 785])
    cop = np.interp(t, at, [-0.07, -0.249, -0.255, -0.178, -0.116, -0.083, -0.069, -0.093, -0.001, -0.001,
                            -0.165, -0.186, -0.19, -0.18])
    rec = _force_record(t, fz, cop)
    _, filtered = compare.filtered_force(rec, settle_s=0.0 if with_start else compare.SETTLE_S)
    off = np.abs(filtered - cop)[t > compare.SETTLE_S].max()
    assert (off > 0.005) if with_start else (off < 0.001), off


@pytest.mark.parametrize("first_sample_pivot", [False, True])
def test_a_contact_lost_at_the_settling_windows_end_does_not_shift_the_filtered_cop(first_sample_pivot,
                                                                                     monkeypatch):
    """A replay's start shaped as a climb's down a 0.16 rad slope (68.9 kg): one foot's contacts lost from 19.0
    to 20.3 ms, the normal force 0.11 body weights there and 1.09 after, the raw CoP at -0.53 m there and at
    -0.27 m after.  The filtered record starts inside the loss; reflected about the median of its first 5 ms
    its CoP stays within 1 cm of the raw one from 21 ms on; reflected about its first sample (the control,
    SciPy's odd padding) the reflection is a two-body-weight step and the CoP is off by more than 10 cm (on
    that replay 26 cm, failing ``cop_zmp_max_m``)."""
    import validate.compare as compare

    dt = 2.5e-4
    if first_sample_pivot:
        monkeypatch.setattr(compare, "EDGE_PIVOT_S", dt)
    t = np.arange(0.0, 1.0, dt)
    lost = (t >= 0.019) & (t < 0.0203)
    weight = 68.9 * 9.81
    fz = np.where(lost, 0.11, 1.09 - 0.1 * np.clip(t - 0.0203, 0.0, None)) * weight
    cop = np.where(lost, -0.532, -0.272 + 0.05 * np.sin(2 * np.pi * t))
    rec = _force_record(t, fz, cop)
    _, filtered = compare.filtered_force(rec)
    off = np.abs(filtered - cop)[t > 0.021].max()
    assert (off > 0.1) if first_sample_pivot else (off < 0.01), off


@pytest.mark.parametrize("last_sample_pivot", [False, True])
def test_a_contact_lost_at_the_last_instant_does_not_shift_the_filtered_cop(last_sample_pivot, monkeypatch):
    """A replay's end shaped as a 430 N push's (98.3 kg): about one body weight at the CoP 1.35 m, and at its
    last sample only the contacts lost, 0.06 body weights at 1.63 m.  Reflected about the median of its last
    5 ms the filtered CoP stays within 1 cm of the raw one over its last 10 ms but that sample; reflected
    about the last sample (the control, SciPy's odd padding) it is off by more than 10 cm there (on that
    replay 28 cm, failing ``cop_zmp_max_m``)."""
    import validate.compare as compare

    dt = 2.5e-4
    if last_sample_pivot:
        monkeypatch.setattr(compare, "EDGE_PIVOT_S", dt)
    t = np.arange(0.0, 2.53 + dt / 2, dt)
    weight = 98.3 * 9.81
    fz = (0.98 + 0.02 * np.sin(2 * np.pi * 3 * t)) * weight
    cop = 1.35 + 0.02 * np.sin(2 * np.pi * t)
    fz[-1], cop[-1] = 0.057 * weight, 1.6305
    rec = _force_record(t, fz, cop)
    _, filtered = compare.filtered_force(rec)
    near_end = (t > t[-1] - 0.01) & (t < t[-1] - dt / 2)
    off = np.abs(filtered - cop)[near_end].max()
    assert (off > 0.1) if last_sample_pivot else (off < 0.01), off


@pytest.mark.parametrize("offset_m", [0.0, 0.02])
def test_the_planned_zmp_goes_through_the_measured_cops_filter(offset_m):
    """A plan whose ZMP moves 0.3 m within 10 ms at each stage change while its normal force falls to 0.4 body
    weights there and rises to 2.9 after (as a hurried stand-walk-stand's does: 1.36 m in 1.63 s, 81 kg, its ZMP
    moving at up to 67 m/s where a double support ends), replayed exactly: the filtered CoP equals the planned
    ZMP through the same filter (``filtered_reference``: the planned force and moment filtered, then divided;
    the ZMP filtered directly would not equal it under this varying force), and is about 10 cm off the
    unfiltered ZMP, the filter's smoothing alone, which CoP-ZMP checks against it would measure.  A replay whose CoP
    stays 2 cm ahead of the plan is 2 cm off the filtered plan."""
    from scipy.signal import butter, filtfilt

    import validate.compare as compare

    dt = 2.5e-4
    t = np.arange(0.0, 1.52, dt)
    period = 0.38
    phase = np.mod(t, period)
    s = np.clip((phase - 0.3) / 0.01, 0.0, 1.0)
    zmp = 0.3 * (np.floor(t / period) + s ** 3 * (10 - 15 * s + 6 * s ** 2)) + 0.05 * np.sin(2 * np.pi * t)
    weight = 81.2 * 9.81
    fz = weight * np.interp(phase, [0.0, 0.05, 0.25, 0.3, 0.31, 0.33, 0.38], [1.0, 2.9, 0.8, 0.4, 0.4, 1.6, 1.0])
    rec = _force_record(t, fz, zmp + offset_m)
    rec.grf_ref, rec.zmp_ref = rec.grf.copy(), zmp
    _, cop = compare.filtered_force(rec)
    _, ref = compare.filtered_reference(rec)
    inner = (t > 0.1) & (t < t[-1] - 0.1)
    assert np.abs(cop - ref)[inner].max() == pytest.approx(offset_m, abs=1e-6)
    assert np.abs(cop - rec.zmp_ref - offset_m)[inner].max() > 0.05     # against the unfiltered plan
    b, a = butter(4, compare.FORCE_FILTER_HZ, fs=1.0 / dt)
    assert np.abs(filtfilt(b, a, zmp) - ref)[inner].max() > 0.005      # the ZMP filtered directly: not the same


def test_a_replay_that_reproduces_the_plan_exactly_scores_zero(push_dir):
    """push-250's replay with its measured ground reaction and CoP replaced by the plan's own: every CoP-ZMP
    check and the ground-reaction error are 0 (the plan through the same filter as the measurement); the same
    record scored against the unfiltered plan (the control) is off by the filter's
    smoothing of the plan alone."""
    from dataclasses import replace

    import validate.compare as compare
    from validate.replay import replay

    plan = load_plan(push_dir)
    rec = replay(plan)
    exact = replace(rec, grf=rec.grf_ref.copy(), cop=rec.zmp_ref.copy(), cop_moment=rec.zmp_ref * rec.grf_ref[:, 1])
    metrics = compare.replay_metrics(plan, exact)
    for key in ("cop_zmp_rms_m", "cop_zmp_rms_single_support_m", "cop_zmp_rms_double_support_m", "cop_zmp_max_m",
                "grf_rms_rel_err", "cop_zmp_rms_unfiltered_m"):
        assert metrics[key] < 1e-9, (key, metrics[key])
    _, cop = compare.filtered_force(exact)
    loaded = exact.t > compare.SETTLE_S
    assert np.sqrt(np.mean((cop - rec.zmp_ref)[loaded] ** 2)) > 1e-3       # the control (1.6 mm RMS, 12 max)
    # negative control of the ground-reaction check: the same CoP under a normal force 40 % too large
    heavy = replace(exact, grf=exact.grf * np.array([1.0, 1.4]), cop_moment=exact.cop_moment * 1.4)
    heavy_metrics = compare.replay_metrics(plan, heavy)
    assert heavy_metrics["grf_rms_rel_err"] > compare.VALIDATION_THRESHOLDS["grf_rms_rel_err"]
    assert heavy_metrics["cop_zmp_rms_m"] < 1e-9                        # the CoP itself is still the plan's


def test_a_plan_without_normal_force_at_an_instant_leaves_the_filtered_zmp_defined_elsewhere():
    """Where the planned normal force is 0 (``min_normal_force: 0`` allows it) the planned ZMP is undefined
    (NaN); its moment there is 0, so the filtered plan stays finite at every other instant (a NaN moment would
    spread through the whole filtered record and fail every CoP check)."""
    import validate.compare as compare

    dt = 2.5e-4
    t = np.arange(0.0, 1.0, dt)
    weight = 80.0 * 9.81
    fz = weight * (1.0 + 0.1 * np.sin(2 * np.pi * 2 * t))
    zmp = 0.4 + 0.05 * np.sin(2 * np.pi * t)
    rec = _force_record(t, fz, zmp)
    k = len(t) // 2
    rec.grf_ref = rec.grf.copy()
    rec.grf_ref[k, 1] = 0.0
    rec.zmp_ref = zmp.copy()
    rec.zmp_ref[k] = np.nan
    _, ref = compare.filtered_reference(rec)
    far = np.abs(t - t[k]) > 0.05
    assert np.all(np.isfinite(ref[far]))
    assert np.abs(ref - zmp)[far & (t > 0.1) & (t < t[-1] - 0.1)].max() < 2e-3


def test_a_weaker_controller_is_one_option_away_and_a_far_too_weak_one_fails(push_dir, tmp_path, capsys):
    """``--feedback-gain``: the replay's feedback gains scaled.  Halved, push-250 still passes; at 1 % of them
    the body cannot follow its plan (the control); 0 is refused in one line."""
    from pipeline.app.cli import EXIT_FAILED, main

    half, weak = _copy(push_dir, tmp_path / "half"), _copy(push_dir, tmp_path / "weak")
    assert main(["validate", str(half), "--feedback-gain", "0.5"]) == 0
    assert json.loads((half / "validation.json").read_text())["feedback_gain"] == 0.5
    assert main(["validate", str(weak), "--feedback-gain", "0.01"]) == EXIT_FAILED
    capsys.readouterr()
    assert main(["validate", str(weak), "--feedback-gain", "0"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "--feedback-gain" in err
