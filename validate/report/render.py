"""Offscreen video of a planned or replayed motion in its MJCF model, and the passive viewer.

Frames come from MuJoCo's ``Renderer`` (headless: ``MUJOCO_GL=egl``, or
``osmesa`` when EGL is missing; ``validate.gl.choose_backend`` sets it before
``mujoco`` is first imported, which ``pipeline.app.cli`` does).  A side camera follows the
pelvis; each applied force is drawn as a red arrow at its site (0.6 m per
500 N); a carried object is the model's own box.  The model is the directory's own
``model.xml`` (checkered floor, sky, shadows, a head, left and right limbs in
two colours: ``validate.mjcf``).  Its floor is level and a slope is tilted
gravity, so on a slope each frame is rendered larger and turned by the slope,
then cropped: the ground rises on the page and gravity points down it.  The
stage, the time and the source (plan or replay) are written on every frame
(Pillow, which imageio brings).
Video files are written by imageio (``.mp4`` through its ffmpeg plugin, a
static ffmpeg build from PyPI; ``.gif`` through Pillow): a well-kept library
that needs no system ffmpeg.
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from pipeline.errors import InputError
from validate.mjcf import qpos_index, to_mj
from validate.report.figures import read_replay_arrays

#: Arrow length per newton of load [m/N].
ARROW_M_PER_N = 0.6 / 500.0
SOURCES = ("plan", "replay")
FORMATS = (".mp4", ".gif")
#: The largest frame rate [1/s] and frame side [pixels] a video may ask for (4K; the frame is rendered larger
#: still on a slope, ``_turned_size``).
MAX_FPS = 1000.0
MAX_PIXELS = 4096


def motion_frames(plan, source: str, fps: float) -> tuple[np.ndarray, np.ndarray]:
    """Frame times [s] and coordinates (pipeline order) of the plan's spline or of ``replay.npz``."""
    if source == "plan":
        t = np.arange(0.0, plan.total_time + 1e-12, 1.0 / fps)
        return t, plan.state(t)[0]
    path = Path(plan.directory) / "replay.npz"
    if not path.is_file():
        raise InputError(str(path), "", "missing: run 'gaitzmp validate' first, or use --source plan")

    t_rec, q_rec = read_replay_arrays(path, "t", "q")
    if q_rec.ndim != 2 or q_rec.shape[1] != plan.body.n_coordinates or len(t_rec) != len(q_rec) or len(t_rec) < 2:
        raise InputError(str(path), "q", f"expected (n, {plan.body.n_coordinates}) coordinates with n times")
    t = np.arange(t_rec[0], t_rec[-1] + 1e-12, 1.0 / fps)
    q = np.column_stack([np.interp(t, t_rec, q_rec[:, i]) for i in range(q_rec.shape[1])])
    return t, q


def render_video(plan, output, source: str = "plan", fps: float = 30.0, width: int = 640,
                 height: int = 360) -> dict:
    """Render the motion to ``output`` (.mp4 or .gif); returns frame count, size and pixel statistics."""
    import mujoco

    out = Path(output)
    if out.suffix.lower() not in FORMATS:
        raise InputError("command line", "-o", f"expected a file ending in {' or '.join(FORMATS)}, got {out.name!r}")
    if source not in SOURCES:
        raise InputError("command line", "--source", f"expected one of {', '.join(SOURCES)}, got {source!r}")
    for option, value, high in (("--fps", fps, MAX_FPS), ("--width", width, MAX_PIXELS),
                                ("--height", height, MAX_PIXELS)):
        if not (np.isfinite(value) and 0 < value <= high):
            raise InputError("command line", option, f"expected a number in (0, {high:g}], got {value:g}")
    try:
        import imageio.v2 as imageio
    except ImportError:
        raise InputError("imageio", "", "not installed: videos need the optional extra, "
                         "pip install 'gaitzmp[render]'") from None

    t, q = motion_frames(plan, source, fps)
    model = plan.model
    data = mujoco.MjData(model)
    idx = qpos_index(model, plan.body)
    ix, iy = (plan.body.coordinate_index(c) for c in ("pelvis_x", "pelvis_y"))
    stage_of = plan.stage_at(np.clip(t, 0.0, plan.total_time))
    slope = float(plan.scenario.slope)
    big_w, big_h = _turned_size(width, height, slope)
    model.vis.global_.offwidth = max(int(model.vis.global_.offwidth), big_w)
    model.vis.global_.offheight = max(int(model.vis.global_.offheight), big_h)
    try:
        renderer = mujoco.Renderer(model, big_h, big_w)
    except Exception as exc:                        # no GL context: EGL/OSMesa libraries missing
        raise InputError("MUJOCO_GL=" + os.environ.get("MUJOCO_GL", ""), "",
                         f"offscreen rendering unavailable ({str(exc).splitlines()[0] if str(exc) else exc!r}); "
                         "install libegl1 libegl-mesa0 libgl1-mesa-dri, or libosmesa6 with MUJOCO_GL=osmesa") from None
    camera = mujoco.MjvCamera()
    camera.type = mujoco.mjtCamera.mjCAMERA_FREE
    camera.azimuth, camera.elevation, camera.distance = 90.0, -8.0, 3.6
    camera.distance *= big_h / height              # the larger frame at the same scale: the crop is not a zoom
    tmp = out.with_name(f".{out.stem}.partial{out.suffix}")
    stats = []
    try:
        kwargs = {"fps": fps} if out.suffix.lower() == ".mp4" else {"duration": 1.0 / fps, "loop": 0}
        if out.suffix.lower() == ".mp4":
            kwargs.update(codec="libx264", quality=7, macro_block_size=8)
        with imageio.get_writer(tmp, **kwargs) as writer:
            for k in range(len(t)):
                data.qpos[idx] = q[k]
                mujoco.mj_forward(model, data)
                camera.lookat[:] = (q[k, ix], 0.0, max(0.6, 0.55 * q[k, iy] + 0.3))
                renderer.update_scene(data, camera)
                _draw_loads(renderer.scene, model, data, plan.scenario.loads)
                frame = _turned(renderer.render(), slope, width, height)
                st = plan.stages[stage_of[k]]
                caption = f"{plan.scenario.name}  {source}   t {t[k]:5.2f} s   stage {stage_of[k]}: {st.name}"
                frame = _caption(frame, caption)
                stats.append(float(frame.std()))
                writer.append_data(frame)
        os.replace(tmp, out)
    finally:
        renderer.close()
        if tmp.exists():
            tmp.unlink()
    return {"frames": len(t), "width": width, "height": height, "fps": fps, "source": source,
            "min_pixel_std": float(min(stats)) if stats else 0.0}


