"""Where the template's feet go (steps 1 and 2 of ``pipeline.template.guess``): the footsteps along the
stepping pattern with a common step length and origin fitted to the boundary targets, each stance foot
rolled heel to toe, each swinging foot on a smooth arc; and the walking line through the supports.

``FootPlan`` is a part of ``Template``: it reads the template's scenario, body, geometry, stages and times
and sets its ``origin`` and ``step``.
"""

from __future__ import annotations

import bisect

import numpy as np

from pipeline.model.limbs import foot_motion, rot, smoothsteps
from pipeline.model.stepping import FOOT_OF, require_forward

#: Template parameters (how they were chosen: docs/decisions.md#initial-guess).
LANDING_FOOT_ANGLE = 0.20      # toe up at heel strike [rad]
PUSHOFF_FOOT_ANGLE = -0.50     # heel up at toe-off [rad]: 29 deg; a person's foot stands about 65 deg to the floor
                               # there (Winter's angles); steeper bends the stance knee past 10 deg (docs/decisions.md)
ROLL_PUSHOFF_ANGLE = -0.60    # heel up at toe-off on a foot with toes [rad]: 34 deg, the toes flat, the MTP as
                               # much dorsiflexed (people: about 35-50 deg at toe-off; docs/decisions.md)
TOES_RELAX = 0.3               # the lifted toes straighten over this fraction of the swing
SWING_CLEARANCE = 0.05         # ankle lift at mid-swing above the straight path [m]
NOMINAL_STEP = 0.30            # step length prior [fraction of body height]
REACH_FRACTION = 0.6           # hand target this fraction of the arm's length ahead of the shoulder
HANDS = ("r_hand", "l_hand")


