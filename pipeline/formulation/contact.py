"""Contact constraints (docs/method.md#constraints): stance points on the ground (Eq. 20), no slip (Eq. 19), clearance.

The stepping pattern says, per stage, which foot points are on the ground,
which of them must not slide and which are in the air (``pipeline.model.stepping``);
each family has one row per (instant, point).
"""

from __future__ import annotations

from functools import cached_property
from typing import TYPE_CHECKING

import numpy as np

from pipeline.formulation.options import stance_allowance
from pipeline.formulation.term import Constraint, TermValue
from pipeline.model.stepping import FOOT_OF

if TYPE_CHECKING:
    from pipeline.formulation.dense import DenseGrid
    from pipeline.formulation.evaluation import Evaluation
    from pipeline.model.stepping import Stage


class _PointRows(Constraint):
    """Rows (sample, foot point) for the points a stage lists in ``stage_points`` (a ``Stage`` field);
    value from a point's y or x velocity."""

    stage_points = "contact"

    def point_rows(self, stage: Stage) -> tuple[str, ...]:
        return getattr(stage, self.stage_points)

    def _layout(self):
        """(rows (R,), point names (R,)): fixed by the problem, built once."""
        return self._cached_layout[:2]

    @cached_property
    def _cached_layout(self):
        """``_layout`` and, per point name, the indices of its rows."""
        rows, names = self._build_layout()
        groups = [(name, np.flatnonzero([nm == name for nm in names])) for name in sorted(set(names))]
        return rows, names, groups

    def _build_layout(self):
        pr = self.problem
        rows, names = [], []
        repeat = pr.samples.repeat
        for n, j in enumerate(pr.samples.stage):
            # a stage change's two samples are one instant: a point listed by both stages gets one row
            before = self.point_rows(pr.stages[j - 1]) if repeat[n] else ()
            for pt in self.point_rows(pr.stages[j]):
                if pt not in before:
                    rows.append(n)
                    names.append(pt)
        return np.array(rows, int), names

    def rows(self):
        return self._layout()[0]

    @cached_property
    def _depends(self) -> np.ndarray:
        pr = self.problem
        _, names = self._layout()
        feet = pr.body.foot_points
        return pr.kin.dependence([pr.kin.index[feet[name]] for name in names])

    def depends(self):
        """A foot point's rows depend on the pelvis, the trunk and its leg's joints only (``Kinematics.dependence``)."""
        return self._depends

    def _values(self, ev: Evaluation, component: str):
        rows, names = self._layout()
        val = np.empty(len(rows))
        gq = np.zeros((len(rows), ev.q.shape[1]))
        gqd = np.zeros_like(gq)
        feet = self.problem.body.foot_points
        for name, sel in self._cached_layout[2]:
            pos, vel, jac, dvel = ev.point(feet[name])
            r = rows[sel]
            if component == "y":
                val[sel] = pos[r, 1]
                gq[sel] = jac[r, 1]
            else:                                   # x velocity
                val[sel] = vel[r, 0]
                gq[sel] = dvel[r, 0]
                gqd[sel] = jac[r, 0]
        return rows, val, ev.chain(rows, gq, gqd if component == "xd" else None, depends=self._depends)


class _Band(_PointRows):
    """Rows ``|value| <= tolerance`` for the points ``point_rows`` names; subclasses set the value and tolerance."""

    component = "y"              # "y" or "xd" (x velocity), see _PointRows._values
    band_option = "stance_tolerance"

    def bounds(self):
        tol = getattr(self.problem.options, self.band_option)
        m = len(self.rows())
        return np.full(m, -tol), np.full(m, tol)

    def evaluate(self, ev):
        rows, val, jac = self._values(ev, self.component)
        return TermValue(val, jac, rows)

    #: between the samples: ``result.json``'s ``between_samples`` key, which of ``stance_allowance``'s two
    #: allowances holds (0 height, 1 slip), and the fault's phrase (formatted with the figure times ``fault_scale``)
    between_key, allowance, fault, fault_scale = "", 0, "", 1.0

    def between(self, grid: DenseGrid) -> dict[str, float]:
        """The largest ``|value|`` of the points the stages list, on the dense grid."""
        feet = grid.feet
        values = feet.pos[:, :, 1] if self.component == "y" else feet.vel[:, :, 0]
        largest = grid.listed(self.stage_points, np.abs(values))
        return {self.between_key: 0.0 if largest is None else largest}

    def between_faults(self, figures: dict[str, float]) -> list[str]:
        value = figures[self.between_key]
        allowed = stance_allowance(self.problem)[self.allowance]
        return [self.fault.format(self.fault_scale * value)] if value > allowed else []


