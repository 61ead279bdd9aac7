"""The derivative registry: every analytical Jacobian against central finite differences.

Each case builds ``(fun, jac, x0)`` at a random point; ``check_jacobian``
(the same helper ``--check-gradients`` uses) must find a relative error of at
most 1e-6.  A Jacobian that a module offers but that is missing here fails
``test_registry_covers_every_jacobian``.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from pipeline.formulation.derivcheck import check_jacobian
from pipeline.model.bspline import BasisSamples, basis_samples, clamped_knot_vector, window_derivatives
from pipeline.model.kinematics import KinematicsData
from pipeline.model.torques import JointTorques, joint_torques
from pipeline.model.zmp import AppliedLoad, ZMPData, ZMPModel, gravity_vector
from tests.conftest import random_state

RTOL = 1e-6
STATE = ("q", "qd", "qdd")


def _state(rng, body):
    q, qd, qdd = random_state(rng, 1, body)
    return {"q": q[0], "qd": qd[0], "qdd": qdd[0]}


def kinematics_case(quantity: str, wrt: str):
    """Kinematics ``pos``/``vel``/``acc`` of every point w.r.t. one of q, qd, qdd."""
    field = {("pos", "q"): "jac", ("vel", "q"): "dvel_dq", ("vel", "qd"): "jac",
             ("acc", "q"): "dacc_dq", ("acc", "qd"): "dacc_dqd", ("acc", "qdd"): "jac"}[(quantity, wrt)]

    def build(rng, body, kin):
        s = _state(rng, body)

        def evaluate(x, derivatives):
            st = dict(s, **{wrt: x})
            return kin.evaluate(st["q"][None], st["qd"][None], st["qdd"][None], derivatives=derivatives)

        def fun(x):
            return getattr(evaluate(x, False), quantity).ravel()

        def jac(x):
            return getattr(evaluate(x, True), field)[0].reshape(-1, len(x))

        return fun, jac, s[wrt]
    return build


def zmp_case(quantity: str, wrt: str):
    """ZMP ``x``, ``normal`` or ``tangential`` w.r.t. one of q, qd, qdd, with loads and a carried object on a
    slope."""
    dfield = {"x": "dx", "normal": "dnormal", "tangential": "dtangential"}[quantity]

    def build(rng, body, kin):
        loads = [AppliedLoad(p, tuple(rng.uniform(-200, 200, 2)), float(rng.uniform(-10, 10)))
                 for p in ("shoulder", "r_hand", "l_hand")] + _object(rng)
        model = ZMPModel(kin, gravity_vector(rng.uniform(-0.5, 0.5)), loads)
        while True:
            s = _state(rng, body)
            if abs(model.evaluate(s["q"][None], s["qd"][None], s["qdd"][None]).normal[0]) > 100.0:
                break

        def evaluate(x, derivatives):
            st = dict(s, **{wrt: x})
            return model.evaluate(st["q"][None], st["qd"][None], st["qdd"][None], derivatives=derivatives)

        def fun(x):
            return getattr(evaluate(x, False), quantity)

        def jac(x):
            return getattr(evaluate(x, True), dfield)[wrt]

        return fun, jac, s[wrt]
    return build


def _object(rng) -> list:
    """A carried object held by both hands: point masses that follow the hands' accelerations."""
    mass = float(rng.uniform(5.0, 30.0))
    return [AppliedLoad(p, (0.0, 0.0), 0.0, mass / 2, "box") for p in ("r_hand", "l_hand")]


def _torque_model(rng, kin):
    loads = [AppliedLoad(p, tuple(rng.uniform(-200, 200, 2)), float(rng.uniform(-10, 10)))
             for p in ("shoulder", "r_hand")] + _object(rng)
    return ZMPModel(kin, gravity_vector(rng.uniform(-0.5, 0.5)), loads)


def _torque_functions(model, kin, s, wrt, on_point, clipped=False):
    def evaluate(x, derivatives):
        st = dict(s, **{wrt: x})
        return joint_torques(kin, model, st["q"][None], st["qd"][None], st["qdd"][None], *on_point,
                             derivatives=derivatives)

    def fun(x):
        return evaluate(x, not clipped).torque.ravel()

    def jac(x):
        return evaluate(x, True).dtorque[wrt][0]
    return fun, jac


