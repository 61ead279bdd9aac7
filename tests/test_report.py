"""See the motion: report figures, videos, exports, the viewer's no-display path."""

from __future__ import annotations

import sys

import numpy as np
import pytest

from pipeline.errors import InputError
from tests.optimized import optimized
from validate.mjcf import write_run
from validate.plan import load_plan

pytestmark = pytest.mark.slow           # optimizes whole scenarios (see pyproject markers)


@pytest.fixture(scope="module")
def push_run(tmp_path_factory):
    """push-250 optimized and validated (so replay.npz exists)."""
    from pipeline.cli import main

    out = tmp_path_factory.mktemp("push")
    write_run(optimized("push-250"), out)
    assert main(["validate", str(out)]) == 0
    return out


def _image_std(path) -> float:
    import matplotlib.image as mpimg

    img = mpimg.imread(path)
    return float(img[..., :3].std())


def test_report_draws_four_figures_that_are_not_blank(push_run, capsys):
    from pipeline.cli import main

    assert main(["report", str(push_run)]) == 0
    for name in ("frames.png", "zmp.png", "joints.png", "torques.png"):
        assert (push_run / name).stat().st_size > 10_000
        assert _image_std(push_run / name) > 0.05, name
    assert "frames.png" in capsys.readouterr().out


def test_run_ends_with_the_report(tmp_path):
    from pipeline.cli import main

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
    from pipeline.cli import main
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


def test_csv_export_is_the_spline_at_the_requested_rate(push_run, tmp_path):
    from pipeline.cli import main

    out = tmp_path / "m.csv"
    assert main(["export", str(push_run), "--format", "csv", "--rate", "333", "-o", str(out)]) == 0
    data = np.loadtxt(out, delimiter=",", skiprows=1)
    plan = load_plan(push_run)
    q, qd, _ = plan.state(data[:, 0])
    assert np.allclose(np.diff(data[:-1, 0]), 1 / 333)
    assert np.allclose(data[:, 1:14], q) and np.allclose(data[:, 14:27], qd)


def test_export_refuses_a_bad_rate(push_run, capsys):
    from pipeline.cli import main

    assert main(["export", str(push_run), "--format", "csv", "--rate", "0"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "--rate" in err


def test_view_without_a_display_says_so(push_run, monkeypatch, capsys):
    from pipeline.cli import main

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
