"""The tables an optimize run's files hold: step lengths, trajectory.csv's columns, the peak torques, and the
violation table the command line prints."""

from __future__ import annotations

import numpy as np

from pipeline.model.stepping import FOOT_OF


def step_lengths(problem, ev) -> list[float]:
    """Distances between consecutive foot placements along the path [m].

    A placement's position is its heel x while the heel is down, or, while only its forefoot is, its toe x
    minus the heel-to-toe length (its ball x minus the heel-to-ball length on a body with toes, whose toes bend
    there), averaged over its samples.
    """
    body = problem.body
    front = "ball" if body.toes else "toe"
    foot_len = float(body.local_point(f"r_{front}")[0] - body.local_point("r_heel")[0])
    positions = []
    for step in problem.scenario.footsteps:
        xs = []
        for n, j in enumerate(problem.samples.stage):
            if not step.first <= j <= step.last:
                continue
            down = [p for p in problem.stages[j].contact if FOOT_OF[p] == step.foot]
            heel = f"{step.foot}_heel"
            toe = f"{step.foot}_{front}"
            if any(p.endswith("H") for p in down):
                xs.append(ev.points.pos[n, problem.point_slot[heel], 0])
            else:
                xs.append(ev.points.pos[n, problem.point_slot[toe], 0] - foot_len)
        positions.append(float(np.mean(xs)))
    return [float(b - a) for a, b in zip(positions[:-1], positions[1:], strict=True)]


def trajectory_table(problem, ev, tau: np.ndarray) -> tuple[list[str], np.ndarray, list[str]]:
    """Column names, numeric rows (one per sample) and stage names of trajectory.csv.

    ``tau`` (n, 10): the actuated joints' torques at the samples [N m] (``pipeline.model.torques.plan_torques``).
    """
    body, kin = problem.body, problem.kin
    zmp = ev.zmp
    lo_x, _, hi_x, _ = problem.support_bounds(ev)
    names = list(body.point_names)
    pos = kin.evaluate(ev.q, points=np.array([kin.index[n] for n in names])).pos
    cols = ["t", "stage"] + list(body.coordinates) + [f"d_{c}" for c in body.coordinates] \
        + [f"dd_{c}" for c in body.coordinates] + ["zmp_x", "bs_min", "bs_max", "normal_force"] \
        + [f"{p}_{a}" for p in names for a in ("x", "y")] + [f"tau_{j}" for j in body.actuated]
    data = np.column_stack([ev.t, problem.samples.stage, ev.q, ev.qd, ev.qdd, zmp.x, lo_x, hi_x, zmp.normal,
                            pos.reshape(len(ev.t), -1), tau])
    stage_names = [problem.stages[j].name for j in problem.samples.stage]
    return cols, data, stage_names


def violation_table(by_stage: dict, stage_names: list[str], tolerance: dict, units: dict) -> str:
    """A text table of the constraint families violated beyond their tolerance, by stage, in their units."""
    rows = [(k, v) for k, v in by_stage.items() if max(v, default=0.0) > tolerance.get(k, 0.0)]
    if not rows:
        return "  (no constraint violated beyond its tolerance)"
    head = f"  {'constraint':<14}{'unit':>5}  " + " ".join(f"{j}:{n:<4}"[:9].rjust(9) for j, n in
                                                           enumerate(stage_names))
    lines = [head]
    for name, values in rows:
        lines.append(f"  {name:<14}{units.get(name, ''):>5}  " + " ".join(
            (f"{v:9.2e}" if v > tolerance.get(name, 0.0) else f"{'.':>9}") for v in values))
    return "\n".join(lines)


def peak_torques(body, tau: np.ndarray) -> dict[str, float]:
    """Largest |joint torque| [N m] over the samples, per actuated joint; ``tau`` as in ``trajectory_table``."""
    return {j: float(np.abs(tau[:, i]).max()) for i, j in enumerate(body.actuated)}
