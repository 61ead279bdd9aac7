"""Result files of an optimize run, each written atomically (temporary file, then rename)."""

from __future__ import annotations

import csv
import io
import platform
from dataclasses import asdict
from importlib import metadata
from pathlib import Path

import numpy as np

from pipeline.analysis.realism import realism
from pipeline.files.atomic import atomic_write_bytes, atomic_write_json, atomic_write_text
from pipeline.files.formats import versioned
from pipeline.files.motion import Motion
from pipeline.formulation.dense import between_samples
from pipeline.model.torques import plan_torques
from pipeline.model.zmp import object_effects
from pipeline.results.tables import peak_torques, step_lengths, trajectory_table
from pipeline.scenario.record import to_dict as scenario_to_dict


def versions() -> dict[str, str]:
    """Versions of Python and the packages that shape a result."""
    out = {"python": platform.python_version()}
    for name in ("gaitzmp", "numpy", "scipy", "mujoco", "nlopt", "cyipopt-wheels", "pyyaml"):
        try:
            out[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            out[name] = "not installed"
    return out


def write_results(prediction, out_dir) -> dict:
    """Write result.json, trajectory.csv and solution.npz atomically; returns result.json's data.

    The prediction's diagnosis (``Prediction.diagnosis``) is stored as it is; the MuJoCo model beside these
    files (model.xml) is written by the command line with the physics package (``validate.mjcf.write_mjcf``).
    """
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    problem, res = prediction.problem, prediction.result
    ev = problem.evaluate(res.x)
    _, durations = problem.layout.split(res.x)
    _, durations0 = problem.layout.split(prediction.x0)
    cost_terms = {term.name: float(term.evaluate(ev).value[0]) for _, term in problem.costs}
    tau = plan_torques(problem, ev).actuated(problem.body)           # trajectory.csv and result.json
    diagnosis = prediction.diagnosis
    summary = versioned({
        "status": res.status.value,
        "converged": res.converged,
        "message": res.message,
        "cost": float(res.cost),
        "cost_terms": cost_terms,
        "max_violation": max(v for k, v in res.violations.items()),
        "violations": res.violations,
        "violations_by_stage": problem.violations_by_stage(res.x),
        "initial_violations": prediction.initial_violations,
        "initial_violations_by_stage": problem.violations_by_stage(prediction.x0),
        "iterations": res.iterations,
        "evaluations": res.evaluations,
        "wall_time_s": prediction.wall_time_s,
        "solve_time_s": sum(p["wall_time_s"] for p in prediction.phases),   # every solve (phase 1 too)
        "backend": prediction.backend,
        "phases": prediction.phases,
        "strategy": prediction.strategy,
        "stage_names": [st.name for st in problem.stages],
        "stage_durations_s": durations.tolist(),
        "initial_stage_durations_s": durations0.tolist(),
        "total_time_s": float(durations.sum()),
        "step_lengths_m": step_lengths(problem, ev),
        "peak_torque_Nm": peak_torques(problem.body, tau),
        "objects": object_effects(problem.zmp_model, ev.q, ev.qd, ev.qdd, problem.samples.weight * ev.dt),
        "samples_per_stage_used": int(problem.samples.per_stage),
        "between_samples": (between_samples(problem, res.x) if prediction.between_samples is None
                            else prediction.between_samples),
        "diagnosis": diagnosis.causes,
        "statics": None if prediction.statics is None else prediction.statics.as_dict(),
        "free_ends_probe": diagnosis.probe,
        "realism": realism(Motion.of_solution(problem, res.x), problem.kin, problem.zmp_model),
        "binding": diagnosis.binding,
        "template": {"step_m": prediction.template.step, "lean_rad": prediction.template.lean},
        "formulation": asdict(problem.options),
        "scenario": scenario_to_dict(prediction.scenario),
        "gradient_checks": [{"name": c.name, "rel_error": c.rel_error, "passed": c.passed}
                            for c in prediction.gradient_checks],
        "units": {"cost": "m^2 s (weighted sum)", **problem.units(), "bounds": "rad or m",
                  "peak_torque_Nm": "N m", "objects": "kg, N, m (see pipeline.model.zmp.object_effects)"},
        "tolerances": problem.tolerances(),
        "versions": versions(),
    })
    cols, data, stage_names = trajectory_table(problem, ev, tau)
    buf = io.StringIO()
    writer = csv.writer(buf, lineterminator="\n")
    writer.writerow(cols[:2] + ["stage_name"] + cols[2:])
    for row, name in zip(data, stage_names, strict=True):
        writer.writerow([repr(float(row[0])), int(row[1]), name] + [repr(float(v)) for v in row[2:]])
    npz = io.BytesIO()
    ctrl, _ = problem.layout.split(res.x)
    np.savez(npz, knots=ev.knots, control_points=ctrl, stage_durations=durations,
             samples_per_stage=problem.samples.per_stage, spans_per_stage=problem.layout.spans,
             coordinates=np.array(problem.body.coordinates), stage_names=np.array(summary["stage_names"]))
    atomic_write_text(out / "trajectory.csv", buf.getvalue())
    atomic_write_bytes(out / "solution.npz", npz.getvalue())
    atomic_write_json(out / "result.json", summary)
    return summary

