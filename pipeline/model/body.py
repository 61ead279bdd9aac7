"""The planar human linkage, read from a YAML body model and scaled to a mass and height.

The model file (``models/human13.yaml``) is the only source of body data: the
segments' tree, mass fractions, point coordinates (fractions of height), the
joint limits and the MuJoCo settings.  See that file for the conventions.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path

import numpy as np

from pipeline.errors import InputError
from pipeline.model.settings import parse_mujoco, ranged_number
from pipeline.schema import Reader, describe, printable, read_yaml

#: Standard gravity [m/s^2].
STANDARD_GRAVITY = 9.81

#: The generalized coordinates, in order (docs/method.md#linkage).
COORDINATES = (
    "pelvis_x", "pelvis_y", "r_hip", "r_knee", "r_ankle", "l_hip", "l_knee", "l_ankle",
    "trunk", "r_shoulder", "r_elbow", "l_shoulder", "l_elbow",
)
#: The ranges a passive joint's stiffness [N m/rad] and damping [N m s/rad] may take: 0 (free) up to far above
#: the 25 N m/rad and 2 N m s/rad of a human MTP joint (Falisse et al. 2022).
PASSIVE_STIFFNESS_RANGE = (0.0, 1000.0)
PASSIVE_DAMPING_RANGE = (0.0, 100.0)
#: The metatarsophalangeal hinges of a body with toes, after ``COORDINATES`` (positive: the toes dorsiflexed,
#: raised relative to the foot).
TOE_COORDINATES = ("r_mtp", "l_mtp")
#: The root (unactuated) coordinates; the rest are actuated joints.
ROOT_COORDINATES = ("pelvis_x", "pelvis_y", "trunk")
COORDINATE_KINDS = ("slide_x", "slide_y", "hinge")
ROOT_POINT = "hip"
#: The coordinate that rotates the floating base (the first segment).
BASE_JOINT = "trunk"

#: Human range accepted for scenario body parameters.
MASS_RANGE_KG = (20.0, 250.0)
HEIGHT_RANGE_M = (1.0, 2.5)
#: Accepted range of a joint's strength in the body model [N m/kg].
STRENGTH_RANGE_NMKG = (0.01, 20.0)
#: Largest magnitude of a coordinate limit: a hinge's beyond one full turn either way [rad] and a slide's beyond
#: a kilometre [m] mean nothing a body can do (a limit of 1e300 is a typo for null, unbounded).
MAX_HINGE_LIMIT_RAD = 2.0 * np.pi
MAX_SLIDE_LIMIT_M = 1000.0
#: Largest magnitude of a point coordinate, and the shortest distance of a segment's point from its origin and
#: from the segment's other points, as fractions of body height: no limb is longer than the body, and a point
#: (a knee, a toe) closer than 1 % of the height (1.75 cm; human13's closest, ankle to heel, are 4.9 %) makes a
#: segment of no length, whose angle the geometry (the initial guess's limb lengths, MuJoCo's capsules) cannot use.
MAX_POINT_COORDINATE_H = 1.0
MIN_POINT_DISTANCE_H = 0.01
#: What ``foot_points`` must be: the code names a foot's contact points ``<side>_heel`` and ``<side>_toe``
#: (pipeline.model.limbs, pipeline.model.stepping's ``FOOT_OF``, pipeline.results.tables.step_lengths, the initial
#: guess), each
#: foot's on the segment its ankle rotates.
FOOT_POINT_NAMES = {"LH": "l_heel", "LT": "l_toe", "RH": "r_heel", "RT": "r_toe"}
FOOT_JOINTS = {"l": "l_ankle", "r": "r_ankle"}
#: A body with toes (``TOE_COORDINATES``) also names the point under each foot's metatarsal heads, on the sole of
#: the rear foot; its toe point is then the toe tip, on the toe segment the MTP hinge rotates.
BALL_POINT_NAMES = {"LB": "l_ball", "RB": "r_ball"}
TOE_JOINTS = {"l": "l_mtp", "r": "r_mtp"}


@dataclass(frozen=True)
class Segment:
    """One rigid segment with its point mass.

    Attributes
    ----------
    name : str
        Body name (docs/models.md#names), also the MJCF body name.
    parent : str or None
        Parent segment; None for the floating base.
    joint : str
        Coordinate whose angle rotates this segment relative to its parent [rad].
    origin : str
        Named point where the segment attaches to its parent.
    mass : float
        Point mass [kg].
    points : dict of str to ndarray, shape (2,)
        Named points in the neutral frame relative to ``origin`` [m].
    com : ndarray, shape (2,)
        Centre of mass in the same frame [m].
    """

    name: str
    parent: str | None
    joint: str
    origin: str
    mass: float
    points: dict[str, np.ndarray]
    com: np.ndarray


@dataclass(frozen=True)
class Body:
    """A linkage scaled to ``mass`` [kg] and ``height`` [m]; immutable.

    ``lower``/``upper`` are the coordinate limits (``-inf``/``inf`` when
    unbounded), shape (13,), in the order of ``COORDINATES``.  ``point_names`` lists every named
    point, the root point ``hip`` first.
    """

    name: str
    source: str
    mass: float
    height: float
    coordinates: tuple[str, ...]
    kinds: tuple[str, ...]
    lower: np.ndarray
    upper: np.ndarray
    segments: tuple[Segment, ...]
    point_owner: dict[str, str]
    foot_points: dict[str, str]
    mujoco: dict[str, object] = field(default_factory=dict)
    #: maximal voluntary torque of each actuated joint that has one [N m per kg of body mass]
    strength_per_kg: dict[str, float] = field(default_factory=dict)
    #: the passive joints (no actuator: their torque is ``-stiffness q - damping qd``): name ->
    #: (stiffness [N m/rad], damping [N m s/rad])
    passive: dict[str, tuple[float, float]] = field(default_factory=dict)

    @property
    def weight(self) -> float:
        """Body weight ``m g`` [N] (standard gravity; on a slope its magnitude is the same)."""
        return self.mass * STANDARD_GRAVITY

    @property
    def point_names(self) -> tuple[str, ...]:
        return tuple(self.point_owner)

    def reach_from_root(self, point: str) -> float:
        """Length [m] of the chain of segment vectors from the root point (``hip``) to ``point``.

        No configuration puts the point farther from the hip than this.
        """
        if not self.point_owner.get(point):              # the root point itself
            return 0.0
        seg = self.segment(self.point_owner[point])
        total = float(np.linalg.norm(self.local_point(point)))
        while seg.parent is not None:
            total += float(np.linalg.norm(self.local_point(seg.origin)))
            seg = self.segment(seg.parent)
        return total

    def max_height(self, point: str) -> float:
        """Upper bound [m] of a point's height above the ground with a foot point on it.

        The hip is at most one leg (the longest hip-to-foot-point chain) above
        the ground, and the point at most ``reach_from_root`` from the hip.
        """
        leg = max(self.reach_from_root(p) for p in self.foot_points.values())
        return leg + self.reach_from_root(point)

    @property
    def n_coordinates(self) -> int:
        return len(self.coordinates)

    def coordinate_index(self, name: str) -> int:
        return self.coordinates.index(name)

    def segment(self, name: str) -> Segment:
        for seg in self.segments:
            if seg.name == name:
                return seg
        raise KeyError(name)

    def owning_segment(self, point: str) -> str:
        """Name of the segment a named point belongs to (the root point belongs to the base segment)."""
        return self.point_owner.get(point) or next(s.name for s in self.segments if s.parent is None)

    def local_point(self, point: str) -> np.ndarray:
        """Coordinates of a named point in its owning segment's neutral frame [m]."""
        if point == ROOT_POINT:
            return np.zeros(2)
        return self.segment(self.point_owner[point]).points[point]

    def foot_local(self, point: str) -> np.ndarray:
        """Coordinates of a foot point in its (rear) foot's neutral frame [m]: ``local_point`` for a point of the
        foot itself, and for a point of the toes (the toe tip of a body with toes) its place with the toes
        straight, the toes' origin (the ball) added."""
        seg = self.segment(self.point_owner[point])
        if seg.joint in TOE_COORDINATES:
            return self.local_point(seg.origin) + self.local_point(point)
        return self.local_point(point)

    @property
    def foot_keys(self) -> tuple[str, ...]:
        """The stepping pattern's foot points of this body, ``foot_points``' keys (``LH``, ``LT``, ``RH``,
        ``RT``, and ``LB``, ``RB`` with toes): the order of every per-foot-point array."""
        return tuple(self.foot_points)

    @property
    def masses(self) -> np.ndarray:
        """Segment point masses [kg], shape (n_segments,), in segment order."""
        return np.array([seg.mass for seg in self.segments])

    @property
    def toes(self) -> bool:
        """Whether each foot has a toe segment on a metatarsophalangeal hinge (``TOE_COORDINATES``)."""
        return all(c in self.coordinates for c in TOE_COORDINATES)

    @property
    def actuated(self) -> tuple[str, ...]:
        """The joints an actuator drives: every coordinate but the root's and the passive joints."""
        return tuple(c for c in self.coordinates if c not in ROOT_COORDINATES and c not in self.passive)

    @property
    def actuated_index(self) -> list[int]:
        """Coordinate indices of the actuated joints, in ``actuated`` order."""
        return [self.coordinate_index(c) for c in self.actuated]

    def strength(self) -> np.ndarray:
        """Maximal torque of each actuated joint [N m], in ``actuated`` order (scaled with the body's mass).

        Raises InputError naming the model file and the first joint without a ``strength``.
        """
        missing = [c for c in self.actuated if c not in self.strength_per_kg]
        if missing:
            i = self.coordinates.index(missing[0])
            raise InputError(self.source, f"coordinates[{i}].strength",
                             f"expected {missing[0]}'s maximal torque in N m/kg (the effort cost and the "
                             "strength limit need it; formulation.effort_weight: 0 and strength_limit: 0 do without)")
        return self.mass * np.array([self.strength_per_kg[c] for c in self.actuated])


def model_path(model: str) -> Path:
    """Resolve a body model name (``human13``) or a path to a YAML file."""
    candidate = Path(model)
    if candidate.suffix in (".yaml", ".yml") or candidate.exists():
        return candidate
    return Path(str(resources.files("models").joinpath(f"{model}.yaml")))


def load_body(model: str = "human13", mass: float | None = None, height: float | None = None) -> Body:
    """Read a body model file and scale it.

    Parameters
    ----------
    model : str
        Built-in model name or path to a model YAML file.
    mass : float, optional
        Body mass [kg]; the model's default when None.
    height : float, optional
        Body height [m]; the model's default when None.
    """
    path = model_path(model)
    if not path.exists():
        raise InputError(str(path), "", f"no body model '{model}' (expected a built-in name or a YAML file)")
    doc = read_yaml(path)
    return parse_body(doc, str(path), mass, height)


def parse_body(doc: object, source: str, mass: float | None = None, height: float | None = None) -> Body:
    """Build a Body from a parsed model document (see ``models/human13.yaml``)."""
    r = Reader(source)
    top = r.mapping(doc, "", {"name", "defaults", "coordinates", "segments", "foot_points", "mujoco"},
                    {"name", "defaults", "coordinates", "segments", "foot_points", "mujoco"})
    name = r.string(top["name"], "name")
    defaults = r.mapping(top["defaults"], "defaults", {"mass", "height"}, {"mass", "height"})
    m = r.number(defaults["mass"], "defaults.mass", *MASS_RANGE_KG) if mass is None else mass
    h = r.number(defaults["height"], "defaults.height", *HEIGHT_RANGE_M) if height is None else height

    coords, kinds, lower, upper, strength, passive = _parse_coordinates(r, top["coordinates"])
    segments, owner = _parse_segments(r, top["segments"], coords, kinds, m, h)

    foot_points = _parse_foot_points(r, top["foot_points"], segments, owner, coords[-1] in TOE_COORDINATES)

    mujoco = parse_mujoco(r, top["mujoco"])

    total = sum(seg.mass for seg in segments)
    if abs(total - m) > 1e-6 * m:
        raise r.fail("segments", f"mass fractions must add up to 1, they add up to {total / m:.6f}")
    body = Body(name=name, source=source, mass=m, height=h, coordinates=coords, kinds=kinds,
                lower=lower, upper=upper, segments=segments, point_owner=owner,
                foot_points=foot_points, mujoco=mujoco, strength_per_kg=strength, passive=passive)
    _check_pelvis_height(r, body)
    return body


def _parse_coordinates(r: Reader, items: object):
    items = r.sequence(items, "coordinates")
    names, kinds, lower, upper = [], [], [], []
    strength: dict[str, float] = {}
    passive: dict[str, tuple[float, float]] = {}
    for i, item in enumerate(items):
        f = f"coordinates[{i}]"
        entry = r.mapping(item, f, {"name", "kind", "limits", "strength", "passive"}, {"name", "kind", "limits"})
        names.append(r.string(entry["name"], f"{f}.name"))
        if "passive" in entry:
            if names[-1] in ROOT_COORDINATES or "strength" in entry:
                raise r.fail(f"{f}.passive", f"a passive joint is an unactuated hinge without a strength, not "
                             f"{names[-1]}{' with one' if 'strength' in entry else ''}")
            spring = r.mapping(entry["passive"], f"{f}.passive", {"stiffness", "damping"}, {"stiffness", "damping"})
            passive[names[-1]] = (r.number(spring["stiffness"], f"{f}.passive.stiffness", *PASSIVE_STIFFNESS_RANGE),
                                  r.number(spring["damping"], f"{f}.passive.damping", *PASSIVE_DAMPING_RANGE))
        if "strength" in entry:
            if names[-1] in ROOT_COORDINATES:
                raise r.fail(f"{f}.strength", f"only actuated joints have a strength, not {names[-1]}")
            strength[names[-1]] = r.number(entry["strength"], f"{f}.strength", *STRENGTH_RANGE_NMKG)
        kinds.append(r.string(entry["kind"], f"{f}.kind", list(COORDINATE_KINDS)))
        lim = r.sequence(entry["limits"], f"{f}.limits", length=2)
        note = ("rad (at most one turn either way; null for unbounded)" if kinds[-1] == "hinge"
                else "m (null for unbounded)")
        bound = MAX_HINGE_LIMIT_RAD if kinds[-1] == "hinge" else MAX_SLIDE_LIMIT_M
        lo, hi = (side if lim[k] is None else ranged_number(r, lim[k], f"{f}.limits[{k}]", -bound, bound, note)
                  for k, side in ((0, -np.inf), (1, np.inf)))
        if lo >= hi:
            raise r.fail(f"{f}.limits", f"expected lower < upper, got [{lo:g}, {hi:g}]")
        lower.append(lo)
        upper.append(hi)
    if tuple(names) not in (COORDINATES, COORDINATES + TOE_COORDINATES):
        raise r.fail("coordinates", f"expected the coordinates {', '.join(COORDINATES)} in this order, then for "
                     f"a body with toes {', '.join(TOE_COORDINATES)}")
    expected_kinds = ["slide_x", "slide_y"] + ["hinge"] * (len(names) - 2)
    if kinds != expected_kinds:
        raise r.fail("coordinates", "expected pelvis_x: slide_x, pelvis_y: slide_y, every other: hinge")
    return tuple(names), tuple(kinds), np.array(lower), np.array(upper), strength, passive


def _parse_segments(r: Reader, items: object, coords, kinds, mass: float, height: float):
    items = r.sequence(items, "segments", min_length=1)
    keys = {"name", "parent", "joint", "origin", "mass_fraction", "points", "distal", "com_fraction", "com"}
    segments: list[Segment] = []
    owner: dict[str, str] = {ROOT_POINT: ""}
    hinges = [c for c, k in zip(coords, kinds, strict=True) if k == "hinge"]
    used_joints: set[str] = set()
    for i, item in enumerate(items):
        f = f"segments[{i}]"
        s = r.mapping(item, f, keys, {"name", "parent", "joint", "origin", "mass_fraction", "points"})
        name = r.string(s["name"], f"{f}.name")
        if any(seg.name == name for seg in segments):
            raise r.fail(f"{f}.name", f"duplicate segment '{name}'")
        known = [seg.name for seg in segments]
        if i == 0:
            if s["parent"] is not None:
                raise r.fail(f"{f}.parent", "the first segment is the floating base: expected null")
            parent = None
        else:
            parent = r.string(s["parent"], f"{f}.parent", known)
        joint = r.string(s["joint"], f"{f}.joint", hinges)
        if parent is None and joint != BASE_JOINT:
            raise r.fail(f"{f}.joint", f"the floating base is rotated by '{BASE_JOINT}' (the root hinge; "
                         f"{joint} is a joint between two segments), got '{joint}'")
        if joint in used_joints:
            raise r.fail(f"{f}.joint", f"coordinate '{joint}' already rotates another segment")
        used_joints.add(joint)
        origin = r.string(s["origin"], f"{f}.origin")
        if parent is None:
            if origin != ROOT_POINT:
                raise r.fail(f"{f}.origin", f"the floating base's origin must be '{ROOT_POINT}'")
        elif origin != ROOT_POINT and owner.get(origin) != parent:
            raise r.fail(f"{f}.origin", f"expected a point of the parent segment '{parent}', got '{origin}'")
        elif origin == ROOT_POINT and parent != segments[0].name:
            raise r.fail(f"{f}.origin", f"'{ROOT_POINT}' attaches only to the base segment")
        frac = r.number(s["mass_fraction"], f"{f}.mass_fraction", 0.0, 1.0, low_open=True)
        if isinstance(s["points"], dict):
            for pname in s["points"]:
                if not isinstance(pname, str) or not pname:
                    raise r.fail(f"{f}.points.{printable(pname)}", f"expected a point name (a non-empty string) "
                                 f"as key, got {describe(pname)}")
        pts = r.mapping(s["points"], f"{f}.points", set(s["points"]) if isinstance(s["points"], dict) else set())
        points = {}
        for pname, xy in pts.items():
            if pname in owner:
                raise r.fail(f"{f}.points.{pname}", "point name already used")
            local = np.array(_point(r, xy, f"{f}.points.{pname}"))
            _check_distinct(r, local, f"{f}.points.{pname}", origin,
                            {p: xy_h / height for p, xy_h in points.items()})
            points[pname] = local * height
            owner[pname] = name
        com = _parse_com(r, s, f, points, height)
        segments.append(Segment(name=name, parent=parent, joint=joint, origin=origin,
                                mass=frac * mass, points=points, com=com))
    missing = [c for c in hinges if c not in used_joints]
    if missing:
        raise r.fail("segments", f"no segment is rotated by {', '.join(missing)}")
    return tuple(segments), owner


def _point(r: Reader, xy: object, field: str) -> tuple[float, float]:
    """A point's coordinates (fractions of body height), each within ``MAX_POINT_COORDINATE_H``."""
    items = r.sequence(xy, field, length=2)
    return tuple(ranged_number(r, items[k], f"{field}[{k}]", -MAX_POINT_COORDINATE_H, MAX_POINT_COORDINATE_H,
                         "(a fraction of body height: no limb is longer than the body)") for k in (0, 1))


def _check_distinct(r: Reader, local: np.ndarray, field: str, origin: str, others: dict) -> None:
    """A segment's point must lie ``MIN_POINT_DISTANCE_H`` from its origin and from its other points."""
    for k, (other, xy) in enumerate({origin: np.zeros(2), **others}.items()):
        gap = float(np.linalg.norm(local - xy))
        if gap < MIN_POINT_DISTANCE_H:
            what = f"the segment's origin '{other}'" if k == 0 else f"the segment's point '{other}'"
            raise r.fail(field, f"expected a point at least {MIN_POINT_DISTANCE_H:g} H (fractions of body height) "
                         f"from {what}, got [{local[0]:g}, {local[1]:g}], {gap:g} H from it (a segment of no "
                         "length has no direction)")


def _parse_foot_points(r: Reader, doc: object, segments, owner: dict, toes: bool) -> dict[str, str]:
    """The contact points: ``FOOT_POINT_NAMES``, and for a body with toes ``BALL_POINT_NAMES`` too, distinct; each
    foot's heel (and ball) on the segment its ankle rotates, its toe there too or, with toes, on the segment its
    MTP hinge rotates (the toe tip); along the sole the heel, the ball and the toe in this order."""
    names = {**FOOT_POINT_NAMES, **(BALL_POINT_NAMES if toes else {})}
    feet = r.mapping(doc, "foot_points", set(names), set(names))
    out: dict[str, str] = {}
    for key in names:                            # LH, LT, RH, RT (, LB, RB)
        point = r.string(feet[key], f"foot_points.{key}", sorted(owner))
        twin = next((k for k, p in out.items() if p == point), None)
        if twin is not None:
            raise r.fail(f"foot_points.{key}", f"'{point}' is already foot_points.{twin}; expected "
                         f"{'six' if toes else 'four'} distinct points "
                         f"({', '.join(f'{k}: {p}' for k, p in names.items())})")
        out[key] = point
    for key, point in out.items():
        f = f"foot_points.{key}"
        side = key[0].lower()
        joint = TOE_JOINTS[side] if toes and key[1] == "T" else FOOT_JOINTS[side]
        foot = next(seg for seg in segments if seg.joint == joint)
        if owner.get(point) != foot.name:
            where = f"a point of segment '{owner[point]}'" if owner.get(point) else "the root point"
            raise r.fail(f, f"expected a point of the {'left' if side == 'l' else 'right'} "
                         f"{'toes' if joint in TOE_JOINTS.values() else 'foot'} (segment '{foot.name}', rotated by "
                         f"{joint}), got '{point}', {where}")
        if point != names[key]:
            raise r.fail(f, f"expected '{names[key]}' (the code names a foot's contact points <side>_heel, "
                         f"<side>_toe{' and <side>_ball' if toes else ''}), got '{point}'")
    if not toes:
        points = {p: xy for seg in segments for p, xy in seg.points.items()}
        for side in ("L", "R"):
            heel, toe = points[out[side + "H"]], points[out[side + "T"]]
            if toe[0] <= heel[0]:
                raise r.fail(f"foot_points.{side}T", f"expected the toe ahead of the heel (x forward: the support "
                             f"runs from heel to toe), got {out[side + 'T']} at x {toe[0]:g} m, {out[side + 'H']} "
                             f"at {heel[0]:g} m")
        return out
    neutral = _neutral_points(segments)
    for side in ("L", "R"):
        order = [side + "H", side + "B", side + "T"]
        xs = [neutral[out[k]][0] for k in order]
        if any(b <= a for a, b in zip(xs[:-1], xs[1:], strict=True)):
            raise r.fail(f"foot_points.{order[-1]}", f"expected {', then '.join(out[k] for k in order)} from back "
                         f"to front (x forward: the support runs from heel to toe), got x "
                         f"{', '.join(f'{x:g}' for x in xs)} m with every angle zero")
    return out


def _neutral_points(segments) -> dict[str, np.ndarray]:
    """Every named point's position with every angle zero, relative to the root [m]: a segment's points are
    given in its neutral frame relative to its origin, which is a point of its parent."""
    at: dict[str, np.ndarray] = {ROOT_POINT: np.zeros(2)}
    for seg in segments:                         # parents come first
        base = at[seg.origin]
        for name, xy in seg.points.items():
            at[name] = base + np.asarray(xy, float)
    return at


def _check_pelvis_height(r: Reader, body: Body) -> None:
    """``pelvis_y`` (the hip's height above the ground) must allow a height between 0 and the leg's length."""
    leg = max(body.reach_from_root(p) for p in body.foot_points.values())
    i = body.coordinate_index("pelvis_y")
    lower, upper = body.lower, body.upper
    if not (upper[i] > 0.0 and lower[i] < leg):
        raise r.fail(f"coordinates[{i}].limits", f"expected limits that admit a hip height above the ground (0) "
                     f"and below the farthest this body's foot points reach from the hip ({leg:.2f} m), e.g. "
                     f"[0.0, null]; got [{lower[i]:g}, {upper[i]:g}] m")


def _parse_com(r: Reader, s: dict, f: str, points: dict, height: float) -> np.ndarray:
    if "com" in s:
        if "com_fraction" in s or "distal" in s:
            raise r.fail(f"{f}.com", "give either com or distal + com_fraction, not both")
        return np.array(_point(r, s["com"], f"{f}.com")) * height
    if "com_fraction" not in s or "distal" not in s:
        raise r.fail(f"{f}.com", "missing: give com, or distal + com_fraction")
    distal = r.string(s["distal"], f"{f}.distal", sorted(points))
    frac = r.number(s["com_fraction"], f"{f}.com_fraction", 0.0, 1.0)
    return frac * points[distal]
