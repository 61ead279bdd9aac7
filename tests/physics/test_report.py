"""See the motion: report figures, videos, exports, the viewer's no-display path."""

from __future__ import annotations

import sys
from html.parser import HTMLParser

import numpy as np
import pytest

from pipeline.app.run import write_run
from pipeline.errors import InputError
from tests.optimized import optimized
from validate.plan import load_plan

pytestmark = pytest.mark.slow           # optimizes whole scenarios (see pyproject markers)


@pytest.fixture(scope="module")
def push_run(tmp_path_factory):
    """push-250 optimized and validated (so replay.npz exists)."""
    from pipeline.app.cli import main

    out = tmp_path_factory.mktemp("push")
    write_run(optimized("push-250"), out)
    assert main(["validate", str(out)]) == 0
    return out


def _image_std(path) -> float:
    import matplotlib.image as mpimg

    img = mpimg.imread(path)
    return float(img[..., :3].std())


def test_report_draws_four_figures_that_are_not_blank(push_run, capsys):
    from pipeline.app.cli import main

    assert main(["report", str(push_run)]) == 0
    for name in ("frames.png", "zmp.png", "joints.png", "torques.png"):
        assert (push_run / name).stat().st_size > 10_000
        assert _image_std(push_run / name) > 0.05, name
    assert "frames.png" in capsys.readouterr().out


def test_the_joint_figures_run_over_the_gait_cycle_of_a_steady_task_and_over_time_at_rest(push_run, tmp_path):
    """push-250 is steady: x is % of the gait cycle, 0 at its first right heel strike (the start of RDS) and 100
    at the next; a pickup from rest to rest keeps time."""
    import dataclasses

    from pipeline.files.motion import load_motion
    from validate.report.figures import gait_axis

    motion = load_motion(push_run)
    axis, label = gait_axis(motion)
    strikes = [motion.stage_times[j] for j, st in enumerate(motion.stages) if st.kind == "RDS"]
    assert label.startswith("% of the gait cycle (0: right heel strike")
    np.testing.assert_allclose(axis(np.array(strikes[:2])), [0.0, 100.0], atol=1e-9)
    rest = dataclasses.replace(motion, scenario=dataclasses.replace(motion.scenario, boundary_states=("rest", "rest")))
    axis, label = gait_axis(rest)
    assert label == "t [s]" and axis(np.array([0.7]))[0] == 0.7


def test_run_ends_with_the_report(tmp_path):
    from pipeline.app.cli import main

    assert main(["run", "walk", "-o", str(tmp_path), "--quiet"]) == 0
    assert (tmp_path / "frames.png").is_file() and (tmp_path / "replay.npz").is_file()


def test_without_matplotlib_a_one_line_message_says_how_to_get_it(monkeypatch):
    from validate.report.figures import require_matplotlib

    monkeypatch.setitem(sys.modules, "matplotlib", None)
    with pytest.raises(InputError) as err:
        require_matplotlib()
    assert "pip install 'gaitzmp[plot]'" in str(err.value) and "\n" not in str(err.value)


@pytest.mark.parametrize("suffix,source", [(".mp4", "plan"), (".gif", "replay")])
def test_render_writes_video_frames_that_are_not_blank(push_run, tmp_path, suffix, source):
    import imageio.v2 as imageio

    from validate.report.render import render_video

    out = tmp_path / f"motion{suffix}"
    info = render_video(load_plan(push_run), out, source=source, fps=8, width=200, height=120)
    frames = [np.asarray(f) for f in imageio.get_reader(out)]
    assert len(frames) == info["frames"] >= 8
    assert all(f[..., :3].std() > 5.0 for f in frames)                 # not blank
    # the body moved (not first vs last: a steady gait ends in its start pose, the camera following it)
    assert max(np.abs(frames[0].astype(float) - f.astype(float)).mean() for f in frames) > 1.0
    assert not list(tmp_path.glob(".*partial*"))


def test_render_refuses_a_replay_that_was_never_run(tmp_path):
    from validate.report.render import render_video

    write_run(optimized("walk"), tmp_path)
    with pytest.raises(InputError, match="replay.npz: missing"):
        render_video(load_plan(tmp_path), tmp_path / "m.mp4", source="replay")