def torque_case(wrt: str, at_point: bool = False):
    """Joint torques (every coordinate's generalized force) w.r.t. q, qd or qdd, loads on a slope, the
    ground force shared between a heel and the other foot's toe; ``at_point``: at a state whose ZMP lies
    exactly on the trailing point, as at every stage change (the share's kink when clipped)."""
    def build(rng, body, kin):
        model = _torque_model(rng, kin)
        pts = (["l_heel"], ["r_toe"])
        while True:
            s = _state(rng, body)
            if abs(model.evaluate(s["q"][None], s["qd"][None], s["qdd"][None]).normal[0]) > 100.0:
                break
        if at_point:
            s = _zmp_on_point(model, kin, s, pts[0][0])
        fun, jac = _torque_functions(model, kin, s, wrt, pts)
        return fun, jac, s[wrt]
    return build


def _zmp_on_point(model, kin, s, point):
    """The state with the pelvis's x acceleration chosen so that the ZMP lies exactly on ``point``
    (x_ZMP is affine in it; the points do not move with it)."""
    ix = kin.body.coordinate_index("pelvis_x")
    z = model.evaluate(s["q"][None], s["qd"][None], s["qdd"][None], derivatives=True)
    target = kin.evaluate(s["q"][None], points=np.array([kin.index[point]])).pos[0, 0, 0]
    qdd = s["qdd"].copy()
    qdd[ix] += (target - z.x[0]) / z.dx["qdd"][0, ix]
    return dict(s, qdd=qdd)


def _spline_setup(rng):
    breaks = np.cumsum(np.concatenate([[0.0], rng.uniform(0.1, 0.6, 6)]))
    knots, dknots = clamped_knot_vector(breaks)
    n_spans = len(breaks) - 1
    span = np.repeat(np.arange(3, 3 + n_spans), 5)
    frac = np.tile(np.linspace(0.0, 1.0, 5), n_spans)
    ctrl = rng.normal(size=(len(knots) - 4, 2))
    return breaks, span, frac, ctrl


def spline_knot_case(order: int):
    """Spline values (order 0), rates (1), accelerations (2) w.r.t. the breakpoints, samples moving."""
    def build(rng, body, kin):
        breaks, span, frac, ctrl = _spline_setup(rng)

        def curve(x):
            knots, dknots = clamped_knot_vector(x)
            return basis_samples(knots, window_derivatives(dknots, span), span, frac).curve(ctrl)

        def fun(x):
            return curve(x)[order].ravel()

        def jac(x):
            return curve(x)[3 + order].reshape(-1, len(x))

        return fun, jac, breaks
    return build


def spline_ctrl_case(order: int):
    """Spline values/rates/accelerations w.r.t. the control points (``N``, ``N1``, ``N2``)."""
    def build(rng, body, kin):
        breaks, span, frac, ctrl = _spline_setup(rng)
        knots, dknots = clamped_knot_vector(breaks)
        b = basis_samples(knots, window_derivatives(dknots, span), span, frac)
        shape = ctrl.shape

        def fun(x):
            return b.curve(x.reshape(shape))[order].ravel()

        def jac(x):
            basis = b.dense(shape[0], order)
            return np.kron(basis, np.eye(shape[1]))   # rows (sample, column), cols (ctrl, column)

        return fun, jac, ctrl.ravel()
    return build


REGISTRY = {
    **{f"kinematics.{q}/{w}": kinematics_case(q, w)
       for q, w in [("pos", "q"), ("vel", "q"), ("vel", "qd"), ("acc", "q"), ("acc", "qd"), ("acc", "qdd")]},
    **{f"zmp.{q}/{w}": zmp_case(q, w) for q in ("x", "normal", "tangential") for w in STATE},
    **{f"torques.tau/{w}": torque_case(w) for w in STATE},
    **{f"torques.tau_at_stage_change/{w}": torque_case(w, at_point=True) for w in STATE},
    **{f"bspline.order{k}/knots": spline_knot_case(k) for k in range(3)},
    **{f"bspline.order{k}/ctrl": spline_ctrl_case(k) for k in range(3)},
}


def test_registry_covers_every_jacobian():
    """Every derivative a data class carries has registry cases."""
    kin_fields = {f.name for f in dataclasses.fields(KinematicsData)} - {"pos", "vel", "acc", "chain", "points"}
    assert kin_fields == {"jac", "dvel_dq", "dacc_dq", "dacc_dqd"}
    zmp_fields = {f.name for f in dataclasses.fields(ZMPData) if f.name.startswith("d")}
    for f in zmp_fields:
        quantity = f[1:]
        assert all(f"zmp.{quantity}/{w}" in REGISTRY for w in STATE), f
    assert {f.name for f in dataclasses.fields(JointTorques)} == {"torque", "share", "dtorque"}
    assert all(f"torques.tau/{w}" in REGISTRY for w in STATE)
    spline_fields = {f.name for f in dataclasses.fields(BasisSamples) if f.name.startswith("dN")}
    assert spline_fields == {"dN", "dN1", "dN2"}
    assert all(f"bspline.order{k}/knots" in REGISTRY for k in range(3))


