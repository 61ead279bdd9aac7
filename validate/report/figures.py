"""Figures of a planned motion: chronophotograph, ZMP band, coordinates, torques, realism.

Matplotlib is an optional extra (``pip install 'gaitzmp[plot]'``); without it
``require_matplotlib`` raises an InputError that says how to get it.  Every
figure is drawn from the files of an output directory only (``solution.npz``,
``result.json``, ``trajectory.csv``, and ``validation.json`` when present).
"""

from __future__ import annotations

import zipfile
from pathlib import Path

import numpy as np

from pipeline.analysis.anatomy import anatomical_angles, anatomical_moments
from pipeline.errors import InputError
from pipeline.files.formats import check_format_version
from pipeline.model.kinematics import Kinematics
from pipeline.model.stepping import support_points
from pipeline.model.torques import joint_torques
from pipeline.model.zmp import ZMPModel
from pipeline.schema import describe
from validate.report.chrono import chronophotograph
from validate.report.html import write_html
from validate.report.mpl import require_matplotlib
from validate.report.mpl import save_figure as _save


def _stage_shading(ax, motion, axis=None):
    """Shade single-support stages and name every stage along the top of ``ax``; ``axis`` maps times [s] to
    the panel's x (``gait_axis``; None: time itself)."""
    edges = motion.stage_times if axis is None else axis(motion.stage_times)
    for j, st in enumerate(motion.stages):
        if st.support == "SS":
            ax.axvspan(edges[j], edges[j + 1], color="0.92", zorder=0)
        ax.text(0.5 * (edges[j] + edges[j + 1]), 1.0, st.name, transform=ax.get_xaxis_transform(),
                ha="center", va="bottom", fontsize=7)


def gait_axis(motion):
    """The x axis of the joint figures: % of the gait cycle for a periodic (steady) task, from the first right
    heel strike (the start of a stage with the right heel down after one without it; the left heel when the
    right lands only once), a cycle lasting until the same heel lands again; time [s] for a task that starts or
    ends at rest, or one with fewer than two strikes of a heel.  Returns (times -> x, the axis label)."""
    if tuple(motion.scenario.boundary_states) == ("steady", "steady"):
        sts, edges = motion.stages, motion.stage_times
        for side, heel in (("right", "RH"), ("left", "LH")):
            strikes = [edges[j] for j in range(1, len(sts))
                       if heel in sts[j].contact and heel not in sts[j - 1].contact]
            if len(strikes) >= 2:
                t0, cycle = strikes[0], strikes[1] - strikes[0]
                return (lambda t, t0=t0, cycle=cycle: 100.0 * (np.asarray(t, float) - t0) / cycle,
                        f"% of the gait cycle (0: {side} heel strike, a cycle {cycle:.2f} s)")
    return (lambda t: np.asarray(t, float)), "t [s]"


def frames_figure(motion, path: Path, layout: str = "spread") -> None:
    """``frames.png``: the chronophotograph (``validate.report.chrono``), frames spread along the ground or
    (``layout="overlay"``) at their true places."""

    chronophotograph(motion, path, layout)


def zmp_figure(motion, path: Path, validation: dict | None = None, replay=None) -> None:
    """``zmp.png``: x_ZMP in its base-of-support band over time, stages shaded; the replay's CoP if given."""

    plt = require_matplotlib()
    body, sc = motion.body, motion.scenario
    kin = Kinematics(body)
    t = np.linspace(0.0, motion.total_time, max(200, int(motion.total_time * 500)))
    q, qd, qdd = motion.state(t)
    zmp = ZMPModel.on_slope(kin, sc.slope, sc.loads).evaluate(q, qd, qdd).x
    trailing, leading = support_points(motion.stages, motion.stage_at(t), body.foot_points)
    pos = kin.evaluate(q).pos
    rows = np.arange(len(t))
    lo = pos[rows, [kin.index[p] for p in trailing], 0]
    hi = pos[rows, [kin.index[p] for p in leading], 0]
    fig, ax = plt.subplots(figsize=(10, 4))
    _stage_shading(ax, motion)
    ax.fill_between(t, lo, hi, color="tab:green", alpha=0.25, label="base of support")
    ax.plot(t, zmp, color="k", lw=1.2, label="predicted ZMP")
    if replay is not None:
        settle = float((validation or {}).get("settle_s", 0.0))     # the contacts' start-up, not measured
        keep = replay[0] > settle
        if replay[2] is not None:
            ax.plot(replay[0][keep], replay[2][keep], color="0.45", lw=0.8, ls="--",
                    label="predicted ZMP, filtered as the CoP (what the checks compare)")
        ax.plot(replay[0][keep], replay[1][keep], color="tab:red", lw=0.8, alpha=0.8,
                label="simulated CoP (filtered)")
    title = f"{sc.name}: ZMP along the ground"
    if validation:
        checks = validation.get("checks", {})
        rms = checks.get("cop_zmp_rms_m", {}).get("value")
        if rms is not None:
            title += f"; replay CoP-ZMP RMS {100 * rms:.2f} cm, {'passed' if validation.get('passed') else 'FAILED'}"
    ax.set_title(title, fontsize=9, pad=14)
    ax.set_xlabel("t [s]")
    ax.set_ylabel("x [m] (ground frame)")
    ax.legend(fontsize=8, loc="upper left")
    fig.tight_layout()
    _save(fig, path)


