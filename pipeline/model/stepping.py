"""Stepping pattern control (paper Eq. 11-13, Table 2; docs/method.md#stages).

A stage type names the foot points on the ground; its trailing and leading
points bound the base of support ``xi_m = x(eta_T) <= x_ZMP <= xi_M = x(eta_L)``.
The pattern (a sequence of stage types) is scenario data.

Beside the paper's four types (``LDS``, ``LSS``, ``RDS``, ``RSS``) there are two
standing stages, ``LST`` and ``RST``: both feet flat on the ground, the left
(right) one ahead, the base of support from the rear heel to the front toe.
A person stands so before the first step and after the last: a pattern may
start with one (the rear foot then lifts off flat, ``LST -> LSS``) and end
with one (``RSS -> LST``: the swing foot lands flat; ``LDS -> LST``: the
leading foot's toe and the trailing foot's heel come down), or pause on one.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np

from pipeline.errors import InputError

#: stage type -> (points on the ground, trailing point, leading point); LH = left heel etc.
STAGES = {
    "LDS": (("LH", "RT"), "RT", "LH"),
    "LSS": (("LH", "LT"), "LH", "LT"),
    "RDS": (("LT", "RH"), "LT", "RH"),
    "RSS": (("RH", "RT"), "RH", "RT"),
    "LST": (("LH", "LT", "RH", "RT"), "RH", "LT"),
    "RST": (("LH", "LT", "RH", "RT"), "LH", "RT"),
}
FOOT_POINTS = ("LH", "LT", "RH", "RT")
FOOT_OF = {"LH": "l", "LT": "l", "RH": "r", "RT": "r", "LB": "l", "RB": "r"}
#: The foot points of a body with toes: heel, ball (under the metatarsal heads) and toe tip of each foot.
ROLL_FOOT_POINTS = ("LH", "LB", "LT", "RH", "RB", "RT")
#: With toes, each stage type of the pattern is one or two parts: (part, points on the ground, trailing point,
#: leading point).  A single support rolls over the foot: flat (heel and ball down, the support from heel to
#: ball), then heel-off (the rear foot pitched up about the ball, the toes flat: ball and tip down, the support
#: from ball to tip).  In a double support the trailing foot stands on its forefoot (ball and tip), the leading
#: one on its heel; standing, both feet stand on heel and ball.
ROLL_STAGES = {
    "LDS": (("", ("LH", "RB", "RT"), "RB", "LH"),),
    "LSS": (("flat", ("LH", "LB"), "LH", "LB"), ("heel-off", ("LB", "LT"), "LB", "LT")),
    "RDS": (("", ("LB", "LT", "RH"), "LB", "RH"),),
    "RSS": (("flat", ("RH", "RB"), "RH", "RB"), ("heel-off", ("RB", "RT"), "RB", "RT")),
    "LST": (("", ("LH", "LB", "RH", "RB"), "RH", "LB"),),
    "RST": (("", ("LH", "LB", "RH", "RB"), "LH", "RB"),),
}

#: A part of a rolling single support lasts from ``PART_SHARE[0]`` of the shortest single support to
#: ``PART_SHARE[1]`` of the longest the scenario allows (``Stage.duration_bounds``); the two parts together
#: keep the single support's own bounds (``pipeline.formulation.boundary.SingleSupportDurations``).
PART_SHARE = (0.2, 0.8)
#: The template's share of a single support on the flat foot: the heel rises at about half of it (Perry and
#: Burnfield, Gait Analysis, 2010: heel rise at the start of terminal stance, 31 % of the cycle, single
#: support from 12 to 50 %).
FLAT_SHARE = 0.5


@dataclass(frozen=True)
class Stage:
    """One stage of the pattern.

    Attributes
    ----------
    index : int
        Position in the pattern.
    kind : str
        ``LDS``, ``LSS``, ``RDS``, ``RSS``, ``LST`` or ``RST``.
    contact : tuple of str
        Foot points on the ground (``Psi_C``, Eq. 11).
    free : tuple of str
        Foot points off the ground (``Psi_F``, Eq. 20).
    trailing, leading : str
        ``eta_T`` and ``eta_L`` (Eq. 12).
    no_slip : tuple of str
        Points whose x velocity is constrained to zero (Eq. 19).  When a
        foot is flat (heel and toe down) only its heel is listed: with both
        heights zero the toe's x velocity equals the heel's, so a second
        constraint would be exactly redundant.
    """

    index: int
    kind: str
    contact: tuple[str, ...]
    free: tuple[str, ...]
    trailing: str
    leading: str
    no_slip: tuple[str, ...]
    #: with toes, the part of its pattern stage (``flat``, ``heel-off``; "" for a stage of one part)
    part: str = ""
    #: the position of its stage type in the pattern (``index`` when every stage type is one stage)
    pattern_index: int = -1

    @property
    def support(self) -> str:
        """``"DS"`` (double support), ``"SS"`` (single support) or ``"ST"`` (standing on both flat feet)."""
        return self.kind[1:]

    @property
    def name(self) -> str:
        """The stage type, with its part when it is one (``LSS`` or ``LSS/heel-off``)."""
        return f"{self.kind}/{self.part}" if self.part else self.kind

    def duration_bounds(self, bounds: dict) -> tuple[float, float]:
        """Shortest and longest duration [s] of this stage under the scenario's bounds per support kind
        (``PART_SHARE`` of them for a part of a single support)."""
        lo, hi = bounds[self.support]
        return (PART_SHARE[0] * lo, PART_SHARE[1] * hi) if self.part else (lo, hi)


def hands_over(stage_list) -> list[bool]:
    """Per stage change ``j -> j + 1``: whether the two supports share a single point, the leading point of
    ``j`` being the trailing point of ``j + 1`` (every change of the paper's pattern: the ZMP passes over that
    point), rather than overlap over a stretch (a change into or out of a standing stage)."""
    return [a.leading == b.trailing for a, b in zip(stage_list[:-1], stage_list[1:], strict=True)]


def support_points(stage_list, stage_of, foot_points: dict[str, str]) -> tuple[list[str], list[str]]:
    """Body point names of the trailing and leading support point at each sample.

    ``stage_list`` from ``stages``, ``stage_of`` the stage index of each
    sample, ``foot_points`` the body's LH/LT/RH/RT -> point-name map.
    """
    trailing = [foot_points[stage_list[j].trailing] for j in stage_of]
    leading = [foot_points[stage_list[j].leading] for j in stage_of]
    return trailing, leading


def stages(pattern: tuple[str, ...] | list[str], roll: bool = False) -> tuple[Stage, ...]:
    """The stages of a stepping pattern (immutable, built once per pattern: the replay asks at every step).

    ``roll``: a body with toes rolling over its feet (``ROLL_STAGES``: a single support in two parts, the
    forefoot of the trailing foot in a double support).
    """
    return _roll_stages(tuple(pattern)) if roll else _stages(tuple(pattern))


def _no_slip(contact: tuple[str, ...]) -> tuple[str, ...]:
    """The points of ``contact`` whose x velocity is constrained: the rearmost point down of each foot.  With
    both of a foot's points at zero height, a second point's x velocity equals the first's (on one rigid
    segment, or, heel-off, on the toes flat about the ball): a second row would be exactly redundant."""
    order = {p: k for k, p in enumerate(ROLL_FOOT_POINTS)}
    out = {}
    for p in sorted(contact, key=order.get):
        out.setdefault(FOOT_OF[p], p)
    return tuple(p for p in contact if p in out.values())


@functools.lru_cache(maxsize=64)
def _roll_stages(pattern: tuple[str, ...]) -> tuple[Stage, ...]:
    out = []
    for i, kind in enumerate(pattern):
        for part, contact, trailing, leading in ROLL_STAGES[kind]:
            free = tuple(p for p in ROLL_FOOT_POINTS if p not in contact)
            out.append(Stage(len(out), kind, contact, free, trailing, leading, _no_slip(contact), part, i))
    return tuple(out)


@functools.lru_cache(maxsize=64)
def _stages(pattern: tuple[str, ...]) -> tuple[Stage, ...]:
    out = []
    for i, kind in enumerate(pattern):
        contact, trailing, leading = STAGES[kind]
        free = tuple(p for p in FOOT_POINTS if p not in contact)
        out.append(Stage(i, kind, contact, free, trailing, leading, _no_slip(contact), "", i))
    return tuple(out)


@dataclass(frozen=True)
class Footstep:
    """One placement of a foot: the consecutive stages in which any of its points is down.

    ``first``/``last`` are stage indices (inclusive); ``order`` is its rank in
    the sequence of placements along the path (0 = the hindmost).
    """

    foot: str
    first: int
    last: int
    order: int


def footsteps(stage_list) -> tuple[Footstep, ...]:
    """Foot placements implied by a stage list (``stages``; the placements' stage indices are its own), ordered
    along the direction of travel.

    Placements are ranked by the stage in which they begin; two placements
    already down in the first stage are ranked by the first stage's trailing
    and leading points (the trailing point's foot is behind).
    """
    sts = tuple(stage_list)
    spans = []
    for foot in ("l", "r"):
        down = [any(FOOT_OF[p] == foot for p in st.contact) for st in sts]
        j = 0
        while j < len(sts):
            if down[j]:
                k = j
                while k + 1 < len(sts) and down[k + 1]:
                    k += 1
                spans.append((foot, j, k))
                j = k + 1
            else:
                j += 1
    first_trailing_foot = FOOT_OF[sts[0].trailing]

    def rank(item):
        foot, first, _ = item
        return (first, 0 if (first == 0 and foot == first_trailing_foot) else 1)

    ordered = sorted(spans, key=rank)
    return tuple(Footstep(f, a, b, i) for i, (f, a, b) in enumerate(ordered))


def require_forward(source: str, stage_list, rows: np.ndarray, rhs: np.ndarray) -> None:
    """Refuse boundary targets that ask a walking pattern to step backward or in place (``InputError``).

    ``rows`` (k, 2) and ``rhs`` (k,): the targets' equations ``rows @ (origin, step) = rhs`` in the origin and
    common step length [m] of the pattern's footsteps (``pipeline.template.feet.FootPlan``).  Where they fix both (rank
    2) and the pattern has a double support, whose leading heel lies ahead of the trailing toe only when each
    foot lands ahead of the other, a step of 0 or less cannot be walked.  Targets that leave the step free (an
    end target alone) or a pattern of standing stages only (the feet side by side) are not judged.
    """
    rows, rhs = np.asarray(rows, float).reshape(-1, 2), np.asarray(rhs, float)
    if not any(st.support == "DS" for st in stage_list) or np.linalg.matrix_rank(rows) < 2:
        return
    step = float(np.linalg.lstsq(rows, rhs, rcond=None)[0][1])
    if step <= 0.0:
        raise InputError(source, "boundary", f"the targets ask for steps of {step:.2f} m, backward or in place; "
                         "the pattern's double supports need each foot to land ahead of the other: the end targets "
                         "must lie ahead (+x) of the start's")


#: The mirror of each stage type (left and right swapped).
MIRROR_STAGE = {"LDS": "RDS", "RDS": "LDS", "LSS": "RSS", "RSS": "LSS", "LST": "RST", "RST": "LST"}


def periodic(pattern) -> bool:
    """Whether a pattern can be one period of a gait: its last stage is its first or that stage's mirror."""
    return len(pattern) > 1 and pattern[-1] in (pattern[0], MIRROR_STAGE[pattern[0]])


def mirror_name(name: str) -> str:
    """The point or coordinate on the other side of the body (``l_toe`` <-> ``r_toe``, ``l_hip`` <-> ``r_hip``);
    one on the midline is its own."""
    swap = {"l_": "r_", "r_": "l_"}
    return swap[name[:2]] + name[2:] if name[:2] in swap else name


def steady_mirrors(pattern) -> bool:
    """Whether steady ends swap left and right: the pattern ends in the mirror of its first stage, so the end
    state is the start state mirrored (``TaskStates``)."""
    return pattern[-1] != pattern[0]