def _turned_size(width: int, height: int, slope: float) -> tuple[int, int]:
    """The render size whose centre, turned by ``slope`` [rad], still fills ``width x height`` pixels."""
    if slope == 0.0:
        return width, height
    c, s = abs(np.cos(slope)), abs(np.sin(slope))
    return int(np.ceil(width * c + height * s)) + 2, int(np.ceil(width * s + height * c)) + 2


def _turned(frame: np.ndarray, slope: float, width: int, height: int) -> np.ndarray:
    """``frame`` turned counter-clockwise by ``slope`` [rad] about its centre, cropped to ``width x height``."""
    if slope == 0.0:
        return frame
    from PIL import Image

    img = Image.fromarray(frame).rotate(np.degrees(slope), resample=Image.Resampling.BICUBIC)
    w, h = img.size
    left, top = (w - width) // 2, (h - height) // 2
    return np.asarray(img.crop((left, top, left + width, top + height)))


def _caption(frame: np.ndarray, text: str) -> np.ndarray:
    """The frame with ``text`` written on a dark band along its top."""
    from PIL import Image, ImageDraw

    img = Image.fromarray(frame)
    draw = ImageDraw.Draw(img)
    size = max(11, frame.shape[0] // 24)
    try:
        from PIL import ImageFont

        font = ImageFont.load_default(size=size)
    except (TypeError, OSError):            # an old Pillow without sized default fonts
        font = None
    draw.rectangle((0, 0, frame.shape[1], int(size * 1.6)), fill=(20, 24, 30))
    draw.text((8, int(size * 0.25)), text, fill=(240, 240, 240), font=font)
    return np.asarray(img)


def _draw_loads(scene, model, data, loads) -> None:
    """Append one red arrow per applied force to a scene (force direction, length by magnitude); a carried
    object is a body of the model and drawn by it."""
    import mujoco


    for load in loads:
        if load.mass:
            continue
        force = np.array(to_mj(load.force), float)
        norm = np.linalg.norm(force)
        if norm == 0 or scene.ngeom >= scene.maxgeom:
            continue
        start = data.site_xpos[model.site(load.point).id].copy()
        end = start + force / norm * max(0.05, norm * ARROW_M_PER_N)
        geom = scene.geoms[scene.ngeom]
        mujoco.mjv_initGeom(geom, mujoco.mjtGeom.mjGEOM_ARROW, np.zeros(3), np.zeros(3), np.eye(3).ravel(),
                            np.array([0.85, 0.1, 0.1, 1.0], np.float32))
        mujoco.mjv_connector(geom, mujoco.mjtGeom.mjGEOM_ARROW, 0.025, start, end)
        scene.ngeom += 1


def has_display() -> bool:
    """Whether an on-screen window can be opened (an X11 or Wayland display is set)."""
    return bool(os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY"))


def view(plan, speed: float = 1.0) -> None:  # pragma: no cover - needs a screen
    """Play the planned motion in MuJoCo's passive viewer, looping, until the window is closed."""
    import time

    import mujoco
    import mujoco.viewer


    model = plan.model
    data = mujoco.MjData(model)
    idx = qpos_index(model, plan.body)
    start = time.perf_counter()
    with mujoco.viewer.launch_passive(model, data) as viewer:
        while viewer.is_running():
            t = ((time.perf_counter() - start) * speed) % plan.total_time
            data.qpos[idx] = plan.state(np.array([t]))[0][0]
            mujoco.mj_forward(model, data)
            viewer.sync()
            time.sleep(1.0 / 60.0)