class FootPlan:
    """The feet of the template (``Template``'s part that decides where they go)."""

    def _stage(self, t: float) -> int:
        return min(max(bisect.bisect_right(self._time_list, t) - 1, 0), len(self.stages) - 1)

    def _stages(self, t: np.ndarray) -> np.ndarray:
        """``_stage`` of each of the times ``t``."""
        return np.clip(np.searchsorted(self.times, t, side="right") - 1, 0, len(self.stages) - 1)

    def _heel(self, order: int) -> float:
        return self.origin + self.step * order

    def _ball(self, order: int) -> float:
        """x of the ball of the placement ``order`` (a foot with toes) on the ground [m]."""
        return self._heel(order) + self.geo.ball[0] - self.geo.heel[0]

    def foot(self, side: str, t: float) -> tuple[np.ndarray, float]:
        """Ankle position [m] and foot angle [rad] of foot ``side`` ('l' or 'r') at time ``t``."""
        key = (side, float(t), self.origin, self.step)
        if key not in self._foot_cache:
            ankle, phi = self.feet(side, np.array([float(t)]))
            self._foot_cache[key] = ankle[0], float(phi[0])
        return self._foot_cache[key]

    def feet(self, side: str, t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """``foot`` at each of the times ``t`` (n,): ankle positions (n, 2) [m] and foot angles (n,) [rad]."""
        t = np.asarray(t, float)
        j = self._stages(t)
        u = (t - self.times[j]) / self.durations[j]
        ankle, phi = np.empty((len(t), 2)), np.empty(len(t))
        for stage in np.unique(j):
            m = j == stage
            ankle[m], phi[m] = foot_motion(self._foot_plan(side, int(stage)), t[m], u[m], self.geo,
                                           LANDING_FOOT_ANGLE, PUSHOFF_FOOT_ANGLE, SWING_CLEARANCE)
        return ankle, phi

    def _foot_plan(self, side: str, j: int) -> tuple:
        """What foot ``side`` does in stage ``j``, with the constants of ``feet``: ``("flat", ankle)``,
        ``("heel", heel point)``, ``("toe", toe point)`` (rolling about it), ``("rock", toe point)`` (heel
        up and down again), on a foot with toes ``("ball", ...)`` (``limbs.foot_motion``), or ``("swing", lift
        ankle, land ankle, lift time, land time, lift angle, land angle)`` (cached per stage and foot placement)."""
        key = (side, j, self.origin, self.step)
        if key in self._plan_cache:
            return self._plan_cache[key]
        mine = [s for s in self.steps if s.foot == side]
        here = [s for s in mine if s.first <= j <= s.last]
        rolls = self.scenario.rolls
        if here:
            heel_x = self._heel(here[0].order)
            down = self._down(side, j)
            if self._flat(side, j):
                plan = ("flat", np.array([heel_x, 0.0]) - self.geo.heel)
            elif down == {"H"}:
                plan = ("heel", np.array([heel_x, 0.0]))
            elif rolls:
                # on the forefoot: roll about the ball over the placement's run of forefoot stages
                first = last = j
                while first > here[0].first and self._forefoot(side, first - 1):
                    first -= 1
                while last < here[0].last and self._forefoot(side, last + 1):
                    last += 1
                rock = last < here[0].last
                ball = np.array([self._ball(here[0].order), 0.0])
                plan = ("ball", ball, self.times[first], self.times[last + 1], ROLL_PUSHOFF_ANGLE, rock)
            else:
                # the heel comes down again in the placement's next stage: raise it and lower it
                back = j < here[0].last and self._flat(side, j + 1)
                plan = ("rock" if back else "toe", np.array([heel_x + self.foot_len, 0.0]))
        else:
            before = [s for s in mine if s.last < j]
            after = [s for s in mine if s.first > j]
            order_before = before[-1].order if before else after[0].order - 2
            order_after = after[0].order if after else before[-1].order + 2
            t_lift = self.times[before[-1].last + 1] if before else -self.durations[0]
            t_land = self.times[after[0].first] if after else self.times[-1] + self.durations[-1]
            pushoff = ROLL_PUSHOFF_ANGLE if rolls else PUSHOFF_FOOT_ANGLE
            lift_angle = 0.0 if before and self._flat(side, before[-1].last) else pushoff
            land_angle = 0.0 if after and self._flat(side, after[0].first) else LANDING_FOOT_ANGLE
            if rolls:                   # off the ball, the toes flat
                lift = (np.array([self._ball(order_before), 0.0])
                        - rot(lift_angle) @ self.geo.ball)
            else:
                lift = (np.array([self._heel(order_before) + self.foot_len, 0.0])
                        - rot(lift_angle) @ self.geo.toe)
            land = np.array([self._heel(order_after), 0.0]) - rot(land_angle) @ self.geo.heel
            plan = ("swing", lift, land, t_lift, t_land, lift_angle, land_angle)
        self._plan_cache[key] = plan
        return plan

    def _down(self, side: str, j: int) -> set[str]:
        """The points of foot ``side`` on the ground in stage ``j`` (``H``, ``B``, ``T``)."""
        return {p[1] for p in self.stages[j].contact if FOOT_OF[p] == side}

    def _forefoot(self, side: str, j: int) -> bool:
        """Whether foot ``side`` stands on its forefoot in stage ``j`` (ball down, heel up)."""
        down = self._down(side, j)
        return "B" in down and "H" not in down

    def _flat(self, side: str, j: int) -> bool:
        """Whether foot ``side`` stands flat in stage ``j``: heel and toe down (heel and ball, with toes)."""
        return self._down(side, j) >= ({"H", "B"} if self.scenario.rolls else {"H", "T"})

    def toes(self, side: str, t: np.ndarray) -> np.ndarray:
        """The MTP angle [rad] of foot ``side`` at the times ``t`` (n,): the toes flat on the ground while the foot
        rolls about its ball (``mtp = -phi``), straightening early in the swing that follows, else straight."""
        t = np.asarray(t, float)
        out = np.zeros(len(t))
        if not self.scenario.rolls:
            return out
        j = self._stages(t)
        for stage in np.unique(j):
            m = j == stage
            plan = self._foot_plan(side, int(stage))
            if plan[0] == "ball":
                _, phi = self.feet(side, t[m])
                out[m] = -phi
            elif plan[0] == "swing":
                _, _, t_lift, t_land, lift_angle, _ = plan[1:]
                v = np.clip((t[m] - t_lift) / (TOES_RELAX * (t_land - t_lift)), 0.0, 1.0)
                out[m] = -lift_angle * (1.0 - smoothsteps(v))
        return out

    def foot_point(self, point: str, t: float) -> np.ndarray:
        """Position of a foot point (``l_heel`` etc.) at time t [m]."""
        side, what = point.split("_")
        ankle, phi = self.foot(side, t)
        if what == "heel":
            return ankle + rot(phi) @ self.geo.heel
        if self.geo.ball is None:
            return ankle + rot(phi) @ self.geo.toe
        ball = ankle + rot(phi) @ self.geo.ball
        if what == "ball":
            return ball
        mtp = float(self.toes(side, np.array([float(t)]))[0])
        return ball + rot(phi + mtp) @ (self.geo.toe - self.geo.ball)

    def support_centre(self, t: float) -> float:
        st = self.stages[self._stage(t)]
        feet = self.body.foot_points
        return 0.5 * (self.foot_point(feet[st.trailing], t)[0] + self.foot_point(feet[st.leading], t)[0])

    def _pelvis_line(self) -> tuple[float, float]:
        """Constant-speed pelvis path through the stage-middle support centres: (x at 0 [m], speed [m/s])."""
        key = (self.origin, self.step)
        if key not in self._line_cache:
            self._line_cache[key] = self._fit_pelvis_line()
        return self._line_cache[key]

    def _fit_pelvis_line(self) -> tuple[float, float]:
        mids = 0.5 * (self.times[:-1] + self.times[1:])
        centres = np.array([self.support_centre(t) for t in mids])
        if len(mids) == 1:
            return float(centres[0]), 0.0
        speed, x0 = np.polyfit(mids, centres, 1)
        return float(x0), float(speed)

    def _place_feet(self) -> None:
        """Fit origin and step length to the boundary targets (weighted least squares)."""
        feet = set(self.body.foot_points.values())
        rows, rhs = [], []

        def affine(fun):
            keep = self.origin, self.step
            values = []
            for origin, step in ((0.0, 0.0), (1.0, 0.0), (0.0, 1.0)):
                self.origin, self.step = origin, step
                values.append(fun())
            self.origin, self.step = keep
            c = values[0]
            return values[1] - c, values[2] - c, c

        for bc in self.scenario.boundary:
            if bc.x is None:
                continue
            t = 0.0 if bc.at == "start" else self.times[-1]
            if bc.point in feet:
                a, b, c = affine(lambda p=bc.point, t=t: self.foot_point(p, t)[0])
                weight = 1.0
            else:
                reach = REACH_FRACTION * (self.geo.upper_arm + self.geo.forearm)
                a, b, c = affine(lambda t=t: (lambda x0, v: x0 + v * t)(*self._pelvis_line()))
                c += reach if bc.point in HANDS else 0.0
                weight = 0.5
            rows.append(weight * np.array([a, b]))
            rhs.append(weight * (bc.x - c))
        require_forward(self.scenario.source, self.stages, rows, rhs)
        rows += [np.array([0.0, 0.05]), np.array([0.01, 0.0])]
        rhs += [0.05 * NOMINAL_STEP * self.body.height, 0.0]
        sol, *_ = np.linalg.lstsq(np.array(rows), np.array(rhs), rcond=None)
        self.origin, self.step = float(sol[0]), float(sol[1])
