"""Boundary constraints (docs/method.md#constraints): start and end positions of named points (Eq. 21),
the total time, the stage durations' bounds, and the task's end states."""

from __future__ import annotations

from functools import cached_property

import numpy as np
from scipy import sparse

from pipeline.formulation.term import Constraint, TermValue
from pipeline.model.stepping import mirror_name, steady_mirrors


class Boundary(Constraint):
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

    def depends(self):
        """A point's position depends on the pelvis and the joints of its chain only."""
        kin = self.problem.kin
        return kin.dependence([kin.index[point] for point, *_ in self._items()])

    def evaluate(self, ev):
        items = self._items()
        rows = self.rows()
        val = np.empty(len(items))
        gq = np.zeros((len(items), ev.q.shape[1]))
        for i, (point, row, axis, _) in enumerate(items):
            pos, _, jac, _ = ev.point(point)
            val[i] = pos[row, axis]
            gq[i] = jac[row, axis]
        return TermValue(val, ev.chain(rows, gq, depends=self.depends()), rows)


class TotalTime(Constraint):
    """Fixed total time: ``T_S = total_time`` [s], the last end time (only when the scenario fixes it)."""

    name, unit = "total_time", "s"
    order = 80
    scale, tolerance = 1e-2, 1e-6

    @classmethod
    def applies(cls, problem) -> bool:
        return problem.scenario.total_time is not None

    def rows(self):
        return np.array([len(self.problem.samples) - 1])

    def bounds(self):
        t = self.problem.scenario.total_time
        return np.array([t]), np.array([t])

    def _column(self) -> int:
        return self.problem.layout.time_slice.stop - 1

    def structure(self):
        return [np.array([self._column()])]

    def evaluate(self, ev):
        n, c = self.problem.layout.n, self._column()
        jac = sparse.csr_array((np.ones(1), np.array([c]), np.array([0, 1])), shape=(1, n))
        return TermValue(np.array([ev.x[c]]), jac, self.rows())


class StageDurations(Constraint):
    """Each stage's duration within the scenario's bounds: ``lo <= T_j - T_{j-1} <= hi`` [s] (T_0 = 0).

    Linear rows of two entries (one for the first stage): the end times are the variables
    (``pipeline.formulation.layout``).  A row belongs to its stage's first sample.
    """

    name, unit = "stage_durations", "s"
    order = 85
    scale, tolerance = 1e-2, 1e-6

    def rows(self):
        return np.flatnonzero(self.problem.samples.p == 0)

    def structure(self):
        t0 = self.problem.layout.time_slice.start
        return [np.arange(t0 + max(j - 1, 0), t0 + j + 1) for j in range(self.problem.layout.n_stages)]

    def bounds(self):
        return self.problem.duration_bounds()

    def evaluate(self, ev):
        lay = self.problem.layout
        S, c = lay.n_stages, lay.time_slice.start
        j = np.arange(S)
        cols = np.concatenate([[c], np.column_stack([c + j[1:] - 1, c + j[1:]]).ravel()])
        vals = np.concatenate([[1.0], np.tile([-1.0, 1.0], S - 1)])
        indptr = np.concatenate([[0], 1 + 2 * j])
        return TermValue(ev.durations.copy(), sparse.csr_array((vals, cols, indptr), shape=(S, lay.n)), self.rows())

    def binding(self, ev) -> list[str]:
        """The stages that last the shortest or the longest the scenario allows (within 1 ms)."""
        pr, out = self.problem, []
        lo, hi = pr.duration_bounds()
        for side, limit in (("shortest", lo), ("longest", hi)):
            at = np.flatnonzero(np.abs(ev.durations - limit) < 1e-3)
            for name in dict.fromkeys(pr.stages[j].name[1:] for j in at):
                js = [int(j) for j in at if pr.stages[j].name[1:] == name]
                out.append(f"{name} stages {', '.join(str(j) for j in js)} last the {side} the scenario allows "
                           f"({limit[js[0]]:g} s)")
        return out


class SingleSupportDurations(Constraint):
    """A rolling single support (two stages: flat, then heel-off; ``pipeline.model.stepping.ROLL_STAGES``) lasts
    what the scenario allows a single support: ``lo <= T_{j+1} - T_{j-1} <= hi`` [s] for its flat part ``j`` (and
    heel-off part ``j + 1``; ``T_{-1} = 0``).  Each part alone is bounded by ``StageDurations``.

    Linear rows of two entries (one when the flat part is the first stage), at the flat part's first sample.
    """

    name, unit = "single_support_durations", "s"
    order = 86
    scale, tolerance = 1e-2, 1e-6

    @classmethod
    def applies(cls, problem) -> bool:
        return any(st.part == "flat" for st in problem.stages)

    @cached_property
    def _flat(self) -> np.ndarray:
        """Stage index of each rolling single support's flat part."""
        return np.array([j for j, st in enumerate(self.problem.stages) if st.part == "flat"], int)

    def rows(self):
        first = np.flatnonzero(self.problem.samples.p == 0)
        return first[self._flat]

    def structure(self):
        t0 = self.problem.layout.time_slice.start
        return [np.arange(t0 + max(j - 1, 0), t0 + j + 2) for j in self._flat]

    def bounds(self):
        lo, hi = self.problem.scenario.duration_bounds["SS"]
        n = len(self._flat)
        return np.full(n, lo), np.full(n, hi)

    def evaluate(self, ev):
        lay, flat = self.problem.layout, self._flat
        c = lay.time_slice.start
        end = ev.x[c + flat + 1]
        start = np.where(flat > 0, ev.x[c + np.maximum(flat - 1, 0)], 0.0)
        cols, vals, indptr = [], [], [0]
        for j in flat:
            if j > 0:
                cols.append(c + j - 1)
                vals.append(-1.0)
            cols.append(c + j + 1)
            vals.append(1.0)
            indptr.append(len(cols))
        jac = sparse.csr_array((np.array(vals), np.array(cols, int), np.array(indptr)), shape=(len(flat), lay.n))
        return TermValue(end - start, jac, self.rows())

    def binding(self, ev) -> list[str]:
        """The rolling single supports that last the shortest or the longest the scenario allows (within 1 ms)."""
        lo, hi = self.problem.scenario.duration_bounds["SS"]
        value = self.evaluate(ev).value
        out = []
        for side, limit in (("shortest", lo), ("longest", hi)):
            at = [str(j) for j, v in zip(self._flat, value, strict=True) if abs(v - limit) < 1e-3]
            if at:
                out.append(f"the single supports of stages {', '.join(at)} (with their heel-off) last the {side} "
                           f"the scenario allows ({limit:g} s)")
        return out