def test_mot_export_reads_back_with_header_degrees_and_values(push_run):
    from pipeline.app.cli import main
    from validate.report.export import read_mot

    assert main(["export", str(push_run), "--format", "mot", "--rate", "50"]) == 0
    header, columns, data = read_mot(push_run / "motion.mot")
    plan = load_plan(push_run)
    assert header["inDegrees"] == "yes" and int(header["nRows"]) == len(data)
    assert int(header["nColumns"]) == len(columns) == 14
    assert columns == ["time", *plan.body.coordinates]
    assert np.isclose(data[-1, 0], plan.total_time) and np.allclose(np.diff(data[:-1, 0]), 0.02)
    q = plan.state(data[:, 0])[0]
    hinge = [i for i, k in enumerate(plan.body.kinds) if k == "hinge"]
    assert np.allclose(data[:, 1 + np.array(hinge)], np.degrees(q[:, hinge]), atol=1e-6)
    assert np.allclose(data[:, 1:3], q[:, :2], atol=1e-9)                 # translations stay in metres


def test_mot_export_in_opensims_names_signs_and_frame(push_run, tmp_path):
    """``--names opensim``: the columns of OpenSim's gait models, with the signs the docstring of
    ``validate.report.opensim`` states: the knee negative in flexion (so at most 0 throughout, the swing
    included), the hips and ankles as the plan's angles, the pelvis tilt the trunk's from the gravity-vertical,
    lumbar extension 0."""
    from pipeline.app.cli import main
    from validate.report.export import read_mot

    assert main(["export", str(push_run), "--format", "mot", "--names", "opensim"]) == 0
    header, columns, data = read_mot(push_run / "motion_opensim.mot")
    assert columns == ["time", "pelvis_tx", "pelvis_ty", "hip_flexion_r", "knee_angle_r", "ankle_angle_r",
                       "hip_flexion_l", "knee_angle_l", "ankle_angle_l", "pelvis_tilt", "arm_flex_r", "elbow_flex_r",
                       "arm_flex_l", "elbow_flex_l", "lumbar_extension"]
    col = {name: data[:, k] for k, name in enumerate(columns)}
    plan = load_plan(push_run)
    q = plan.state(data[:, 0])[0]
    ix = plan.body.coordinate_index
    assert col["knee_angle_r"].max() <= 0.0 and col["knee_angle_l"].max() <= 0.0 and col["knee_angle_r"].min() < -40
    np.testing.assert_allclose(col["hip_flexion_r"], np.degrees(q[:, ix("r_hip")]), atol=1e-6)
    np.testing.assert_allclose(col["ankle_angle_l"], np.degrees(q[:, ix("l_ankle")]), atol=1e-6)
    assert col["pelvis_tilt"].max() < 0.0                          # push-250 leans forward: tilted forward
    assert not col["lumbar_extension"].any()


def test_opensims_frame_is_the_gravity_frame_on_a_slope():
    """On a slope the pelvis tilt is the trunk's angle from the gravity-vertical and the translations turn with
    the ground: a body standing upright on a 0.2 rad slope (trunk -0.2 in the ground frame) is upright in
    OpenSim, and a point 1 m along the slope is (cos 0.2, sin 0.2); a body without OpenSim names is refused."""
    from validate.report.opensim import opensim_columns

    coordinates = ("pelvis_x", "pelvis_y", "trunk", "r_knee")
    names, values, angles = opensim_columns(np.array([[1.0, 0.0, -0.2, -0.5]]), coordinates, 0.2)
    assert names == ["pelvis_tx", "pelvis_ty", "pelvis_tilt", "knee_angle_r", "lumbar_extension"]
    np.testing.assert_allclose(values[0], [np.cos(0.2), np.sin(0.2), 0.0, -0.5, 0.0], atol=1e-15)
    assert angles == [False, False, True, True, True]
    with pytest.raises(InputError, match="no OpenSim name for the body's coordinate 'neck'"):
        opensim_columns(np.zeros((1, 4)), ("pelvis_x", "pelvis_y", "trunk", "neck"), 0.0)


def test_csv_export_is_the_spline_at_the_requested_rate(push_run, tmp_path):
    from pipeline.app.cli import main

    out = tmp_path / "m.csv"
    assert main(["export", str(push_run), "--format", "csv", "--rate", "333", "-o", str(out)]) == 0
    data = np.loadtxt(out, delimiter=",", skiprows=1)
    plan = load_plan(push_run)
    q, qd, _ = plan.state(data[:, 0])
    assert np.allclose(np.diff(data[:-1, 0]), 1 / 333)
    assert np.allclose(data[:, 1:14], q) and np.allclose(data[:, 14:27], qd)


