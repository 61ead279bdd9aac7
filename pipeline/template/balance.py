"""How the template leans and where its centre of mass goes (step 3 of ``pipeline.template.guess``): the
whole body inclined until the static ZMP with the loads and the slope lies mid-support on average, then the
centre of mass moved so that the linear-inverted-pendulum ZMP follows a reference through each stage's
support and the foot point two stages share.

``Balance`` is a part of ``Template``: it reads the template's poses, feet and ZMP model and sets its
``lean`` and centre-of-mass path.
"""

from __future__ import annotations

import numpy as np
from scipy.linalg import solve_banded
from scipy.optimize import brentq

from pipeline.model.stepping import hands_over

#: Template parameters (how they were chosen: docs/decisions.md#initial-guess).
HIP_AHEAD_MAX = 0.75           # the lean moves the hip at most this fraction of the leg length (less
                               # half a step) ahead of or behind a stance ankle; the trunk leans
                               # further on its own
TRUNK_LEAN_RATIO = 1.25        # the trunk leans this many times the legs' incline (whole-body lean)
LEGS_INCLINE_CAP = 0.9         # the legs incline at most this fraction of the ankle's dorsiflexion
                               # limit from the ground normal (a flat stance foot); beyond, the trunk
                               # leans further on its own


class Balance:
    """The lean and the centre-of-mass path of the template (``Template``'s part that decides them)."""

    def legs_incline(self) -> float:
        """Incline of the stance legs from the ground normal [rad], forward positive, for the lean.

        The whole body leans, the trunk ``TRUNK_LEAN_RATIO`` times as much as
        the legs; a flat stance foot lets the legs incline only as far as the
        ankle dorsiflects (``LEGS_INCLINE_CAP`` of its limit), the trunk then
        leans further on its own.  Uphill and on the level the legs' share is
        measured from the ground normal, as the trunk's is from the plumb line:
        the static balance then leans the body forward of the plumb line
        uphill, as people lean.  Downhill it is measured from the
        plumb line (the legs tilted back from the normal by the slope): people
        walk down near vertical or slightly back (Leroux et al. 2002; McIntosh
        et al. 2006), braking with their knees, where the ground-normal frame
        would lean the template's trunk back by about the slope's angle (-12 deg
        at -0.2 rad; docs/decisions.md#initial-guess).
        """
        body = self.body
        dorsiflexion = min(body.upper[body.coordinate_index(f"{side}_ankle")] for side in "rl")
        cap = LEGS_INCLINE_CAP * dorsiflexion if np.isfinite(dorsiflexion) else np.inf
        downhill = min(self.scenario.slope, 0.0)
        return float(min(self.lean / TRUNK_LEAN_RATIO + downhill, cap))

    def _lean_offset(self) -> float:
        """How far the lean puts the hip ahead of the walking line [m] (capped, see HIP_AHEAD_MAX)."""
        cap = max(0.0, HIP_AHEAD_MAX * self.leg - 0.5 * abs(self.step))
        key = (self.lean, self.step)
        if key not in self._offset_cache:
            self._offset_cache[key] = min(max(float(self.leg * np.sin(self.legs_incline())), -cap), cap)
        return self._offset_cache[key]

    def _static(self, times: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Static ZMP [m], CoM [m] and pelvis x [m] of the template poses at ``times``."""
        q = self.poses(times)
        zero = np.zeros_like(q)
        zmp = self.zmp_model.evaluate(q, zero, zero).x
        com = self.kin.center_of_mass(q)
        return zmp, com, q[:, self.body.coordinate_index("pelvis_x")]

    def _balance(self) -> None:
        """Lean the whole body so the mean static ZMP is mid-support; then the LIPM pelvis path."""
        self._path = None
        mids = 0.5 * (self.times[:-1] + self.times[1:])
        centres = np.array([self.support_centre(t) for t in mids])

        def offset(lean):
            self.lean = lean
            return float(np.mean(self._static(mids)[0] - centres))

        grid = np.linspace(-0.5, 1.3, 19)
        values = np.array([offset(g) for g in grid])
        i = int(np.argmin(np.abs(values)))
        lean = grid[i]
        for j in (i - 1, i):
            if 0 <= j < len(grid) - 1 and np.sign(values[j]) != np.sign(values[j + 1]):
                lean = brentq(offset, grid[j], grid[j + 1], xtol=1e-6)
                break
        self.lean = float(lean)
        self._path = self._lipm_path()

    def _zmp_reference(self, t: np.ndarray) -> np.ndarray:
        """Piecewise-linear ZMP reference [m]: mid-support at the ends, at stage changes the middle of where the
        two supports overlap (the one point they share, in the paper's pattern)."""
        feet = self.body.foot_points
        knots = [self.support_centre(0.0)]
        for j, single in enumerate(hands_over(self.stages)):
            t_j = self.times[j + 1]
            a, b = self.stages[j], self.stages[j + 1]
            if single:
                knots.append(self.foot_point(feet[a.leading], t_j)[0])
                continue
            lo = max(self.foot_point(feet[a.trailing], t_j)[0], self.foot_point(feet[b.trailing], t_j)[0])
            hi = min(self.foot_point(feet[a.leading], t_j)[0], self.foot_point(feet[b.leading], t_j)[0])
            knots.append(0.5 * (lo + hi))
        knots.append(self.support_centre(self.times[-1]))
        return np.interp(t, self.times, knots)

    def _lipm_path(self) -> tuple[np.ndarray, np.ndarray]:
        """Pelvis x on a grid from ``c - (h/g) c'' = p - delta`` with both end speeds the reference's mean speed."""
        n = max(int(self.times[-1] / 0.01), 20)
        t = np.linspace(0.0, self.times[-1], n + 1)
        dt = t[1] - t[0]
        zmp, com, pelvis = self._static(t)
        height = float(np.mean(com[:, 1]))                # the same poses' CoM height
        g = float(-self.zmp_model.gravity[1])
        delta = zmp - com[:, 0]                      # static ZMP relative to the CoM
        p = self._zmp_reference(t) - delta
        speed = (p[-1] - p[0]) / t[-1]
        a = height / g / dt ** 2
        bands = np.zeros((3, n + 1))                 # the tridiagonal system, as scipy.linalg.solve_banded's rows
        bands[0, 2:], bands[1, 1:n], bands[2, :n - 1] = -a, 1 + 2 * a, -a
        rhs = p.copy()
        bands[1, 0], bands[0, 1], rhs[0] = -1.0 / dt, 1.0 / dt, speed
        bands[2, n - 1], bands[1, n], rhs[n] = -1.0 / dt, 1.0 / dt, speed
        c = solve_banded((1, 1), bands, rhs)
        return t, c - (com[:, 0] - pelvis)