def series_figure(motion, t, columns: dict, title: str, path: Path, axis=None, xlabel: str = "t [s]",
                  guides: dict | None = None) -> None:
    """A grid of series (``joints.png``, ``torques.png``), stages shaded in each panel: ``columns`` maps each
    panel's name to (its title with unit, values (n,)) at the times ``t``; ``axis`` maps times to x (``gait_axis``);
    ``guides`` maps a panel's name to values drawn as dashed lines (a joint's strength)."""
    plt = require_matplotlib()
    names = list(columns)
    ncol = 3
    nrow = int(np.ceil(len(names) / ncol))
    x = t if axis is None else axis(t)
    fig, axes = plt.subplots(nrow, ncol, figsize=(12, 2.2 * nrow), sharex=True, squeeze=False)
    for ax, name in zip(axes.ravel()[: len(names)], names, strict=True):
        _stage_shading(ax, motion, axis)
        label, values = columns[name]
        ax.plot(x, values, lw=1.0)
        for level in (guides or {}).get(name, ()):
            ax.axhline(level, color="tab:red", ls="--", lw=0.8)
        ax.axhline(0.0, color="0.6", lw=0.5)
        ax.set_title(label, fontsize=8, pad=13)
        ax.tick_params(labelsize=7)
    for ax in axes.ravel()[len(names):]:
        ax.set_visible(False)
    for col in range(ncol):                       # the x axis under the last panel of every column
        last = max((r for r in range(nrow) if r * ncol + col < len(names)), default=None)
        if last is not None:
            axes[last, col].tick_params(labelbottom=True)
            axes[last, col].set_xlabel(xlabel, fontsize=8)
    fig.suptitle(title, fontsize=10)
    # fixed margins: tight_layout measured every tick label of every panel, 1.1 s a figure of this kind
    fig.subplots_adjust(left=0.05, right=0.99, bottom=0.5 / (2.2 * nrow), top=1.0 - 0.75 / (2.2 * nrow),
                        hspace=0.85, wspace=0.18)
    _save(fig, path)


def _realism_figures(figures, path: Path) -> dict:
    """result.json's ``realism`` section (``pipeline.analysis.realism``) checked for what the figure and the page read:
    per figure a mapping with ``value`` (a number or null), ``unit`` (text), ``range`` (null or [low, high],
    low < high) and ``outside`` (true, false or null); {} when absent.  Anything else is an InputError naming
    the field."""
    if figures is None:
        return {}
    if not isinstance(figures, dict):
        raise InputError(str(path), "realism", f"expected a mapping of figure name to its figure, got "
                         f"{describe(figures)}")

    def number(x) -> bool:
        return isinstance(x, (int, float)) and not isinstance(x, bool)

    for name, f in figures.items():
        field = f"realism.{name}"
        if not isinstance(f, dict) or not {"value", "unit", "range", "outside"} <= set(f):
            raise InputError(str(path), field, f"expected a mapping with value, unit, range and outside, got "
                             f"{describe(f)}")
        if f["value"] is not None and not number(f["value"]):
            raise InputError(str(path), f"{field}.value", f"expected a number or null, got {describe(f['value'])}")
        if not isinstance(f["unit"], str):
            raise InputError(str(path), f"{field}.unit", f"expected text, got {describe(f['unit'])}")
        band = f["range"]
        if band is not None and not (isinstance(band, list) and len(band) == 2 and all(map(number, band))
                                     and np.all(np.isfinite(band)) and band[0] < band[1]):
            raise InputError(str(path), f"{field}.range", f"expected null or [low, high] with low < high, got "
                             f"{describe(band)}")
        if f["outside"] is not None and not isinstance(f["outside"], bool):
            raise InputError(str(path), f"{field}.outside", f"expected true, false or null, got "
                             f"{describe(f['outside'])}")
    return figures


