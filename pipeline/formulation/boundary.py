"""Boundary constraints (SPEC section 6): start and end positions of named points (Eq. 21), the total time."""

from __future__ import annotations

import numpy as np

from pipeline.formulation.term import Term, TermValue, register


@register
class Boundary(Term):
    """Prescribed start/end positions of named points (Eq. 21) [m]."""

    name, unit = "boundary", "m"
    order = 70
    scale, tolerance = 1e-3, 1e-4

    def _items(self):
        pr = self.problem
        n = len(pr.samples)
        items = []
        for bc in pr.scenario.boundary:
            row = 0 if bc.at == "start" else n - 1
            for axis, target in ((0, bc.x), (1, bc.y)):
                if target is not None:
                    items.append((bc.point, row, axis, target))
        return items

    def rows(self):
        return np.array([row for _, row, _, _ in self._items()], int)

    def bounds(self):
        targets = np.array([t for *_, t in self._items()], float)
        return targets, targets.copy()

    def evaluate(self, ev):
        items = self._items()
        rows = self.rows()
        val = np.empty(len(items))
        gq = np.zeros((len(items), ev.q.shape[1]))
        for i, (point, row, axis, _) in enumerate(items):
            pos, _, jac, _ = ev.point(point)
            val[i] = pos[row, axis]
            gq[i] = jac[row, axis]
        return TermValue(val, ev.chain(rows, gq), rows)


@register
class TotalTime(Term):
    """Fixed total time: ``sum of durations = total_time`` [s] (only when the scenario fixes it)."""

    name, unit = "total_time", "s"
    order = 80
    scale, tolerance = 1e-2, 1e-6
    dense = True

    @classmethod
    def applies(cls, problem) -> bool:
        return problem.scenario.total_time is not None

    def rows(self):
        return np.array([len(self.problem.samples) - 1])

    def bounds(self):
        t = self.problem.scenario.total_time
        return np.array([t]), np.array([t])

    def evaluate(self, ev):
        lay = self.problem.layout
        jac = np.zeros((1, lay.n))
        jac[0, lay.n_ctrl_vars:] = 1.0
        return TermValue(np.array([ev.durations.sum()]), jac, self.rows())
