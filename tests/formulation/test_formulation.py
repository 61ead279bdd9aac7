"""Formulation details that the derivative tests do not see: bounds, structures, physical meaning."""

from __future__ import annotations

import numpy as np
import pytest

from pipeline.formulation import MARGIN_RAMP, ComAccelerationCost, ZMPSupport
from tests.problems import small_problem


def test_zmp_margin_ramps_to_zero_where_supports_meet():
    """The margin holds mid-stage, is 0 on the trailing side at a stage's start and on the leading side at its end."""
    problem, _ = small_problem()
    term = next(t for t in problem.constraints if isinstance(t, ZMPSupport))
    above, below = term.margins()                        # x - xi_m >= above, xi_M - x >= below
    s = problem.samples.p / problem.samples.per_stage
    m = problem.options.zmp_margin
    assert m > 0
    assert np.all(above[s == 0] == 0) and np.all(below[s == 1] == 0)
    assert np.allclose(above[s >= MARGIN_RAMP], m) and np.allclose(below[s <= 1 - MARGIN_RAMP], m)
    assert np.all(np.diff(above[problem.samples.stage == 0]) >= 0)


def test_a_stage_change_puts_the_zmp_on_the_shared_point_by_one_equality():
    """Where stages meet, one equality row ``(x_ZMP - shared) F_n / W = 0`` replaces two opposing inequalities."""
    problem, x0 = small_problem()
    term = next(t for t in problem.constraints if isinstance(t, ZMPSupport))
    lower, upper = term.bounds()
    rows = term.rows()
    s = problem.samples
    equal = lower == upper
    assert np.array_equal(np.sort(rows[equal]), np.flatnonzero(s.repeat))     # one per stage change
    last = np.flatnonzero((s.p == s.per_stage) & (s.stage < problem.layout.n_stages - 1))
    n = len(s)
    assert np.all(np.isin(last, rows[:n]))                                    # the lower side is kept ...
    assert not np.any(np.isin(last, rows[n:]))                                # ... the opposing upper side is not
    ev = problem.evaluate(x0)
    tv = term.evaluate(ev)
    feet = problem.body.foot_points
    for r in np.flatnonzero(equal):
        sample = rows[r]
        stage = problem.stages[s.stage[sample]]
        assert stage.trailing == problem.stages[s.stage[sample] - 1].leading        # the shared point
        shared = ev.points.pos[sample, problem.point_slot[feet[stage.trailing]], 0]
        expected = (ev.zmp.x[sample] - shared) * ev.zmp.normal[sample] / problem.weight
        assert np.isclose(tv.value[r], expected)


def test_one_row_per_instant_for_stage_independent_constraints():
    """The two samples of a stage change are one instant: normal force, friction and a point on the ground in
    both stages get one row there (duplicated rows make the constraint Jacobian rank-deficient)."""
    problem, x0 = small_problem()
    s = problem.samples
    for term in problem.constraints:
        if term.name in ("normal_force", "friction"):
            assert not np.any(np.isin(term.rows(), np.flatnonzero(s.repeat)))
        if term.name in ("stance_height", "no_slip", "clearance"):
            rows, names = term._layout()
            keys = [(float(s.stage[r] + s.p[r] / s.per_stage), nm) for r, nm in zip(rows, names, strict=True)]
            times = {k for k in keys}
            assert len(times) == len(keys), term.name


def test_com_acceleration_cost_is_zero_at_rest_and_counts_loads():
    """A motionless body under gravity and loads has no CoM acceleration; the static reaction balances both."""
    problem, x0 = small_problem()
    zm = problem.zmp_model
    q = problem.evaluate(x0).q[:3]
    rest = zm.evaluate(q, np.zeros_like(q), np.zeros_like(q))
    static = zm.static_reaction(problem.body.mass)
    assert np.allclose(rest.tangential, static[0]) and np.allclose(rest.normal, static[1])
    assert zm.object_mass == 6.0                                                  # the carried bag's weight too
    # the shoulder's load pulls -80 N, the handle's -20 N
    assert abs(static[0] - (-(problem.body.mass + 6.0) * zm.gravity[0] + 80.0 + 20.0)) < 1e-9

    term = next(t for _, t in problem.costs if isinstance(t, ComAccelerationCost))
    ev = problem.evaluate(x0)
    weight = problem.body.mass * np.linalg.norm(zm.gravity)
    r_t = (ev.zmp.tangential - static[0]) / weight
    r_n = (ev.zmp.normal - static[1]) / weight
    expected = float((problem.samples.weight * ev.dt) @ (r_t ** 2 + r_n ** 2))
    assert np.isclose(term.evaluate(ev).value[0], expected)