def test_export_refuses_a_bad_rate(push_run, capsys):
    from pipeline.app.cli import main

    assert main(["export", str(push_run), "--format", "csv", "--rate", "0"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "--rate" in err
    assert main(["export", str(push_run), "--format", "csv", "--names", "opensim"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "--names" in err and "--format mot" in err


def test_view_without_a_display_says_so(push_run, monkeypatch, capsys):
    from pipeline.app.cli import main

    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    assert main(["view", str(push_run)]) == 2
    assert "no display" in capsys.readouterr().err


def test_the_gl_backend_prefers_egl_then_osmesa_and_keeps_the_users_choice(monkeypatch):
    import ctypes.util

    from validate.gl import choose_backend

    for var in ("MUJOCO_GL", "DISPLAY", "WAYLAND_DISPLAY"):
        monkeypatch.delenv(var, raising=False)
    found = {"EGL": None, "OSMesa": "libOSMesa.so.8"}
    monkeypatch.setattr(ctypes.util, "find_library", lambda name: found.get(name))
    assert choose_backend() == "osmesa"
    monkeypatch.delenv("MUJOCO_GL")
    found["EGL"] = "libEGL.so.1"
    assert choose_backend() == "egl"
    monkeypatch.setenv("MUJOCO_GL", "glfw")
    assert choose_backend() == "glfw"
    monkeypatch.delenv("MUJOCO_GL")
    monkeypatch.setenv("DISPLAY", ":0")
    assert choose_backend() is None


def test_realism_figure_draws_a_figure_without_data(tmp_path):
    """A realism value written as null (strict JSON for NaN: no data) is drawn as missing, not a crash."""
    from types import SimpleNamespace

    from validate.report.figures import realism_figure

    motion = SimpleNamespace(scenario=SimpleNamespace(name="t"))
    figures = {"knee_swing_peak": {"value": None, "unit": "deg", "range": [50.0, 70.0], "outside": None},
               "cadence": {"value": 100.0, "unit": "1/min", "range": [90.0, 120.0], "outside": False}}
    realism_figure(motion, figures, tmp_path / "realism.png")
    assert (tmp_path / "realism.png").stat().st_size > 0


class _Page(HTMLParser):
    """What a browser would load and show of report.html: images, external references, table rows by class."""

    def __init__(self) -> None:
        super().__init__()
        self.images, self.external, self.rows = [], [], {}
        self._table, self._row, self._cell = None, None, None

    def handle_starttag(self, tag, attrs):
        a = dict(attrs)
        if tag == "img":
            self.images.append(a.get("src", ""))
        for key in ("src", "href"):
            if key in a and not a[key].startswith("data:"):
                self.external.append(a[key])
        if tag in ("link", "script", "iframe", "object"):
            self.external.append(tag)
        if tag == "table":
            self._table = a.get("class", "")
        elif tag == "tr":
            self._row = []
        elif tag == "td" and self._row is not None:
            self._cell = ""

    def handle_data(self, data):
        if self._cell is not None:
            self._cell += data

    def handle_endtag(self, tag):
        if tag == "td" and self._row is not None and self._cell is not None:
            self._row.append(self._cell.strip())
            self._cell = None
        elif tag == "tr" and self._row:
            self.rows.setdefault(self._table, []).append(self._row)
            self._row = None
        elif tag == "table":
            self._table = None


def test_report_html_embeds_every_figure_and_lists_every_check(push_run):
    """One self-contained page: every PNG of the directory embedded (the same bytes), nothing loaded
    from elsewhere, every MuJoCo check with its value, threshold and verdict, every realism figure."""
    import base64
    import json

    from pipeline.app.cli import main

    assert main(["report", str(push_run)]) == 0
    page = _Page()
    page.feed((push_run / "report.html").read_text(encoding="utf-8"))
    page.close()
    assert page.external == []
    pngs = sorted(p.name for p in push_run.glob("*.png"))
    assert len(pngs) == 5 and len(page.images) == 5
    embedded = {base64.b64decode(src.split(",", 1)[1]) for src in page.images
                if src.startswith("data:image/png;base64,")}
    assert embedded == {(push_run / name).read_bytes() for name in pngs}
    validation = json.loads((push_run / "validation.json").read_text())
    listed = {row[0]: row for row in page.rows["checks"]}
    assert set(listed) == set(validation["checks"])
    for name, check in validation["checks"].items():
        info = check["passed"] is None or check["threshold"] is None        # null threshold: no limit
        verdict = "info" if info else "pass" if check["passed"] else "FAIL"
        assert listed[name][3] == verdict, name
        value = check["value"]
        if isinstance(value, bool) or value is None:                          # fell, replay_completed; null
            assert listed[name][1] == {True: "true", False: "false", None: "null"}[value], name
        else:
            assert float(listed[name][1]) == pytest.approx(value, rel=1e-3), name
    assert listed["contact_friction_max"][3] == "info"
    realism = json.loads((push_run / "result.json").read_text())["realism"]
    assert {row[0] for row in page.rows["realism"]} == set(realism)


def test_report_html_reads_top_down_a_verdict_then_the_key_figures_then_the_tables(push_run):
    """The first line says the verdict (converged and at which of IPOPT's levels, validated, realism, strength);
    the chronophotograph, the ZMP and the joint moments come before any table, each with a caption that says
    what to look at; a key-value table has no empty header row."""
    from pipeline.app.cli import main

    assert main(["report", str(push_run)]) == 0
    text = (push_run / "report.html").read_text(encoding="utf-8")
    verdict = text[text.index('<p class="verdict">'):text.index("</p>", text.index('<p class="verdict">'))]
    assert "converged" in verdict and ("acceptable level" in verdict or "to its tolerance" in verdict)
    assert "validated in MuJoCo" in verdict and "judged realism figures outside" in verdict
    key, tables = text.index("<h2>Key figures</h2>"), text.index("<h2>Scenario</h2>")
    assert text.index('<p class="verdict">') < key < tables
    order = [text.index(f'alt="{name}"') for name in ("frames.png", "zmp.png", "torques.png", "joints.png")]
    assert order == sorted(order) and order[2] < text.index("<h2>More figures</h2>") < order[3]
    assert "the validation&#x27;s CoP checks measure" in text                 # escaped as HTML
    assert "<thead><tr><th></th><th></th></tr></thead>" not in text


def test_report_html_without_validation_says_so(tmp_path):
    from pipeline.app.cli import main

    write_run(optimized("push-250"), tmp_path)
    assert main(["report", str(tmp_path), "--frames", "overlay"]) == 0
    text = (tmp_path / "report.html").read_text()
    assert "Not validated" in text and "checks" not in _parsed(text).rows


def _parsed(text: str) -> _Page:
    page = _Page()
    page.feed(text)
    return page


def test_report_html_lists_a_failed_solves_causes_and_limits(tmp_path, capsys):
    """A run that did not converge: the page lists its diagnosis and binding limits (escaped), as ``optimize``
    printed them; a converged run's page has neither; a diagnosis that is not a list of sentences is refused
    with the file and the field."""
    import json

    from pipeline.app.cli import main
    from pipeline.scenario.reader import load_scenario
    from pipeline.scenario.record import to_dict as scenario_to_dict
    from validate.report.html import write_html

    result = {"status": "infeasible", "converged": False, "diagnosis": ["the ZMP <leaves> the foot", "second"],
              "binding": ["SS stages 5 last the shortest"],
              "scenario": json.loads(json.dumps(scenario_to_dict(load_scenario("push-250"))))}
    text = write_html(tmp_path, result, None, []).read_text()
    assert "<h3>Likely causes</h3><ul><li>the ZMP &lt;leaves&gt; the foot</li><li>second</li></ul>" in text
    assert "<h3>At a limit</h3><ul><li>SS stages 5 last the shortest</li></ul>" in text
    done = write_html(tmp_path, {**result, "converged": True, "status": "converged"}, None, []).read_text()
    assert "Likely causes" not in done and "At a limit" not in done

    write_run(optimized("push-250"), tmp_path / "run")
    path = tmp_path / "run" / "result.json"
    doc = json.loads(path.read_text())
    doc["diagnosis"] = "not a list"
    path.write_text(json.dumps(doc))
    capsys.readouterr()
    assert main(["report", str(tmp_path / "run")]) == 2
    err = capsys.readouterr().err.strip()
    assert "result.json: diagnosis: expected a list of sentences" in err and len(err.splitlines()) == 1, err
