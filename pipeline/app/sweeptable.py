"""A sweep's tables: each point's row from its result.json and validation.json, and sweep.csv / sweep.json."""

from __future__ import annotations

import csv
import io
import json
import math
from dataclasses import asdict
from pathlib import Path

from pipeline.analysis.realism import TORQUE_JOINTS
from pipeline.files.atomic import atomic_write_json, atomic_write_text
from pipeline.files.formats import versioned
from pipeline.model.body import STANDARD_GRAVITY
from pipeline.model.zmp import carried_objects
from pipeline.scenario.reader import VALIDATION_THRESHOLDS

#: The numeric figures of every point's row (``summary_row``, ``pipeline.app.sweep``'s ``point_wall_s``), and
#: those of each carried object (``object.<name>.<key>``).
ROW_FIGURES = ("iterations", "solve_s", "cost", "max_violation", "total_time_s", "peak_torque_max_Nm",
               "peak_torque_max_Nm_per_kg", "trunk_lean_mean_deg", "trunk_lean_max_deg", "normal_force_min_N",
               "friction_used", "ground_friction", "point_wall_s")
OBJECT_FIGURES = ("mass_kg", "inertial_force_peak_N", "inertial_force_rms_N", "zmp_shift_peak_m")


def figure_columns(axes, scenarios) -> list[str]:
    """The numeric columns the rows of points with these scenarios get (what a sweep file's ``figure`` may
    name), known before any solve: the axes, the row's figures, per stage, step, joint and carried object,
    and the numeric checks of ``gaitzmp validate``."""

    names = dict.fromkeys([*axes, "index", *ROW_FIGURES])
    bodies: dict = {}
    for sc in scenarios:
        names.update(dict.fromkeys(f"stage_duration_s[{i}]" for i in range(len(sc.stages))))
        names.update(dict.fromkeys(f"step_length_m[{i}]" for i in range(len(sc.footsteps) - 1)))
        if sc.body_model not in bodies:
            bodies[sc.body_model] = sc.body().actuated
        actuated = bodies[sc.body_model]
        names.update(dict.fromkeys(f"peak_torque_Nm.{j}" for j in actuated))
        for joint in TORQUE_JOINTS:
            if any(name.endswith(f"_{joint}") for name in actuated):
                names.update(dict.fromkeys((f"peak_torque_Nm_per_kg.{joint}", f"strength_fraction.{joint}")))
        for obj in carried_objects(sc.loads):
            names.update(dict.fromkeys(f"object.{obj}.{key}" for key in OBJECT_FIGURES))
    names.update(dict.fromkeys(f"validation.{check}" for check, limit in VALIDATION_THRESHOLDS.items()
                               if not isinstance(limit, bool)))
    return list(names)


def summary_row(summary: dict, scenario) -> dict:
    """A point's figures from result.json's data: solve, stages, steps, peak torques, lean, ground forces,
    carried objects' inertial forces."""
    realism = summary.get("realism", {})
    between = summary.get("between_samples", {})
    torques = summary.get("peak_torque_Nm", {})
    row = {"status": summary["status"], "converged": summary["converged"], "message": summary["message"],
           "strategy": summary["strategy"]["name"], "iterations": summary["iterations"],
           "solve_s": summary["wall_time_s"], "cost": summary["cost"], "max_violation": summary["max_violation"],
           "total_time_s": summary["total_time_s"]}
    row.update({f"stage_duration_s[{i}]": v for i, v in enumerate(summary["stage_durations_s"])})
    row.update({f"step_length_m[{i}]": v for i, v in enumerate(summary["step_lengths_m"])})
    row.update({f"peak_torque_Nm.{j}": v for j, v in torques.items()})
    row["peak_torque_max_Nm"] = max(torques.values(), default=math.nan)
    row["peak_torque_max_Nm_per_kg"] = row["peak_torque_max_Nm"] / scenario.mass
    for name, figure in realism.items():          # per joint, left and right merged (pipeline.analysis.realism)
        if name.startswith("peak_torque_"):
            joint = name.removeprefix("peak_torque_")
            row[f"peak_torque_Nm_per_kg.{joint}"] = figure["value"]
            row[f"strength_fraction.{joint}"] = figure.get("strength_fraction")
    fractions = [v for k, v in row.items() if k.startswith("strength_fraction.") and v is not None]
    # every joint within the body's strength (None: a body without strengths, nothing to judge by)
    row["within_strength"] = bool(max(fractions) <= 1.0) if fractions else None
    for name in ("trunk_lean_mean", "trunk_lean_max"):
        row[f"{name}_deg"] = realism.get(name, {}).get("value")
    bw = between.get("normal_force_min_bw")
    row["normal_force_min_N"] = None if bw is None else bw * scenario.mass * STANDARD_GRAVITY
    row["friction_used"] = between.get("friction_ratio_max")
    row["ground_friction"] = scenario.friction
    probe = summary.get("free_ends_probe")          # a failed steady or rest task solved with free ends
    row["free_ends_probe"] = None if probe is None else probe["status"]
    for obj in summary.get("objects", []):          # carried objects (pipeline.model.zmp.object_effects)
        for key in OBJECT_FIGURES:
            row[f"object.{obj['name']}.{key}"] = obj[key]
    return row


def validation_row(doc: dict) -> dict:
    """validation.json's figures: every check's value and pass/fail, and the verdict."""
    row = {"validation_passed": doc["passed"], "validation_failed": " ".join(doc["failed"])}
    for name, check in doc["checks"].items():
        row[f"validation.{name}"] = check["value"]
        row[f"validation.{name}.passed"] = check["passed"]
    return row


# --------------------------------------------------------------------------------------------- the tables


def columns(sweep, rows: list[dict]) -> list[str]:
    """The table's columns: the axes as written, where the point is, the verdict, then every figure."""
    first = [*sweep.axes, "index", "dir", "start", "status", "passed"]
    seen = dict.fromkeys(first)
    for row in rows:
        seen.update(dict.fromkeys(row))
    return list(seen)


def write_tables(sweep, out: Path, rows: list[dict], options) -> list[Path]:
    """sweep.csv and sweep.json (strict JSON), written atomically; the paths."""
    cols = columns(sweep, rows)
    buf = io.StringIO()
    writer = csv.writer(buf, lineterminator="\n")
    writer.writerow(cols)
    for row in rows:
        writer.writerow([_cell(row.get(c)) for c in cols])
    atomic_write_text(out / "sweep.csv", buf.getvalue())
    atomic_write_json(out / "sweep.json", versioned({**header(sweep), "options": asdict(options), "columns": cols,
                                                     "points": rows}))
    return [out / "sweep.csv", out / "sweep.json"]


def header(sweep) -> dict:
    """What sweep.json says of the sweep itself (its name, files, mode, axes, shape and figure column): also what
    ``validate.report.sweep_figure.draw_sweep`` draws from."""
    return {"name": sweep.name, "source": sweep.source, "base": sweep.base, "mode": sweep.mode, "axes": sweep.axes,
            "shape": list(sweep.shape), "figure": sweep.figure}


def _cell(value) -> str:
    if value is None:
        return ""
    if isinstance(value, float):
        return repr(value) if math.isfinite(value) else ""
    if isinstance(value, (list, dict)):
        return json.dumps(value)
    return str(value)