def _outside_structure(problem, x) -> dict:
    """Per constraint term, how many non-zero Jacobian entries fall outside ``_structure``."""
    from pipeline.solve.ipopt import _structure

    rows, cols, blocks = _structure(problem)
    declared = np.zeros((rows.max() + 1, problem.layout.n), bool)
    declared[rows, cols] = True
    out = {}
    for term, offset, count in blocks:
        jac = term.evaluate(problem.evaluate(x)).jac.toarray()
        out[term.name] = int(((jac != 0) & ~declared[offset:offset + count]).sum())
    return out


@pytest.mark.parametrize("standing", [False, True])
def test_constraint_jacobians_stay_inside_the_declared_sparsity(standing):
    """IPOPT is given only the entries of ``_structure``: a term writing outside it would be silently cut.
    Steady ends (mirrored start and end rows) and rest ends, a carried object held clear of the trunk."""
    problem, x0 = small_problem(standing=standing)
    x = x0 + np.random.default_rng(3).normal(0.0, 0.01, x0.shape)
    assert all(v == 0 for v in _outside_structure(problem, x).values()), _outside_structure(problem, x)


def test_a_points_rows_declare_only_the_coordinates_of_its_chain():
    """``Kinematics.dependence``: at random states the Jacobians of every point are exactly 0 outside it and
    not 0 inside it (so the declared pattern is neither too small nor padded); a foot point depends on the
    pelvis, the trunk and its own leg, a hand on the pelvis, the trunk and its own arm."""
    problem, _ = small_problem()
    kin, body = problem.kin, problem.body
    rng = np.random.default_rng(5)
    q, qd, qdd = (rng.uniform(-0.6, 0.6, (20, body.n_coordinates)) for _ in range(3))
    data = kin.evaluate(q, qd, qdd, derivatives=True)
    depends = kin.dependence(np.arange(len(kin.names)))
    for name, k in kin.index.items():
        moves = np.zeros(body.n_coordinates, bool)
        for jac in (data.jac, data.dvel_dq, data.dacc_dq, data.dacc_dqd):
            moves |= np.any(jac[:, k] != 0.0, axis=(0, 1))
        assert not np.any(moves & ~depends[k]), name                   # nothing outside: IPOPT would cut it
        assert not np.any(depends[k] & ~moves), name                    # nothing padded
    coords = body.coordinates
    foot = {c for c, d in zip(coords, depends[kin.index["l_toe"]], strict=True) if d}
    assert {"pelvis_x", "pelvis_y", "l_ankle"} <= foot and not foot & {"r_knee", "r_ankle", "l_shoulder"}, foot


def test_the_declared_coordinates_drop_only_zeros():
    """``Constraint.depends`` cuts a row's Jacobian to the coordinates it declares (``Evaluation.chain``), so the check
    above cannot see a mask that is too narrow; here every term's Jacobian with the masks equals, entry for entry,
    the one built with every coordinate kept (``Layout.column_mask`` all true)."""
    from pipeline.formulation.layout import ACTIVE, Layout

    for standing in (False, True):
        problem, x0 = small_problem(standing=standing)
        x = x0 + np.random.default_rng(4).normal(0.0, 0.01, x0.shape)
        masked = {t.name: t.evaluate(problem.evaluate(x)).jac.toarray() for t in problem.constraints}
        keep = Layout.column_mask
        Layout.column_mask = lambda self, d: np.ones((len(d), ACTIVE * self.n_coord + self.time_width), bool)
        try:
            problem._cache = None
            full = {t.name: t.evaluate(problem.evaluate(x)).jac.toarray() for t in problem.constraints}
        finally:
            Layout.column_mask = keep
        for name, jac in masked.items():
            np.testing.assert_array_equal(jac, full[name], err_msg=name)
        assert any(np.count_nonzero(masked[n]) < masked[n].size for n in masked)


