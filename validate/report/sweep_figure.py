"""The figure of a sweep (``DIR/sweep.png``): how joint loads, lean, friction and the replay vary along the axes.

1-D (one axis, or zip): four panels against the first axis — peak torque per
joint per kg of body mass (left and right merged, as in ``pipeline.analysis.realism``), trunk lean (mean and max),
the friction the plan uses and the replay needs against the ground's, and the
CoP–ZMP error of the replay; every point that did not pass is marked by a red
band and its status (a point that did not converge has no figures drawn:
they are those of an infeasible motion).  2-D: a map of each point's
status and a map of one chosen column (the sweep file's ``figure``).  More
axes: the 1-D panels against the point index.  Drawn from the rows alone.

An axis is labelled with the quantity its field path holds and its unit (``axis_label``), a force along the
ground as its magnitude when all its values share a sign (a push's resistance, ``loads[0].force[0]`` from 0 to
-600, grows to the right); the torque panel draws each joint's strength as a dashed line of its colour.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from validate.report.mpl import require_matplotlib, save_figure

STATUS_COLOURS = {"passed": "#2ca02c", "converged": "#ff7f0e", "infeasible": "#d62728", "iteration_limit": "#9467bd",
                  "failed": "#8c564b", "timeout": "#e377c2", "error": "#7f7f7f", "lost": "#bcbd22",
                  "not run": "#ffffff"}


def _number(value) -> float:
    return float(value) if isinstance(value, (int, float)) and not isinstance(value, bool) else math.nan


def _column(rows: list[dict], name: str) -> np.ndarray:
    return np.array([_number(r.get(name)) for r in rows])


#: What a field path's values are, by its last part: (quantity, unit).  A path not listed is shown as it is.
QUANTITIES = {
    "mass": ("mass", "kg"), "height": ("body height", "m"), "slope": ("ground slope", "rad"),
    "friction": ("ground friction coefficient", ""), "total_time": ("total time", "s"), "x": ("target x", "m"),
    "y": ("target y", "m"), "moment": ("applied moment", "N m"), "handle": ("handle height", "m"),
    "clear_of_trunk": ("object clear of the trunk", "m"), "model": ("body model", ""),
    "samples_per_stage": ("samples per stage", ""),
}
FORCE_COMPONENTS = {"force[0]": "along the ground", "force[1]": "normal to the ground"}


def axis_label(path: str, values) -> tuple[str, float]:
    """The label of an axis of field ``path`` (quantity, unit, and the path itself) and the sign to draw its
    values with: -1 for a force whose values are all 0 or below (drawn as its magnitude), else 1."""
    last = path.rsplit(".", 1)[-1]
    numbers = [v for v in values if isinstance(v, (int, float)) and not isinstance(v, bool)]
    if last in FORCE_COMPONENTS:
        negative = bool(numbers) and max(numbers) <= 0.0
        what = f"force {FORCE_COMPONENTS[last]}" + (", its magnitude" if negative else "")
        return f"{what} [N]  ({path})", -1.0 if negative else 1.0
    if last in QUANTITIES:
        quantity, unit = QUANTITIES[last]
        prefix = "body " if path == "body.mass" else ""
        return f"{prefix}{quantity}" + (f" [{unit}]" if unit else "") + f"  ({path})", 1.0
    if last.endswith("_weight"):
        return f"cost weight  ({path})", 1.0
    return path, 1.0


def _axis(rows: list[dict], path: str | None) -> tuple[np.ndarray, list[str] | None]:
    """x positions of the rows along an axis: its values when numeric (a force drawn as ``axis_label`` says),
    else their index with the values as labels."""
    if path is None:
        return np.arange(len(rows), dtype=float), None
    x = _column(rows, path)
    if np.all(np.isfinite(x)):
        return axis_label(path, [r.get(path) for r in rows])[1] * x, None
    return np.arange(len(rows), dtype=float), [str(r.get(path)) for r in rows]


def _strengths(rows: list[dict]) -> dict[str, float]:
    """Each joint kind's strength [N m/kg], from the rows' peak torque and its strength fraction (the median
    over the points: the body's strength per kg is one number per joint kind)."""
    out = {}
    for joint, peak in _joint_peaks(rows).items():
        fraction = _column(rows, f"strength_fraction.{joint}")
        ratio = peak / fraction
        ratio = ratio[np.isfinite(ratio) & (fraction > 0)]
        if len(ratio):
            out[joint] = float(np.median(ratio))
    return out


def _verdict(row: dict) -> str:
    return "passed" if row.get("passed") else str(row.get("status", "not run"))


def _joint_peaks(rows: list[dict]) -> dict[str, np.ndarray]:
    """Peak torque per joint [N m/kg], left and right merged: the rows' ``peak_torque_Nm_per_kg.<joint>``."""
    prefix = "peak_torque_Nm_per_kg."
    joints = dict.fromkeys(k.removeprefix(prefix) for r in rows for k in r if k.startswith(prefix))
    return {joint: _column(rows, prefix + joint) for joint in joints}


def draw_sweep(sweep: dict, rows: list[dict], path) -> Path:
    """Draw ``sweep.png``; ``sweep`` as in sweep.json (``axes``, ``mode``, ``shape``, ``figure``)."""
    path = Path(path)
    if sweep["mode"] == "grid" and len(sweep["axes"]) == 2:
        _map(sweep, rows, path)
    else:
        first = next(iter(sweep["axes"])) if sweep["mode"] == "zip" or len(sweep["axes"]) == 1 else None
        _lines(sweep, rows, first, path)
    return path


def _lines(sweep: dict, rows: list[dict], axis: str | None, path: Path) -> None:
    plt = require_matplotlib()
    x, labels = _axis(rows, axis)
    order = np.argsort(x, kind="stable")
    x, rows = x[order], [rows[i] for i in order]
    if labels is not None:
        labels = [labels[i] for i in order]
    shown = [r if r.get("converged") else {} for r in rows]      # a motion that did not converge: no figures
    fig, axes = plt.subplots(4, 1, figsize=(8, 10), sharex=True)
    strengths = _strengths(shown)
    for kind, peak in _joint_peaks(shown).items():
        (line,) = axes[0].plot(x, peak, "o-", label=kind)
        if kind in strengths:
            axes[0].axhline(strengths[kind], color=line.get_color(), ls="--", lw=0.8, alpha=0.7)
    axes[0].set_ylabel("peak joint torque [N m/kg]\n(dashed: strength)")
    axes[0].legend(ncol=3, fontsize=8)
    axes[1].plot(x, _column(shown, "trunk_lean_mean_deg"), "o-", label="mean")
    axes[1].plot(x, _column(shown, "trunk_lean_max_deg"), "s--", label="max")
    axes[1].set_ylabel("trunk lean [deg]")
    axes[1].legend(fontsize=8)
    axes[2].plot(x, _column(shown, "friction_used"), "o-", label="plan: max |Ft|/Fn")
    axes[2].plot(x, _column(shown, "validation.required_friction"), "s--", label="replay: required")
    axes[2].plot(x, _column(rows, "ground_friction"), "k:", label="ground friction")
    axes[2].set_ylabel("friction")
    axes[2].legend(fontsize=8)
    axes[3].plot(x, 1000 * _column(shown, "validation.cop_zmp_rms_m"), "o-", label="CoP-ZMP RMS (replay)")
    axes[3].set_ylabel("CoP-ZMP error [mm]")
    axes[3].legend(fontsize=8)
    bad = [i for i, r in enumerate(rows) if not r.get("passed")]
    for ax in axes:
        for i in bad:
            ax.axvline(x[i], color="#d62728", alpha=0.25, lw=4)
    for i in bad:
        axes[0].annotate(_verdict(rows[i]), (x[i], 1.0), xycoords=("data", "axes fraction"), rotation=90,
                         va="top", ha="right", fontsize=7, color="#d62728")
        axes[3].plot([x[i]], [0.0], "x", color="#d62728", ms=9, mew=2)
    if labels is not None:
        axes[3].set_xticks(x, labels, rotation=30, fontsize=7)
    axes[3].set_xlabel(axis_label(axis, [r.get(axis) for r in rows])[0] if axis else "point")
    passed = sum(bool(r.get("passed")) for r in rows)
    fig.suptitle(f"sweep {sweep['name']}: {passed} of {len(rows)} points passed (red: not passed)")
    fig.tight_layout()
    save_figure(fig, path)


def _map(sweep: dict, rows: list[dict], path: Path) -> None:
    plt = require_matplotlib()
    from matplotlib.colors import ListedColormap

    (a, b), (n, m) = list(sweep["axes"]), sweep["shape"]
    va, vb = sweep["axes"][a], sweep["axes"][b]
    grid = {(r["index"] // m, r["index"] % m): r for r in rows}
    statuses = list(STATUS_COLOURS)
    code = np.array([[statuses.index(_verdict(grid[i, j])) if _verdict(grid[i, j]) in statuses else 0
                      for j in range(m)] for i in range(n)], float)
    value = np.array([[_number(grid[i, j].get(sweep["figure"])) if grid[i, j].get("passed") else math.nan
                       for j in range(m)] for i in range(n)])
    fig, axes = plt.subplots(1, 2, figsize=(12, 5))
    axes[0].imshow(code, cmap=ListedColormap(list(STATUS_COLOURS.values())), vmin=-0.5,
                   vmax=len(statuses) - 0.5, origin="lower", aspect="auto")
    for i in range(n):
        for j in range(m):
            axes[0].text(j, i, _verdict(grid[i, j]), ha="center", va="center", fontsize=7)
    axes[0].set_title("status")
    im = axes[1].imshow(value, origin="lower", aspect="auto", cmap="viridis")
    for i in range(n):
        for j in range(m):
            if np.isfinite(value[i, j]):
                axes[1].text(j, i, f"{value[i, j]:.3g}", ha="center", va="center", fontsize=7, color="w")
    fig.colorbar(im, ax=axes[1], label=sweep["figure"])
    axes[1].set_title(f"{sweep['figure']} (passed points)")
    (label_a, sign_a), (label_b, sign_b) = axis_label(a, va), axis_label(b, vb)
    for ax in axes:
        ax.set_xticks(range(m), [f"{sign_b * v:g}" if sign_b < 0 else f"{v}" for v in vb], fontsize=7)
        ax.set_yticks(range(n), [f"{sign_a * v:g}" if sign_a < 0 else f"{v}" for v in va], fontsize=7)
        ax.set_xlabel(label_b)
        ax.set_ylabel(label_a)
    fig.suptitle(f"sweep {sweep['name']}")
    fig.tight_layout()
    save_figure(fig, path)
