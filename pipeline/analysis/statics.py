"""Static limits of a scenario: can a standing posture balance its loads and slope at all?

A gait with single-support stages needs, at some moment of each of them, the
body's ZMP between the stance heel and toe (with the planning margin); over a
motion that neither speeds up nor slows down on average the ZMP is, on
average, the *static* one (Eq. 6 with zero velocities and accelerations).  So
if no posture within the joint ranges puts the static ZMP inside a flat
foot's support, the loads and the slope cannot be carried, and the question
"why did it not converge" has a physical answer with numbers.

``static_balance`` finds the posture (stance foot flat, heel at x = 0, the
other foot above the ground, every coordinate within its limits, the points
on a handle at its height and x: ``loads[i].handle``) whose static
ZMP lies deepest inside ``[heel + zmp_margin, toe - zmp_margin]`` (SLSQP on
the 13 coordinates, analytical gradients from ``ZMPModel``).  Beside it, the
two limits that do not depend on the posture: friction (the static ground
reaction's ``|F_t| / F_n`` against ``friction_use * mu``) and the normal force
(``F_n`` against ``min_normal_force`` body weights).  ``load_limit`` and
``slope_limit`` find, by bisection, the largest factor on the loads and the
steepest slopes for which all three hold.

That limit is necessary, not sufficient.  The stepping pattern also hands the
support from one foot to the next at single points (the ZMP is at the stance
toe when the other heel strikes, at the new stance heel when the old toe lifts;
``pipeline.formulation.ZMPSupport``), so during each single support the ZMP
must travel the whole foot.  ``zmp_reach_m`` is how far a standing posture can
move the static ZMP (the rearmost and foremost over the joint ranges,
relative to the stance heel): where it does not cover the foot, the gait must
make up the gap with the body's acceleration at every hand-over (a gap ``d``
at CoM height ``h`` needs about ``g d / h``), which a few steps in a row may
not allow.  A motion whose end states are free may also, by slowing down,
carry a little more than the static limit for a short time; a steady or
resting task cannot.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np
from scipy.optimize import minimize

from pipeline.formulation.options import options_from
from pipeline.model.body import STANDARD_GRAVITY, Body
from pipeline.model.kinematics import Kinematics
from pipeline.model.zmp import ZMPModel, gravity_vector, handle_groups

#: The stance foot of the static posture (left; the body is symmetric) and the free one.
STANCE, SWING = "l", "r"
#: Bisection tolerance of the limits (relative to the load, absolute in rad for slopes).
LIMIT_TOLERANCE = 1e-3


@dataclass(frozen=True)
class StaticBalance:
    """The best static posture for one set of loads and slope, and the posture-free limits.

    Attributes
    ----------
    zmp_margin_m : float
        Signed distance of the best posture's static ZMP inside the
        single-support base reduced by the planning margin [m]; negative
        means no posture within the joint ranges balances.
    zmp_offset_m : float
        Where that ZMP lies relative to the reduced base [m]: 0 inside,
        negative behind the heel side, positive ahead of the toe side.
    posture : ndarray, shape (13,)
        The best posture [m, rad] (stance heel at x = 0).
    at_limit : tuple of (str, float)
        The stance leg's and trunk's coordinates at a joint limit in that
        posture (what bounds the lean), with the limit [rad].
    friction_needed, friction_available : float
        ``|F_t| / F_n`` of the static ground reaction, and ``friction_use * mu``.
    normal_force_bw, normal_force_min_bw : float
        Static normal reaction and its lower bound, in body weights.
    trunk_lean_rad, legs_incline_rad : float
        Forward lean of the trunk from the plumb line and of the stance
        ankle-to-hip line, in the best posture [rad].
    zmp_reach_m : tuple of float, or None
        Rearmost and foremost static ZMP over the standing postures, from
        the stance heel along the foot [m] (None when not computed).
    foot_length_m, com_height_m : float
        Heel-to-toe length of the stance foot, and the best posture's CoM
        height above the stance heel [m].
    """

    zmp_margin_m: float
    zmp_offset_m: float
    posture: np.ndarray
    at_limit: tuple
    friction_needed: float
    friction_available: float
    normal_force_bw: float
    normal_force_min_bw: float
    trunk_lean_rad: float
    legs_incline_rad: float
    zmp_reach_m: tuple | None = None
    foot_length_m: float = float("nan")
    com_height_m: float = float("nan")

    @property
    def balances(self) -> bool:
        """A posture puts the static ZMP inside the reduced single-support base."""
        return self.zmp_margin_m >= 0.0

    @property
    def feasible(self) -> bool:
        """All three static conditions hold: ZMP, friction, normal force."""
        return (self.balances and self.friction_needed <= self.friction_available
                and self.normal_force_bw >= self.normal_force_min_bw)

    def reasons(self) -> list[str]:
        """One sentence with numbers per violated condition (empty when feasible)."""
        out = []
        if self.normal_force_bw < self.normal_force_min_bw:
            out.append(f"statics: the loads leave {self.normal_force_bw:.2f} body weights on the ground at rest; "
                       f"the plan keeps at least {self.normal_force_min_bw:.2f}")
        if self.friction_needed > self.friction_available:
            out.append(f"statics: the loads and the slope need friction |F_t|/F_n = {self.friction_needed:.2f} "
                       f"at rest; the plan may use {self.friction_available:.2f}")
        if not self.balances:
            side = "behind the heel" if self.zmp_offset_m < 0 else "ahead of the toe"
            limits = ", ".join(f"{name} {np.degrees(v):.0f} deg" for name, v in self.at_limit) or "none"
            out.append(f"statics: no standing posture within the joint ranges keeps the static ZMP on the foot: "
                       f"the best one (trunk lean {np.degrees(self.trunk_lean_rad):.0f} deg, stance leg "
                       f"{np.degrees(self.legs_incline_rad):.0f} deg) leaves it {100 * abs(self.zmp_margin_m):.1f} "
                       f"cm {side} (margin included); at their limits: {limits}")
        return out

    def reach_gaps(self) -> tuple[float, float]:
        """How far the static ZMP falls short of the heel and of the toe [m] (0 when it reaches them)."""
        if self.zmp_reach_m is None:
            return 0.0, 0.0
        rear, fore = self.zmp_reach_m
        return max(0.0, rear), max(0.0, self.foot_length_m - fore)

    def gait_notes(self) -> list[str]:
        """When the statics hold but standing cannot move the ZMP over the whole foot: the gap, with numbers."""
        out = []
        rear, fore = self.zmp_reach_m or (0.0, self.foot_length_m)
        heel_gap, toe_gap = self.reach_gaps()
        for gap, edge, where, verb in ((toe_gap, "toe", f"no further forward than {100 * fore:.1f} cm", "slow down"),
                                       (heel_gap, "heel", f"no further back than {100 * rear:.1f} cm", "speed up")):
            if gap > 1e-3:
                accel = STANDARD_GRAVITY * gap / self.com_height_m
                out.append(f"statics: standing, the loads let the static ZMP come {where} from the heel of the "
                           f"{100 * self.foot_length_m:.1f} cm foot; the stepping pattern hands the support over at "
                           f"the {edge}, so the body must {verb} by about {accel:.1f} m/s^2 "
                           f"at every hand-over ({100 * gap:.1f} cm short)")
        return out

    def as_dict(self) -> dict:
        return {"zmp_margin_m": self.zmp_margin_m, "zmp_offset_m": self.zmp_offset_m,
                "friction_needed": self.friction_needed, "friction_available": self.friction_available,
                "normal_force_bw": self.normal_force_bw, "normal_force_min_bw": self.normal_force_min_bw,
                "trunk_lean_deg": float(np.degrees(self.trunk_lean_rad)),
                "legs_incline_deg": float(np.degrees(self.legs_incline_rad)),
                "at_limit": {name: float(v) for name, v in self.at_limit}, "feasible": self.feasible,
                "zmp_reach_m": None if self.zmp_reach_m is None else list(self.zmp_reach_m),
                "foot_length_m": self.foot_length_m, "com_height_m": self.com_height_m}


class _Posture:
    """The static posture problem of one body, gravity and set of loads."""

    def __init__(self, body: Body, gravity: np.ndarray, loads, zmp_margin: float) -> None:
        self.body = body
        self.kin = Kinematics(body)
        self.model = ZMPModel(self.kin, gravity, loads)
        self.slope = float(np.arctan2(-gravity[0], -gravity[1]))
        feet = {f"{STANCE}_heel", f"{STANCE}_toe", f"{SWING}_heel", f"{SWING}_toe", f"{STANCE}_ankle"}
        #: a handle's points at its height and at its first point's x (``loads[i].handle``): (point, height, first)
        self.grips = [(p, height, points[0]) for height, points in handle_groups(loads).values() for p in points]
        named = sorted(feet | {p for p, _, _ in self.grips})
        self.rows = np.array([self.kin.index[p] for p in named])
        self.slot = {p: i for i, p in enumerate(named)}
        heel, toe = body.local_point(f"{STANCE}_heel"), body.foot_local(f"{STANCE}_toe")    # the toes straight
        self.foot_length = float(toe[0] - heel[0])
        self.lo, self.hi = zmp_margin, self.foot_length - zmp_margin
        self.bounds = list(zip(np.where(np.isfinite(body.lower), body.lower, None),
                               np.where(np.isfinite(body.upper), body.upper, None), strict=True))

    def _feet(self, q):
        d = self.kin.evaluate(q[None], derivatives=True, points=self.rows)
        return d.pos[0], d.jac[0]

    def _zmp(self, q):
        zero = np.zeros((1, len(q)))
        z = self.model.evaluate(q[None], zero, zero, derivatives=True)
        return float(z.x[0]), z.dx["q"][0]

    def _stance(self, q):
        """The flat stance foot: heel at the origin, toe on the ground, and the points on a handle there
        (height, and the first point's x); values (3 + G,) and Jacobian (3 + G, 13)."""
        pos, jac = self._feet(q)
        h, t = self.slot[f"{STANCE}_heel"], self.slot[f"{STANCE}_toe"]
        values, rows = [pos[h, 0], pos[h, 1], pos[t, 1]], [jac[h, 0], jac[h, 1], jac[t, 1]]
        for point, height, ref in self.grips:
            k, f = self.slot[point], self.slot[ref]
            values.append(pos[k, 1] - height)
            rows.append(jac[k, 1])
            if point != ref:
                values.append(pos[k, 0] - pos[f, 0])
                rows.append(jac[k, 0] - jac[f, 0])
        return np.array(values), np.vstack(rows)

    def _clear(self, q):
        """The other foot's heel and toe above the ground; values (2,) (>= 0) and Jacobian (2, 13)."""
        pos, jac = self._feet(q)
        sh, st = self.slot[f"{SWING}_heel"], self.slot[f"{SWING}_toe"]
        return np.array([pos[sh, 1], pos[st, 1]]), np.vstack([jac[sh, 1], jac[st, 1]])

    def _on_foot(self, q) -> bool:
        """The posture keeps the stance foot flat at the origin and the other foot off the ground."""
        return np.max(np.abs(self._stance(q)[0])) <= 1e-6 and np.min(self._clear(q)[0]) >= -1e-6

    def solve(self, starts) -> tuple[float, np.ndarray]:
        """Largest ``s`` with ``lo + s <= x_ZMP <= hi - s`` over the postures; (s, q).  Variables ``v = [q, s]``."""

        def eq(v):
            return self._stance(v[:-1])[0]

        def eq_jac(v):
            jac = self._stance(v[:-1])[1]
            return np.column_stack([jac, np.zeros(len(jac))])

        def ineq(v):
            q, s = v[:-1], v[-1]
            x, _ = self._zmp(q)
            return np.concatenate([[x - self.lo - s, self.hi - x - s], self._clear(q)[0]])

        def ineq_jac(v):
            q = v[:-1]
            _, dx = self._zmp(q)
            return np.vstack([np.append(dx, -1.0), np.append(-dx, -1.0),
                              np.column_stack([self._clear(q)[1], np.zeros(2)])])

        best = (-np.inf, None)
        for q0 in starts:
            x0 = np.append(q0, min(self._zmp(q0)[0] - self.lo, self.hi - self._zmp(q0)[0]))
            res = minimize(lambda v: (-v[-1], np.append(np.zeros(len(v) - 1), -1.0)), x0, jac=True,
                           method="SLSQP", bounds=self.bounds + [(None, None)],
                           constraints=[{"type": "eq", "fun": eq, "jac": eq_jac},
                                        {"type": "ineq", "fun": ineq, "jac": ineq_jac}],
                           options={"maxiter": 300, "ftol": 1e-10})
            q = np.clip(res.x[:-1], self.body.lower, self.body.upper)
            if np.max(np.abs(self._stance(q)[0])) > 1e-6:
                continue
            x, _ = self._zmp(q)
            s = min(x - self.lo, self.hi - x)
            if s > best[0]:
                best = (s, q)
        return best

    def reach(self, starts) -> tuple[float, float]:
        """Rearmost and foremost static ZMP over the flat-footed standing postures [m from the stance heel]."""
        constraints = [{"type": "eq", "fun": lambda q: self._stance(q)[0], "jac": lambda q: self._stance(q)[1]},
                       {"type": "ineq", "fun": lambda q: self._clear(q)[0], "jac": lambda q: self._clear(q)[1]}]
        out = []
        for sign in (+1.0, -1.0):                  # +1: rearmost (minimize x), -1: foremost
            best = np.inf
            for q0 in starts:
                res = minimize(lambda q, k=sign: tuple(k * v for v in self._zmp(q)), q0, jac=True, method="SLSQP",
                               bounds=self.bounds, constraints=constraints, options={"maxiter": 300, "ftol": 1e-10})
                q = np.clip(res.x, self.body.lower, self.body.upper)
                if self._on_foot(q):
                    best = min(best, sign * self._zmp(q)[0])
            out.append(sign * best)
        return out[0], out[1]

    def upright(self, lean: float) -> np.ndarray:
        """Standing on the stance foot, flat, the whole body inclined forward by ``lean`` from the plumb line."""
        b = self.body
        q = np.zeros(b.n_coordinates)
        incline = lean + self.slope        # from the ground normal, forward positive (the plumb line is at +slope)
        q[b.coordinate_index("trunk")] = -incline
        q[b.coordinate_index(f"{STANCE}_ankle")] = incline
        q[b.coordinate_index(f"{SWING}_ankle")] = incline
        q[b.coordinate_index(f"{SWING}_hip")] = 0.2
        q[b.coordinate_index(f"{SWING}_knee")] = -0.4
        q = np.clip(q, b.lower, b.upper)
        pos, _ = self._feet(q)
        q[b.coordinate_index("pelvis_x")] -= pos[self.slot[f"{STANCE}_heel"], 0]
        q[b.coordinate_index("pelvis_y")] -= pos[self.slot[f"{STANCE}_heel"], 1]
        return q


def _loads_scaled(loads, factor: float):
    return tuple(ld.scaled(factor) for ld in loads)


def static_balance(body: Body, slope: float, loads, friction: float, zmp_margin: float, friction_use: float,
                   min_normal_force: float, starts: list | None = None, reach: bool = False) -> StaticBalance:
    """The best static posture and the posture-free conditions (see the module docstring).

    Parameters
    ----------
    body : Body
    slope : float
        Ground slope [rad], climbed in +x.
    loads : sequence of AppliedLoad
    friction : float
        The ground's Coulomb coefficient.
    zmp_margin, friction_use, min_normal_force : float
        The planning margins of ``pipeline.formulation.Options`` [m, 1, body weights].
    starts : list of ndarray, optional
        Extra starting postures for the posture search.
    reach : bool
        Also find ``zmp_reach_m`` (two more posture searches).
    """
    gravity = gravity_vector(slope)
    problem = _Posture(body, gravity, loads, zmp_margin)
    ft, fn = problem.model.static_reaction(body.mass)
    weight = body.weight
    tries = [problem.upright(a) for a in (0.0, 0.4, 0.8)] + list(starts or [])
    s, q = problem.solve(tries)
    if q is None:                                        # no start reached a flat stance foot: report the upright
        q = problem.upright(0.0)
        x, _ = problem._zmp(q)
        s = min(x - problem.lo, problem.hi - x)
    x, _ = problem._zmp(q)
    offset = x - problem.lo if x < problem.lo else (x - problem.hi if x > problem.hi else 0.0)
    tol = 1e-4
    leaning = ("trunk", f"{STANCE}_hip", f"{STANCE}_knee", f"{STANCE}_ankle")
    at_limit = tuple((name, float(body.lower[i] if abs(q[i] - body.lower[i]) < tol else body.upper[i]))
                     for i, name in enumerate(body.coordinates) if name in leaning
                     and min(abs(q[i] - body.lower[i]), abs(q[i] - body.upper[i])) < tol)
    pos, _ = problem._feet(q)
    ankle = pos[problem.slot[f"{STANCE}_ankle"]]
    hip = q[[body.coordinate_index("pelvis_x"), body.coordinate_index("pelvis_y")]]
    # from gravity-vertical: the plumb line leans forward by the slope in the ground frame
    legs = float(np.arctan2(hip[0] - ankle[0], hip[1] - ankle[1])) - slope
    trunk_lean = -(float(q[body.coordinate_index("trunk")]) + slope)
    heel = pos[problem.slot[f"{STANCE}_heel"]]
    com_height = float(problem.kin.center_of_mass(q[None])[0, 1] - heel[1])
    return StaticBalance(zmp_margin_m=float(s), zmp_offset_m=float(offset), posture=q, at_limit=at_limit,
                         friction_needed=float(abs(ft) / fn) if fn > 0 else float("inf"),
                         friction_available=friction_use * friction, normal_force_bw=float(fn / weight),
                         normal_force_min_bw=min_normal_force, trunk_lean_rad=trunk_lean, legs_incline_rad=legs,
                         zmp_reach_m=problem.reach(tries + [q]) if reach else None,
                         foot_length_m=problem.foot_length, com_height_m=com_height)


def scenario_balance(scenario, options=None, body: Body | None = None, reach: bool = False) -> StaticBalance:
    """``static_balance`` of a scenario with its formulation's margins (``options`` or the scenario's)."""
    if options is None:
        options = options_from(scenario.formulation)
    return static_balance(body or scenario.body(), scenario.slope, scenario.loads, scenario.friction,
                          options.zmp_margin, options.friction_use, options.min_normal_force, reach=reach)


def _bisect(feasible, lo: float, hi: float, tol: float) -> float:
    """Largest value in [lo, hi] for which ``feasible`` holds, given that it holds at lo."""
    if feasible(hi):
        return hi
    while hi - lo > tol:
        mid = 0.5 * (lo + hi)
        if feasible(mid):
            lo = mid
        else:
            hi = mid
    return lo


def load_limit(scenario, options=None, max_factor: float = 10.0) -> tuple[float, StaticBalance]:
    """Largest factor on the scenario's loads that statics allows, and the balance at that factor.

    Returns ``(0.0, balance at no load)`` when even the unloaded body does not balance.
    """
    if options is None:
        options = options_from(scenario.formulation)
    body = scenario.body()

    def balance(factor):
        return scenario_balance(replace(scenario, loads=_loads_scaled(scenario.loads, factor)), options, body)

    if not scenario.loads or not balance(0.0).feasible:
        return 0.0, balance(0.0)
    factor = _bisect(lambda f: balance(f).feasible, 0.0, max_factor, LIMIT_TOLERANCE)
    return factor, balance(factor)


def reach_load_limit(scenario, options=None, max_factor: float = 10.0) -> tuple[float, StaticBalance]:
    """Largest factor on the loads for which a standing posture can still move the ZMP over the whole foot.

    Past it the gait must make up the gap (``StaticBalance.reach_gaps``) with the body's acceleration at
    every hand-over of the support; it is below ``load_limit``, and a motion may well converge past it.
    """
    if options is None:
        options = options_from(scenario.formulation)
    body = scenario.body()

    def balance(factor):
        return scenario_balance(replace(scenario, loads=_loads_scaled(scenario.loads, factor)), options, body,
                                reach=True)

    def reaches(factor):
        b = balance(factor)
        return b.feasible and max(b.reach_gaps()) <= 0.0

    if not scenario.loads or not reaches(0.0):
        return 0.0, balance(0.0)
    factor = _bisect(reaches, 0.0, max_factor, LIMIT_TOLERANCE)
    return factor, balance(factor)


def slope_limit(scenario, options=None, direction: float = 1.0, steepest: float = 1.2) -> tuple[float, StaticBalance]:
    """Steepest slope [rad] (uphill for ``direction`` +1, downhill for -1) that statics allows, with its balance."""
    if options is None:
        options = options_from(scenario.formulation)
    body = scenario.body()

    def balance(slope):
        return scenario_balance(replace(scenario, slope=slope), options, body)

    if not balance(0.0).feasible:
        return 0.0, balance(0.0)
    angle = _bisect(lambda a: balance(direction * a).feasible, 0.0, steepest, LIMIT_TOLERANCE)
    return direction * angle, balance(direction * angle)