def test_a_pattern_that_only_stands_builds_its_problem():
    """``[LST]``: no free foot point (no clearance rows) and no single support; terms without rows keep their
    (0, 13) masks and (0, n) Jacobians (``Evaluation.local`` and ``Layout.column_mask`` take empty ones)."""
    from pipeline.predict.steps import build_problem
    from pipeline.scenario.reader import parse_scenario
    from pipeline.solve.ipopt import _structure

    doc = {"name": "stand", "stepping": {"pattern": ["LST"], "total_time": 1.0},
           "boundary": [{"point": "l_toe", "at": "start", "x": 0.0}], "samples_per_stage": 6}
    problem, x0, _ = build_problem(parse_scenario(doc, "inline"))
    rows, cols, blocks = _structure(problem)
    values = problem.constraint_values(x0)
    assert any(count == 0 for _, _, count in blocks)
    assert all(tv.jac.shape == (count, problem.layout.n) for (_, tv, _, _), (_, _, count) in
               zip(values, blocks, strict=True))


def test_every_term_builds_its_jacobian_on_the_pattern_it_declares():
    """``pipeline.solve.ipopt._values_on`` hands IPOPT a Jacobian's data as it is only when its CSR pattern is the
    declared one; otherwise it reads entry by entry (correct, but slow: rows built as a sum of two
    CSR arrays take that path at every iteration)."""
    from pipeline.solve.ipopt import _structure, _term_pattern

    for standing in (False, True):
        problem, x0 = small_problem(standing=standing)
        rows, cols, blocks = _structure(problem)
        for (term, tv, _, _), (_, offset, count) in zip(problem.constraint_values(x0), blocks, strict=True):
            indptr, indices = _term_pattern(rows, cols, offset, count)
            assert np.array_equal(tv.jac.indptr, indptr) and np.array_equal(tv.jac.indices, indices), term.name


def test_the_sparsity_check_sees_a_term_that_couples_distant_samples():
    """Negative control: a row declared at the first sample that depends on the last one is caught."""
    from pipeline.formulation import Constraint, TermValue

    class EndMinusStart(Constraint):
        name = "end_minus_start"

        def rows(self):
            return np.array([0])

        def bounds(self):
            return np.zeros(1), np.zeros(1)

        def evaluate(self, ev):
            e = np.eye(ev.q.shape[1])[:1]
            jac = ev.chain(np.array([len(ev.q) - 1]), e) - ev.chain(np.array([0]), e)
            return TermValue(ev.q[-1, :1] - ev.q[0, :1], jac, self.rows())

    problem, x0 = small_problem()
    saved = list(problem.constraints)
    try:
        problem.constraints.append(EndMinusStart(problem))
        assert _outside_structure(problem, x0)["end_minus_start"] > 0
    finally:
        problem.constraints[:] = saved


def test_samples_per_stage_is_rounded_up_to_put_a_sample_on_every_knot():
    from pipeline.formulation import samples_per_stage

    assert [samples_per_stage(n, 3) for n in (1, 9, 10, 12)] == [3, 9, 12, 12]
    assert samples_per_stage(5, 2) == 6 and samples_per_stage(7, 1) == 7