class StanceHeight(_Band):
    """Ground points on the ground (Eq. 20): ``|y| <= stance_tolerance`` [m] (= 0 when the tolerance is 0)."""

    name, unit, order, scale, tolerance, sampled = "stance_height", "m", 40, 1e-3, 1e-4, True
    component, band_option, stage_points = "y", "stance_tolerance", "contact"
    between_key, allowance, fault = "stance_height_max_m", 0, "a stance point leaves the ground by {:.1f} mm"
    fault_scale = 1000.0



class NoSlip(_Band):
    """No slip of ground points (Eq. 19): ``|x velocity| <= slip_tolerance`` [m/s]."""

    name, unit, order, scale, tolerance, sampled = "no_slip", "m/s", 50, 1e-2, 1e-3, True
    component, band_option, stage_points = "xd", "slip_tolerance", "no_slip"
    between_key, allowance, fault = "stance_slip_max_mps", 1, "a stance point slides at {:.3f} m/s"



class Clearance(_PointRows):
    """No ground penetration of free foot points (Eq. 20): ``y >= clearance * 4 s (1 - s)`` [m].

    ``s`` runs from 0 to 1 over the stages in which the point is in the air,
    so a swinging toe lifts off and lands at 0 and clears ``clearance`` at
    mid-swing (a scuff would trip the replay); ``clearance = 0`` is the
    paper's ``y >= 0``.
    """

    name, unit, order, scale, tolerance, sampled = "clearance", "m", 60, 1e-2, 1e-4, True
    #: not in the kinematic phase: with it there, push-250 took 327 phase-1 iterations instead of 32
    phases = ("full",)
    stage_points = "free"

    def bounds(self):
        pr = self.problem
        rows, names = self._layout()
        lows = np.empty(len(rows))
        n_st = len(pr.stages)
        def aloft(k, point):
            """Free in stage ``k`` with its foot not standing on two other points (a toe tip beside a flat
            rear foot, heel and ball down, lies on the ground: it clears nothing)."""
            stage = pr.stages[k]
            return point in stage.free and sum(FOOT_OF[p] == FOOT_OF[point] for p in stage.contact) < 2

        for i, (n, point) in enumerate(zip(rows, names, strict=True)):
            j = pr.samples.stage[n]
            if not aloft(j, point):
                lows[i] = 0.0
                continue
            first = j
            while first > 0 and aloft(first - 1, point):
                first -= 1
            last = j
            while last < n_st - 1 and aloft(last + 1, point):
                last += 1
            s = (j - first + pr.samples.p[n] / pr.samples.per_stage) / (last - first + 1)
            open_start = first == 0          # in the air before the motion starts: no lift-off here
            open_end = last == n_st - 1
            if open_start and open_end:
                shape = 1.0
            elif open_start:
                shape = 1.0 - s ** 2
            elif open_end:
                shape = 1.0 - (1.0 - s) ** 2
            else:
                shape = 4.0 * s * (1.0 - s)
            lows[i] = pr.options.clearance * shape
        return lows, np.full(len(rows), np.inf)

    def evaluate(self, ev):
        rows, val, jac = self._values(ev, "y")
        return TermValue(val, jac, rows)

    def between(self, grid: DenseGrid) -> dict[str, float]:
        """The largest depth below the ground of a free (swinging) foot point [m] (0 when none goes below)."""
        depth = grid.listed("free", -grid.feet.pos[:, :, 1])
        return {"free_point_depth_max_m": max(0.0 if depth is None else depth, 0.0)}

    def between_faults(self, figures: dict[str, float]) -> list[str]:
        depth = figures["free_point_depth_max_m"]
        allowed, _ = stance_allowance(self.problem)
        return [f"a swinging foot point goes {1000 * depth:.1f} mm into the ground"] if depth > allowed else []