def mirrored(coordinates) -> list[int]:
    """For each coordinate, the index of its mirror (``r_*`` <-> ``l_*``; others themselves)."""
    index = {c: i for i, c in enumerate(coordinates)}
    return [index.get(mirror_name(c), i) for i, c in enumerate(coordinates)]


class TaskStates(Constraint):
    """The task's states at the ends (scenario ``boundary_states``) [m, rad, m/s, rad/s]:

    ``rest``: ``qd = 0`` and ``qdd = 0`` at that end (26 rows: standing still, not a turning point of the
    motion, where a carried object's inertia would cancel its weight); ``steady`` (a pair): the end
    state is the start state advanced by the stride, ``q_c(T) = q_m(c)(0)``
    for every coordinate but ``pelvis_x`` and ``qd_c(T) = qd_m(c)(0)`` for
    all, ``m`` the mirror (left and right swapped) when the pattern ends in
    the mirror of its first stage, else the identity.  ``free`` adds nothing.
    A steady row couples the first and the last sample (``row_samples``).
    """

    name, unit, order = "task_states", "m, rad, m/s, rad/s, m/s^2 or rad/s^2", 75
    scale, tolerance = 1e-3, 1e-4

    @classmethod
    def applies(cls, problem) -> bool:
        return tuple(problem.scenario.boundary_states) != ("free", "free")

    def _items(self):
        """Rows as (end sample, end coordinate, 'q', 'qd' or 'qdd', start coordinate or None)."""
        pr = self.problem
        sc, body = pr.scenario, pr.body
        n, k = len(pr.samples), body.n_coordinates
        start, end = sc.boundary_states
        items = []
        if start == "steady":
            m = mirrored(body.coordinates) if steady_mirrors(sc.pattern) else list(range(k))
            skip = body.coordinate_index("pelvis_x")
            items += [(n - 1, c, "q", m[c]) for c in range(k) if c != skip]
            items += [(n - 1, c, "qd", m[c]) for c in range(k)]
        for at, state in ((0, start), (n - 1, end)):
            if state == "rest":
                items += [(at, c, what, None) for what in ("qd", "qdd") for c in range(k)]
        return items

    def rows(self):
        return np.array([row for row, *_ in self._items()], int)

    def row_samples(self):
        return [(row,) if other is None else (row, 0) for row, _, _, other in self._items()]

    def bounds(self):
        m = len(self._items())
        return np.zeros(m), np.zeros(m)

    def depends(self):
        """A row depends on its coordinate (and, steady, on its mirror at the start) only."""
        items = self._items()
        mask = np.zeros((len(items), self.problem.body.n_coordinates), bool)
        for i, (_, c, _, other) in enumerate(items):
            mask[i, c] = True
            if other is not None:
                mask[i, other] = True
        return mask

    def evaluate(self, ev):
        items = self._items()
        m, k = len(items), ev.q.shape[1]
        rows = self.rows()
        cols = np.array([c for _, c, _, _ in items], int)
        velocity = np.array([what == "qd" for _, _, what, _ in items])
        accel = np.array([what == "qdd" for _, _, what, _ in items])
        one = np.zeros((m, k))
        one[np.arange(m), cols] = 1.0
        position = ~velocity & ~accel
        val = np.where(velocity, ev.qd[rows, cols], np.where(accel, ev.qdd[rows, cols], ev.q[rows, cols]))
        depends = self.depends()
        jac = ev.chain(rows, one * position[:, None], one * velocity[:, None], one * accel[:, None],
                       depends=depends)
        paired = np.flatnonzero([other is not None for *_, other in items])
        if len(paired):                          # steady rows: minus the (mirrored) start state
            others = np.array([items[i][3] for i in paired], int)
            at_start = np.zeros((len(paired), k))
            at_start[np.arange(len(paired)), others] = 1.0
            vel = velocity[paired][:, None]
            val[paired] -= np.where(velocity[paired], ev.qd[0, others], ev.q[0, others])
            start = ev.chain(np.zeros(len(paired), int), at_start * ~vel, at_start * vel,
                             depends=depends[paired]).tocoo()
            end = jac.tocoo()
            # one CSR of both samples' entries: duplicates summed, explicit zeros kept, columns sorted, which
            # is the pattern ``structure`` declares (the union of the two samples' columns)
            jac = sparse.csr_array((np.concatenate([end.data, -start.data]),
                                    (np.concatenate([end.row, paired[start.row]]),
                                     np.concatenate([end.col, start.col]))), shape=end.shape)
        return TermValue(val, jac, rows)