def test_span_blocked_gauss_newton_equals_the_dense_product():
    """``Evaluation.gauss_newton`` (span blocks) against ``chain``'s dense rows x n product, and the three
    Gauss-Newton terms built on it against that product of their own residual gradients."""

    problem, x0 = small_problem()
    ev = problem.evaluate(x0)
    rng = np.random.default_rng(3)
    rows = np.repeat(np.arange(len(problem.samples)), 3)
    gq, gqd, gqdd = (rng.normal(size=(len(rows), problem.layout.n_coord)) for _ in range(3))
    w = rng.uniform(0.1, 1.0, len(rows))
    matrix = problem.layout.hessian.matrix
    for args in ((gq,), (gq, gqd), (gq, gqd, gqdd)):
        g = ev.chain(rows, *args).toarray()
        dense = (g * w[:, None]).T @ g
        assert np.abs(matrix(ev.gauss_newton(rows, w, *args)).toarray() - dense).max() <= 1e-12 * np.abs(dense).max()
    n, k = ev.q.shape
    eye = np.tile(np.eye(k), (n, 1))
    c = rng.uniform(0.1, 1.0, n)
    for order in (0, 1, 2):          # the coordinate residuals' direct blocks against the generic rows
        args = [np.zeros_like(eye), None, None]
        args[order] = eye
        generic = ev.gauss_newton(np.repeat(np.arange(n), k), np.repeat(c, k), *args)
        direct = ev.coordinate_gauss_newton(order, c)
        assert np.abs(direct - generic).max() <= 1e-12 * np.abs(generic).max(), order
        cw = rng.uniform(0.1, 60.0, k)   # per-coordinate weights (the posture term's): rows weigh c_n cw_k
        generic = ev.gauss_newton(np.repeat(np.arange(n), k), np.outer(c, cw).ravel(), *args)
        direct = ev.coordinate_gauss_newton(order, c, cw)
        assert np.abs(direct - generic).max() <= 1e-12 * np.abs(generic).max(), order
        assert np.abs(ev.coordinate_gauss_newton(order, c) - generic).max() > 1e-3 * np.abs(generic).max()
    from pipeline.formulation.effort import normalized_torques
    _, dr = normalized_torques(ev)
    n, joints = dr["q"].shape[:2]
    g = ev.chain(np.repeat(np.arange(n), joints), *(dr[k].reshape(n * joints, -1) for k in ("q", "qd", "qdd")))
    g = g.toarray()
    c = np.repeat(2.0 * problem.samples.weight * ev.dt, joints)
    dense = (g * c[:, None]).T @ g
    effort = next(t for _, t in problem.costs if t.name == "effort")
    assert np.abs(matrix(effort.gauss_newton(ev)).toarray() - dense).max() <= 1e-12 * np.abs(dense).max()


def _walk(steps: int):
    """A level walk of ``steps`` steps (``1 + 2 * steps`` stages), 0.5 m and 0.65 s each."""
    from pipeline.scenario.reader import parse_scenario

    pattern = ["LDS"] + [s for i in range(steps) for s in (("LSS", "RDS") if i % 2 == 0 else ("RSS", "LDS"))]
    return parse_scenario({"name": f"walk-{steps}", "stepping": {"pattern": pattern, "total_time": 0.65 * steps},
                           "boundary": [{"point": "l_toe", "at": "start", "x": 0.0},
                                        {"point": "l_toe", "at": "end", "x": 0.5 * steps}]}, "inline")


def test_jacobian_and_hessian_nonzeros_per_row_do_not_grow_with_the_stages():
    """The local formulation (docs/decisions.md#end-times): every constraint row touches 52 control-point columns
    and a few end times, and every Hessian row a few spans' worth, however long the walk; counted both on the declared
    structure IPOPT gets and on the Jacobian's actual nonzeros at the initial guess."""
    from pipeline.predict.steps import build_problem
    from pipeline.solve.ipopt import _structure

    per_row = {}
    for steps in (2, 4, 8, 16):
        problem, x0, _ = build_problem(_walk(steps))
        rows, cols, _ = _structure(problem)
        declared = np.bincount(rows).max()
        actual = max(np.diff(tv.jac.indptr).max() for _, tv, _, _ in problem.constraint_values(x0))
        hess = problem.layout.hessian.matrix(np.ones(len(problem.layout.hessian.rows)))
        per_row[len(problem.stages)] = (declared, actual, np.diff(hess.indptr).max(), problem.layout.n)
    # from 9 stages on the same; the 5-stage walk's steady rows (first and last sample) share end times
    longer = list(per_row.values())[1:]
    for k in range(3):
        assert len({v[k] for v in longer}) == 1 and per_row[5][k] <= longer[0][k], per_row
    assert longer[0][0] <= 13 * 4 * 2 + 2 * 4, per_row                     # a steady row: 2 samples
    assert longer[0][1] <= 13 * 4 + 4 and longer[-1][2] < longer[-1][3] / 4, per_row


def test_the_nonzero_count_would_see_dense_duration_columns():
    """Negative control: with the durations (not the end times) as variables, a sample's row would touch every
    earlier stage's column; the same count on such a row grows with the stages."""
    from pipeline.predict.steps import build_problem

    counts = []
    for steps in (2, 8):
        problem, _, _ = build_problem(_walk(steps))
        lay = problem.layout
        last = len(problem.samples) - 1
        window = problem.sample_columns[last]
        cumulative = np.arange(lay.n_ctrl_vars, lay.n_ctrl_vars + lay.n_stages)   # d t_last / d durations: all
        counts.append((len(window), len(np.union1d(window[window < lay.n_ctrl_vars], cumulative))))
    assert counts[0][0] == counts[1][0] and counts[1][1] > counts[0][1]


