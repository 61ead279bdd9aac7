"""The chronophotograph ``frames.png``: stick figures one can read, as in the paper's figures.

Frames at every stage boundary and in the middle of every single-support
stage.  ``spread`` (the default) places them side by side along the ground:
a frame that would overlap the one before is moved forward along the ground
just enough to clear it, and its true position is kept in its label (the
pelvis's x) and on the ruler under the ground (a numbered tick per frame).
Long motions wrap into several rows (of at most ``FRAMES_PER_ROW``, balanced).
``overlay`` draws every frame at its true place, one over the other (the
previous figure; no labels: they would overlap).

In every frame: left limbs blue, right limbs orange (the far side lighter),
trunk bold with a head, the stance points of the frame's stage as triangles,
the stage and the time under the figure, forces as arrows scaled to their
size (``ARROW_M_PER_BW`` per body weight), each carried object as a box at its
holding points with its weight and its inertial force ``-m a`` as arrows.
Drawn in the world frame: on a slope the ground is tilted and gravity points
down the page.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from pipeline.model.body import STANDARD_GRAVITY
from pipeline.model.kinematics import Kinematics
from pipeline.model.zmp import carried_objects
from pipeline.scenario.data import describe_loads
from validate.mjcf import HEAD_NECK_H, HEAD_RADIUS_H, OBJECT_DENSITY
from validate.report.mpl import require_matplotlib, save_figure

#: Colours of the left and right limbs (the MJCF's, ``validate.mjcf.SIDE_RGBA``), the trunk, forces, inertial
#: forces and objects.
LEFT, RIGHT, TRUNK, FORCE, INERTIA, OBJECT = "tab:blue", "tab:orange", "0.1", "crimson", "darkviolet", "#b5835a"
#: Arrow length per body weight of force [m/BW].
ARROW_M_PER_BW = 0.6
#: Gap between spread figures [fraction of body height], and frames per row before wrapping.
GAP_H, FRAMES_PER_ROW = 0.06, 8


@dataclass(frozen=True)
class Frame:
    """One drawn instant: time [s], stage index and label."""

    t: float
    stage: int
    label: str


def frame_times(motion) -> list[Frame]:
    """Every stage boundary and the middle of every single-support stage, in time order."""
    edges = motion.stage_times
    frames = []
    for j, st in enumerate(motion.stages):
        frames.append(Frame(float(edges[j]), j, st.name))
        if st.support == "SS":
            frames.append(Frame(float(0.5 * (edges[j] + edges[j + 1])), j, f"mid {st.name}"))
    last = len(motion.stages) - 1
    frames.append(Frame(float(edges[-1]), last, f"end {motion.stages[last].name}"))
    return frames


def spread_offsets(lo, hi, rows: list[list[int]], gap: float) -> np.ndarray:
    """Forward shifts [m] along the ground that keep each frame ``gap`` clear of the one before in its row.

    ``lo``, ``hi`` (n,): each frame's extent along the ground at its true place.  A frame that already
    clears the one before keeps the shift of that one (shifts never decrease within a row), so figures far
    apart stay where they are relative to each other; a row's first frame is not shifted.
    """
    offsets = np.zeros(len(lo))
    for row in rows:
        for a, b in zip(row[:-1], row[1:], strict=True):
            offsets[b] = max(offsets[a], hi[a] + offsets[a] + gap - lo[b])
    return offsets


def _rotation(slope: float) -> np.ndarray:
    c, s = np.cos(slope), np.sin(slope)
    return np.array([[c, -s], [s, c]])


def chronophotograph(motion, path: Path, layout: str = "spread") -> None:
    """Draw ``frames.png`` of a motion (module docstring); ``layout`` ``spread`` or ``overlay``."""

    if layout not in ("spread", "overlay"):
        raise ValueError(f"layout: expected spread or overlay, got {layout}")
    plt = require_matplotlib()
    body, sc = motion.body, motion.scenario
    kin = Kinematics(body)
    frames = frame_times(motion)
    t = np.array([f.t for f in frames])
    q, qd, qdd = motion.state(t)
    data = kin.evaluate(q, qd, qdd)
    pos, acc = data.pos, data.acc                                            # ground frame (n, K, 2)
    H = body.height
    weight = body.mass * STANDARD_GRAVITY
    objects = carried_objects(sc.loads)
    ix = body.coordinate_index("pelvis_x")
    # each frame's drawn extent along the ground (x), with the head and any object
    xs = pos[:, : len(kin.point_names), 0]
    lo, hi = xs.min(axis=1) - HEAD_RADIUS_H * H, xs.max(axis=1) + HEAD_RADIUS_H * H
    for shares in objects.values():
        centre = np.mean([pos[:, kin.index[ld.point], 0] for ld in shares], axis=0)
        half = 0.5 * (sum(ld.mass for ld in shares) / OBJECT_DENSITY) ** (1 / 3)
        lo, hi = np.minimum(lo, centre - half), np.maximum(hi, centre + half)
    # the head's top along the trunk (hip -> shoulder), ground frame
    trunk = pos[:, kin.index["shoulder"]] - pos[:, kin.index["hip"]]
    trunk /= np.maximum(np.linalg.norm(trunk, axis=1), 1e-9)[:, None]
    head_top = pos[:, kin.index["shoulder"], 1] + trunk[:, 1] * HEAD_NECK_H * H
    if layout == "overlay":
        rows = [list(range(len(frames)))]
    else:
        count = -(-len(frames) // FRAMES_PER_ROW)                 # rows of at most FRAMES_PER_ROW, balanced
        rows = [list(map(int, r)) for r in np.array_split(np.arange(len(frames)), count)]
    offsets = spread_offsets(lo, hi, rows, GAP_H * H) if layout == "spread" else np.zeros(len(frames))
    widths = [hi[r].max() + offsets[r].max() - lo[r].min() for r in rows]
    width = max(widths)
    R = _rotation(sc.slope)
    ruler = -0.12 * H
    crown = np.maximum(pos[:, : len(kin.point_names), 1].max(axis=1), head_top)
    # one axes (one scale): row r is moved left to the page's start and down by r row heights
    row_h = float(crown.max() + 0.45 * H - ruler + width * abs(np.sin(sc.slope)))
    fig_w = min(16.0, max(8.0, 2.2 * width + 1.0))
    fig, ax = plt.subplots(figsize=(fig_w, 0.9 + fig_w * row_h * len(rows) / (width + 0.5)))
    segments = [(seg, name) for seg in body.segments for name in seg.points]
    for r, row in enumerate(rows):
        x0 = lo[row].min() - 0.15
        origin = R @ np.array([x0, 0.0]) + np.array([0.0, r * row_h])

        def page(p, dx=0.0, origin=origin):
            """Ground-frame points (..., 2), moved ``dx`` along the ground, to the page."""
            return (np.asarray(p, float) + np.array([dx, 0.0])) @ R.T - origin

        ground = page([[x0, 0.0], [hi[row].max() + offsets[row].max() + 0.15, 0.0]])
        ax.plot(ground[:, 0], ground[:, 1], color="0.35", lw=1.2, zorder=1)
        for k in row:
            P = page(pos[k], offsets[k])                                    # drawn points
            st = motion.stages[frames[k].stage]
            for seg, name in segments:
                a, b = P[kin.index[seg.origin]], P[kin.index[name]]
                side = seg.name[:2]
                colour = LEFT if side == "l_" else RIGHT if side == "r_" else TRUNK
                ax.plot([a[0], b[0]], [a[1], b[1]], color=colour, lw=3.0 if colour == TRUNK else 1.8,
                        solid_capstyle="round", zorder=3 if side == "l_" else 2)
            for side, colour in (("l", LEFT), ("r", RIGHT)):
                sole = [f"{side}_heel", f"{side}_ball", f"{side}_toe"] if body.toes else [f"{side}_heel", f"{side}_toe"]
                line = np.array([P[kin.index[name]] for name in sole])      # the toes bend at the ball
                ax.plot(line[:, 0], line[:, 1], color=colour, lw=1.8, zorder=3 if side == "l" else 2)
            sh, hp = P[kin.index["shoulder"]], P[kin.index["hip"]]
            u = (sh - hp) / max(np.linalg.norm(sh - hp), 1e-9)
            head = sh + u * (HEAD_NECK_H - HEAD_RADIUS_H) * H
            ax.plot(*np.column_stack([sh, head - u * HEAD_RADIUS_H * H]), color=TRUNK, lw=2.0, zorder=3)
            ax.add_patch(plt.Circle(head, HEAD_RADIUS_H * H, fc="white", ec=TRUNK, lw=1.6, zorder=4))
            for key in st.contact:
                p = P[kin.index[body.foot_points[key]]]
                ax.plot(p[0], p[1], "^", color=LEFT if key[0] == "L" else RIGHT, ms=6, mec="k", mew=0.5,
                        zorder=5)
            for ld in sc.loads:
                f = np.asarray(ld.force, float)
                if not ld.mass and np.linalg.norm(f) > 0:
                    _arrow(ax, P[kin.index[ld.point]], R @ f * ARROW_M_PER_BW / weight, FORCE)
            for shares in objects.values():
                mass = sum(ld.mass for ld in shares)
                centre = np.mean([P[kin.index[ld.point]] for ld in shares], axis=0)
                edge = (mass / OBJECT_DENSITY) ** (1 / 3)
                ax.add_patch(plt.Rectangle(centre - 0.5 * edge, edge, edge, fc=OBJECT, ec="0.3", lw=0.8, alpha=0.45,
                                           zorder=1.5))
                inertial = -sum(ld.mass * acc[k, kin.index[ld.point]] for ld in shares)   # ground frame
                _arrow(ax, centre, np.array([0.0, -mass * STANDARD_GRAVITY]) * ARROW_M_PER_BW / weight, FORCE)
                _arrow(ax, centre, R @ inertial * ARROW_M_PER_BW / weight, INERTIA)
            if layout == "spread":                     # its stage, time and true pelvis x (ruler), joined to it
                top = (head[0], max(P[:, 1].max(), head[1] + HEAD_RADIUS_H * H) + 0.04 * H)   # above the head
                ax.text(top[0], top[1], f"{frames[k].label}\n{frames[k].t:.2f} s, x {q[k, ix]:.2f} m",
                        ha="center", va="bottom", fontsize=7, zorder=7)
                drawn = np.array([page([q[k, ix], 0.0], offsets[k]), page([q[k, ix], ruler])])
                ax.plot(drawn[:, 0], drawn[:, 1], color="0.6", lw=0.6, zorder=1)
                ax.plot(*drawn[1], "|", color="0.3", ms=6)
        if layout == "spread":
            ends = page([[lo[row].min(), ruler], [hi[row].max(), ruler]])
            ax.plot(ends[:, 0], ends[:, 1], color="0.6", lw=0.8)
            ax.text(ends[0, 0] - 0.05, ends[0, 1], "true pelvis x", ha="right", va="center", fontsize=7,
                    color="0.3")
    ax.set_aspect("equal")
    ax.autoscale_view()
    ax.axis("off")
    handles = [plt.Line2D([], [], color=LEFT, lw=2, label="left"), plt.Line2D([], [], color=RIGHT, lw=2,
               label="right"), plt.Line2D([], [], color=TRUNK, lw=3, label="trunk, head"),
               plt.Line2D([], [], marker="^", ls="", color="0.5", mec="k", label="stance points")]
    if any(not ld.mass and np.any(ld.force) for ld in sc.loads):
        handles.append(plt.Line2D([], [], color=FORCE, lw=1.5, label=f"force ({ARROW_M_PER_BW:g} m per body weight)"))
    if objects:
        handles += [plt.Line2D([], [], color=FORCE, lw=1.5, label="object's weight"),
                    plt.Line2D([], [], color=INERTIA, lw=1.5, label="its inertial force -m a")]

    fig.legend(handles=handles, loc="lower center", ncol=len(handles), fontsize=7, frameon=False)
    how = "spread along the ground (true positions on the ruler)" if layout == "spread" else "at their true places"
    fig.suptitle(f"{sc.name}: {len(frames)} frames over {motion.total_time:.2f} s, {how}; slope {sc.slope:.2f} rad; "
                 f"loads: {describe_loads(sc.loads)}", fontsize=9)
    fig.tight_layout(rect=(0, 0.04, 1, 0.97))
    save_figure(fig, path)


def _arrow(ax, start, vector, colour) -> None:
    if np.linalg.norm(vector) < 1e-3:
        return
    ax.annotate("", xy=start + vector, xytext=start, zorder=8,
                arrowprops=dict(arrowstyle="-|>", color=colour, lw=1.4, shrinkA=0, shrinkB=0))