def realism_figure(motion, figures: dict, path: Path) -> None:
    """realism.png: each realism figure (``pipeline.analysis.realism``) against its normative range.

    One row per figure with a range, on one scale for all: the range is the grey band from 0 to 1, a value
    ``(value - low) / (high - low)`` band widths along it, so "a bit out" and "far out" look as they are (a
    value beyond the panel is drawn at its edge with an arrow and its distance).  Red: outside, green: inside,
    grey: not judged for this task (``pipeline.analysis.realism.judged``: walking norms under a load or on a
    slope, arm swing with the hands holding something), with why.
    """
    import matplotlib.pyplot as plt

    rows = [(name, f) for name, f in figures.items() if f["range"] is not None]
    widths = [(float(f["value"]) - f["range"][0]) / (f["range"][1] - f["range"][0]) for _, f in rows
              if f["value"] is not None and np.isfinite(float(f["value"]))]
    left = max(min([-0.5, *[w - 0.3 for w in widths]]), -8.0)
    right = min(max([1.5, *[w + 0.3 for w in widths]]), 9.0)
    fig, ax = plt.subplots(figsize=(10, 0.32 * len(rows) + 1.4))
    for k, (_, f) in enumerate(rows):
        lo, hi = f["range"]
        value = np.nan if f["value"] is None else float(f["value"])       # null in result.json: no data
        x = (value - lo) / (hi - lo) if np.isfinite(value) else np.nan
        judged = f["outside"] is not None
        colour = "0.6" if not judged else "crimson" if f["outside"] else "seagreen"
        ax.barh(k, 1.0, left=0.0, color="0.88", height=0.6)
        shown = float(np.clip(x, left, right)) if np.isfinite(x) else np.nan
        ax.plot(shown, k, "<" if x < left else ">" if x > right else "o", color=colour)
        text = f"{value:.3g} {f['unit']}  [{lo:g}, {hi:g}]"
        if judged and f["outside"] and np.isfinite(x):
            text += f"  {x - 1.0 if x > 1.0 else x:+.2f} range widths out"
        if not judged:
            text += "  not judged: " + str(f.get("note", "no verdict for this task"))
        ax.text(right + 0.1 * (right - left), k, text, va="center", fontsize=7, color="0.35" if not judged else "k")
    ax.set_yticks(range(len(rows)), [name for name, _ in rows], fontsize=7)
    ax.set_xlim(left, right + 1.6 * (right - left))
    ax.set_xticks(sorted({left, 0.0, 1.0, right}), [f"{left:.1f}", "low", "high", f"{right:.1f}"], fontsize=7)
    ax.set_xlabel("position in the normative range, in range widths (0: its low end, 1: its high end)", fontsize=8)
    ax.axvline(0.0, color="0.7", lw=0.5)
    ax.axvline(1.0, color="0.7", lw=0.5)
    ax.invert_yaxis()
    judged_n = sum(f["outside"] is not None for _, f in rows)
    out = sum(bool(f["outside"]) for _, f in rows)
    ax.set_title(f"{motion.scenario.name}: {out} of {judged_n} judged figures outside their ranges "
                 f"(red: outside, green: inside, grey: not judged for this task)", fontsize=9)
    fig.tight_layout()
    _save(fig, path)


def read_replay_arrays(path: Path, *keys: str) -> tuple[np.ndarray, ...]:
    """The arrays ``keys`` of a replay.npz (``validate.compare.write_replay``) as floats; InputError naming the
    file when it is unreadable, truncated or lacks one of them (their shapes are the caller's to check)."""
    try:
        with np.load(path) as z:
            return tuple(np.asarray(z[k], float) for k in keys)
    except (OSError, ValueError, KeyError, EOFError, zipfile.BadZipFile) as exc:
        raise InputError(str(path), "", f"unreadable or truncated ({exc}); expected the replay.npz "
                         "'gaitzmp validate' writes") from None