def test_ipopt_reads_jacobian_values_at_the_declared_pattern_whatever_the_arrays_own():
    """``pipeline.solve.ipopt._values_on``: a Jacobian on exactly the declared pattern gives its data; one whose
    pattern lost entries (a CSR sum drops exact zeros) is read entry by entry, zeros where it has none."""
    from scipy import sparse

    from pipeline.solve.ipopt import _structure, _term_pattern, _values_on

    problem, x0 = small_problem()
    rows, cols, blocks = _structure(problem)
    for (term, tv, _, _), (_, offset, count) in zip(problem.constraint_values(x0), blocks, strict=True):
        pattern = _term_pattern(rows, cols, offset, count)
        dense = tv.jac.toarray()
        expected = dense[np.repeat(np.arange(count), np.diff(pattern[0])), pattern[1]]
        np.testing.assert_array_equal(_values_on(tv.jac, pattern), expected, err_msg=term.name)
        pruned = sparse.csr_array(np.where(np.arange(dense.size).reshape(dense.shape) % 3 == 0, 0.0, dense))
        np.testing.assert_array_equal(_values_on(pruned, pattern), np.where(
            (np.repeat(np.arange(count), np.diff(pattern[0])) * dense.shape[1] + pattern[1]) % 3 == 0, 0.0, expected))


def test_a_stage_without_duration_is_refused_not_evaluated():
    """End times that do not increase have no splines: the evaluation raises ``DegenerateStages``, which the
    IPOPT callbacks turn into an evaluation error (IPOPT then shortens its step)."""
    import cyipopt
    import pytest

    from pipeline.formulation import DegenerateStages
    from pipeline.solve.ipopt import _evaluation_error

    problem, x0 = small_problem()
    lay = problem.layout
    ctrl, durations = lay.split(x0)
    durations[2] = -0.01
    bad = lay.join(ctrl, durations)
    with pytest.raises(DegenerateStages, match="stage 2"):
        problem.evaluate(bad)
    with pytest.raises(cyipopt.CyIpoptEvaluationError):
        _evaluation_error(lambda x: problem.cost(x))(bad)
    assert np.isfinite(problem.cost(x0)[0])            # the problem is still usable



def test_torques_from_the_evaluations_points_equal_those_from_every_point():
    """An evaluation computes the kinematics of ``Problem.kinematic_points`` only (not the knees, elbows,
    ankles...): the joint torques and their derivatives from that data equal those from every point's, and
    asking such data for a point it lacks is an error, not a wrong row."""
    import pytest

    from pipeline.model.torques import plan_torques

    problem, x0 = small_problem()
    problem._cache = None
    ev = problem.evaluate(x0 + np.random.default_rng(3).normal(0.0, 0.01, x0.shape))
    assert len(problem.kinematic_points) < len(problem.kin.names)
    from pipeline.model.stepping import support_points
    from pipeline.model.torques import joint_torques

    subset = plan_torques(problem, ev, derivatives=True)          # the evaluation's points and its ZMP
    trailing, leading = support_points(problem.stages, problem.samples.stage, problem.body.foot_points)
    held = ev.kinematics
    full = joint_torques(problem.kin, problem.zmp_model, ev.q, ev.qd, ev.qdd, trailing, leading, True,
                         data=problem.kin.evaluate(ev.q, ev.qd, ev.qdd, derivatives=True))   # ZMP recomputed
    np.testing.assert_allclose(subset.torque, full.torque, rtol=1e-12, atol=1e-9)
    for w in ("q", "qd", "qdd"):
        np.testing.assert_allclose(subset.dtorque[w], full.dtorque[w], rtol=1e-12, atol=1e-9)
    np.testing.assert_array_equal(subset.share, full.share)
    assert np.abs(full.torque).max() > 10.0                      # real torques, not zeros agreeing
    missing = np.setdiff1d(np.arange(len(problem.kin.names)), problem.kinematic_points)[:1]
    with pytest.raises(KeyError, match="not computed"):
        held.slot(missing)