# --- the formulation's terms (pipeline.formulation) ------------------------------------------

from tests.problems import formulation_cases, small_problem  # noqa: E402

REGISTRY.update(formulation_cases())


def test_registry_covers_every_formulation_term():
    import inspect

    import pipeline.formulation as formulation

    bases = {formulation.Term, formulation.Cost, formulation.Constraint, formulation.ResidualCost,
             formulation.CoordinateResidualCost}
    classes = {obj for _, obj in inspect.getmembers(formulation, inspect.isclass)
               if issubclass(obj, formulation.Term) and obj not in bases and not obj.__name__.startswith("_")}
    assert set(formulation.BUILT_IN) <= classes, "a built-in term is not exported"
    covered = {"Integral"} | {c.__name__ for c in classes
                              if {f"formulation.{c.name}", f"formulation.toes.{c.name}"} & set(REGISTRY)}
    assert {c.__name__ for c in classes} <= covered, "a term is missing from REGISTRY"


@pytest.mark.parametrize("name", ["smoothness", "posture"])
def test_gauss_newton_hessian_is_exact_for_quadratic_terms(name):
    problem, x0 = small_problem()
    term = next(t for _, t in problem.costs if t.name == name)
    lay = problem.layout
    cols = np.arange(0, lay.n_ctrl_vars, 7)

    def grad(z):
        return term.evaluate(problem.evaluate(z)).jac[0]

    from pipeline.formulation.derivcheck import finite_difference_jacobian
    fd = finite_difference_jacobian(grad, x0, columns=cols)[: lay.n_ctrl_vars]
    gn = lay.hessian.matrix(term.gauss_newton(problem.evaluate(x0))).toarray()[: lay.n_ctrl_vars][:, cols]
    assert np.abs(fd - gn).max() <= 1e-5 * np.abs(gn).max()


CASES = [(name, seed) for name in sorted(REGISTRY)
         for seed in (range(1) if name.startswith("formulation.") else range(3))]


@pytest.mark.parametrize("name,seed", CASES)
def test_jacobian_matches_finite_differences(name, seed, body, kin):
    fun, jac, x0 = REGISTRY[name](np.random.default_rng(seed), body, kin)
    result = check_jacobian(name, fun, jac, x0, rtol=RTOL)
    assert result.passed, str(result)


@pytest.mark.parametrize("name", ["kinematics.acc/q", "zmp.x/q", "bspline.order2/knots", "formulation.strength",
                                  "formulation.toes.zmp_support", "formulation.toes.single_support_durations",
                                  "formulation.toes.passive_torque"])
def test_checker_rejects_a_sign_flipped_jacobian(name, body, kin):
    fun, jac, x0 = REGISTRY[name](np.random.default_rng(0), body, kin)
    result = check_jacobian(name, fun, lambda x: -jac(x), x0, rtol=RTOL)
    assert not result.passed and result.rel_error > 1.0


def test_the_clipped_share_would_fail_at_a_stage_change(body, kin):
    """Negative control of ``torques.tau_at_stage_change``: differentiating the clipped share, whose kink
    lies exactly on the stage change's state, disagrees with finite differences; the smooth ratio does not."""
    rng = np.random.default_rng(0)
    model = _torque_model(rng, kin)
    pts = (["l_heel"], ["r_toe"])
    s = _zmp_on_point(model, kin, _state(rng, body), "l_heel")
    ix = body.coordinate_index("pelvis_x")
    z = model.evaluate(s["q"][None], s["qd"][None], s["qdd"][None])
    assert abs(z.x[0] - kin.evaluate(s["q"][None]).pos[0, kin.index["l_heel"], 0]) < 1e-12
    fun, jac = _torque_functions(model, kin, s, "qdd", pts, clipped=True)
    cols = np.array([ix])
    assert not check_jacobian("clipped", fun, jac, s["qdd"], rtol=RTOL, columns=cols).passed
    fun, jac = _torque_functions(model, kin, s, "qdd", pts)
    assert check_jacobian("smooth", fun, jac, s["qdd"], rtol=RTOL, columns=cols).passed


def test_checker_rejects_one_wrong_entry(body, kin):
    fun, jac, x0 = REGISTRY["zmp.x/qdd"](np.random.default_rng(0), body, kin)

    def wrong(x):
        j = np.array(jac(x), copy=True)
        j[0, 4] *= 1.01
        return j
    assert not check_jacobian("perturbed", fun, wrong, x0, rtol=RTOL).passed