def _read_replay(path: Path) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The replay's times [s], CoP [m] and the planned ZMP through the CoP's filter [m] from replay.npz
    (InputError naming the file when unreadable)."""
    t, cop, zmp_filtered = read_replay_arrays(path, "t", "cop", "zmp_filtered")
    if t.ndim != 1 or cop.shape != t.shape:
        raise InputError(str(path), "cop", f"expected one value per time (t {t.shape}), got {cop.shape}")
    if zmp_filtered.shape != t.shape:
        raise InputError(str(path), "zmp_filtered", f"expected one value per time (t {t.shape}), "
                         f"got {zmp_filtered.shape}")
    return t, cop, zmp_filtered


def _read_validation(path: Path) -> dict:
    """validation.json as 'gaitzmp validate' writes it: a mapping whose ``checks`` map each check to a mapping
    (InputError naming the file otherwise)."""
    import json

    try:
        doc = json.loads(path.read_text(encoding="utf-8"))
    except (json.JSONDecodeError, UnicodeDecodeError):
        raise InputError(str(path), "", "not valid JSON") from None
    except OSError as exc:
        raise InputError(str(path), "", f"cannot read file ({exc.strerror or exc})") from None
    check_format_version(doc, str(path))
    checks = doc.get("checks", {})
    if not isinstance(checks, dict):
        raise InputError(str(path), "checks", f"expected a mapping of check name to its result, got "
                         f"{describe(checks)}")
    for name, check in checks.items():
        if not isinstance(check, dict):
            raise InputError(str(path), f"checks.{name}", f"expected a mapping (value, threshold, passed), got "
                             f"{describe(check)}")
        for key in ("value", "threshold"):
            if not isinstance(check.get(key), (int, float, type(None))):
                raise InputError(str(path), f"checks.{name}.{key}", f"expected a number, true/false or null, got "
                                 f"{describe(check[key])}")
    settle = doc.get("settle_s", 0.0)
    if isinstance(settle, bool) or not isinstance(settle, (int, float)):
        raise InputError(str(path), "settle_s", f"expected a number, got {describe(settle)}")
    return doc


def _sentences(result: dict, path: Path) -> None:
    """result.json's ``diagnosis`` and ``binding`` (a failed solve's reasons, shown on the page) checked: each
    absent, or a list of text; anything else is an InputError naming the field."""
    for key in ("diagnosis", "binding"):
        value = result.get(key)
        if value is not None and not (isinstance(value, list) and all(isinstance(v, str) for v in value)):
            raise InputError(str(path), key, f"expected a list of sentences, got {describe(value)}")


def write_report(motion, frames: str = "spread") -> list[Path]:
    """Draw the figures of a motion's directory (the replay's CoP when ``replay.npz`` exists, realism.png when
    result.json has the realism figures) and report.html with all of them (``validate.report.html``).
    ``frames``: the chronophotograph's layout."""

    require_matplotlib()
    d = Path(motion.directory)
    body, sc = motion.body, motion.scenario
    validation = _read_validation(d / "validation.json") if (d / "validation.json").is_file() else None
    replay = _read_replay(d / "replay.npz") if (d / "replay.npz").is_file() else None
    figures = _realism_figures(motion.result.get("realism"), d / "result.json")    # every input checked before
    _sentences(motion.result, d / "result.json")                                    # anything is drawn
    written = [d / "frames.png", d / "zmp.png", d / "joints.png", d / "torques.png"]
    frames_figure(motion, written[0], frames)
    zmp_figure(motion, written[1], validation, replay)
    t = np.linspace(0.0, motion.total_time, max(200, int(motion.total_time * 200)))
    q, qd, qdd = motion.state(t)
    axis, xlabel = gait_axis(motion)
    series_figure(motion, t, anatomical_angles(q, body.coordinates, sc.slope),
                  f"{sc.name}: joint angles, flexion and dorsiflexion positive; the trunk's forward lean", written[2],
                  axis, xlabel)
    kin = Kinematics(body)
    trailing, leading = support_points(motion.stages, motion.stage_at(t), body.foot_points)
    tau = joint_torques(kin, ZMPModel.on_slope(kin, sc.slope, sc.loads), q, qd, qdd,
                        trailing, leading).actuated(body)
    # a joint's strength holds in both directions (Body.strength_per_kg): a line on each side of zero
    guides = {j: (s, -s) for j, s in body.strength_per_kg.items() if j in body.actuated}
    series_figure(motion, t, anatomical_moments(tau, body.actuated, body.mass),
                  f"{sc.name}: internal joint moments by inverse dynamics, extensor and plantarflexor positive "
                  f"(dashed: the body's strength)", written[3], axis, xlabel, guides)
    if figures:
        written.append(d / "realism.png")
        realism_figure(motion, figures, written[-1])

    written.append(write_html(d, motion.result, validation, list(written)))
    return written
