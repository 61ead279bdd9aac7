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
from pipeline.schema import Reader, read_yaml

#: Standard gravity [m/s^2].
STANDARD_GRAVITY = 9.81

#: The generalized coordinates of SPEC section 2, in order.
COORDINATES = (
    "pelvis_x", "pelvis_y", "r_hip", "r_knee", "r_ankle", "l_hip", "l_knee", "l_ankle",
    "trunk", "r_shoulder", "r_elbow", "l_shoulder", "l_elbow",
)
#: The root (unactuated) coordinates; the rest are actuated joints.
ROOT_COORDINATES = ("pelvis_x", "pelvis_y", "trunk")
COORDINATE_KINDS = ("slide_x", "slide_y", "hinge")
ROOT_POINT = "hip"

#: Human range accepted for scenario body parameters.
MASS_RANGE_KG = (20.0, 250.0)
HEIGHT_RANGE_M = (1.0, 2.5)
#: Accepted range of a joint's strength in the body model [N m/kg].
STRENGTH_RANGE_NMKG = (0.01, 20.0)


@dataclass(frozen=True)
class Segment:
    """One rigid segment with its point mass.

    Attributes
    ----------
    name : str
        Body name (SPEC section 2), also the MJCF body name.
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
    unbounded), shape (13,), in SPEC order.  ``point_names`` lists every named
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

    @property
    def masses(self) -> np.ndarray:
        """Segment point masses [kg], shape (n_segments,), in segment order."""
        return np.array([seg.mass for seg in self.segments])

    @property
    def actuated(self) -> tuple[str, ...]:
        return tuple(c for c in self.coordinates if c not in ROOT_COORDINATES)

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

    coords, kinds, lower, upper, strength = _parse_coordinates(r, top["coordinates"])
    segments, owner = _parse_segments(r, top["segments"], coords, kinds, m, h)

    feet = r.mapping(top["foot_points"], "foot_points", {"LH", "LT", "RH", "RT"}, {"LH", "LT", "RH", "RT"})
    foot_points = {}
    for key, point in feet.items():
        foot_points[key] = r.string(point, f"foot_points.{key}", sorted(owner))

    mujoco = _parse_mujoco(r, top["mujoco"])

    total = sum(seg.mass for seg in segments)
    if abs(total - m) > 1e-6 * m:
        raise r.fail("segments", f"mass fractions must add up to 1, they add up to {total / m:.6f}")
    return Body(name=name, source=source, mass=m, height=h, coordinates=coords, kinds=kinds,
                lower=lower, upper=upper, segments=segments, point_owner=owner,
                foot_points=foot_points, mujoco=mujoco, strength_per_kg=strength)


def _parse_coordinates(r: Reader, items: object):
    items = r.sequence(items, "coordinates")
    names, kinds, lower, upper = [], [], [], []
    strength: dict[str, float] = {}
    for i, item in enumerate(items):
        f = f"coordinates[{i}]"
        entry = r.mapping(item, f, {"name", "kind", "limits", "strength"}, {"name", "kind", "limits"})
        names.append(r.string(entry["name"], f"{f}.name"))
        if "strength" in entry:
            if names[-1] in ROOT_COORDINATES:
                raise r.fail(f"{f}.strength", f"only actuated joints have a strength, not {names[-1]}")
            strength[names[-1]] = r.number(entry["strength"], f"{f}.strength", *STRENGTH_RANGE_NMKG)
        kinds.append(r.string(entry["kind"], f"{f}.kind", list(COORDINATE_KINDS)))
        lim = r.sequence(entry["limits"], f"{f}.limits", length=2)
        lo = -np.inf if lim[0] is None else r.number(lim[0], f"{f}.limits[0]")
        hi = np.inf if lim[1] is None else r.number(lim[1], f"{f}.limits[1]")
        if lo >= hi:
            raise r.fail(f"{f}.limits", f"expected lower < upper, got [{lo:g}, {hi:g}]")
        lower.append(lo)
        upper.append(hi)
    if tuple(names) != COORDINATES:
        raise r.fail("coordinates", f"expected the coordinates {', '.join(COORDINATES)} in this order")
    expected_kinds = ["slide_x", "slide_y"] + ["hinge"] * (len(COORDINATES) - 2)
    if kinds != expected_kinds:
        raise r.fail("coordinates", "expected pelvis_x: slide_x, pelvis_y: slide_y, every other: hinge")
    return tuple(names), tuple(kinds), np.array(lower), np.array(upper), strength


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
        pts = r.mapping(s["points"], f"{f}.points", set(s["points"]) if isinstance(s["points"], dict) else set())
        points = {}
        for pname, xy in pts.items():
            if pname in owner:
                raise r.fail(f"{f}.points.{pname}", "point name already used")
            points[pname] = np.array(r.vector2(xy, f"{f}.points.{pname}")) * height
            owner[pname] = name
        com = _parse_com(r, s, f, points, height)
        segments.append(Segment(name=name, parent=parent, joint=joint, origin=origin,
                                mass=frac * mass, points=points, com=com))
    missing = [c for c in hinges if c not in used_joints]
    if missing:
        raise r.fail("segments", f"no segment is rotated by {', '.join(missing)}")
    return tuple(segments), owner


def _parse_com(r: Reader, s: dict, f: str, points: dict, height: float) -> np.ndarray:
    if "com" in s:
        if "com_fraction" in s or "distal" in s:
            raise r.fail(f"{f}.com", "give either com or distal + com_fraction, not both")
        return np.array(r.vector2(s["com"], f"{f}.com")) * height
    if "com_fraction" not in s or "distal" not in s:
        raise r.fail(f"{f}.com", "missing: give com, or distal + com_fraction")
    distal = r.string(s["distal"], f"{f}.distal", sorted(points))
    frac = r.number(s["com_fraction"], f"{f}.com_fraction", 0.0, 1.0)
    return frac * points[distal]


#: MuJoCo settings of a body model: key -> number of values (1 = a scalar).
MUJOCO_KEYS = {"point_inertia": 1, "contact_radius": 1, "contact_solref": 2, "contact_solimp": 5,
               "segment_radius": 1, "timestep": 1, "servo_kp": 1, "servo_kv": 1}
#: Optional MuJoCo settings and the values a body model that omits them gets (those of ``human13``): the friction
#: cone (``pyramidal`` or ``elliptic``) and the ratio of frictional to normal constraint impedance.  MuJoCo's soft
#: friction lets a stance foot creep below the friction limit; its defaults (pyramidal, 1) let a 70 kg body pushing
#: 500 N slide 11 mm in the replay (limit 10 mm) at |F_t|/F_n 0.94 of 1.0, elliptic at 10 kept it to 7 mm and lowered
#: every heavy push's slip by 10-40 %, the other figures unchanged (README, "The MuJoCo model").
MUJOCO_OPTIONAL = {"friction_cone": "elliptic", "impratio": 10.0}
FRICTION_CONES = ("pyramidal", "elliptic")


def _parse_mujoco(r: Reader, doc: object) -> dict:
    mj = r.mapping(doc, "mujoco", set(MUJOCO_KEYS) | set(MUJOCO_OPTIONAL), set(MUJOCO_KEYS))
    out: dict[str, object] = {
        "friction_cone": r.string(mj.get("friction_cone", MUJOCO_OPTIONAL["friction_cone"]), "mujoco.friction_cone",
                                  FRICTION_CONES),
        "impratio": r.number(mj.get("impratio", MUJOCO_OPTIONAL["impratio"]), "mujoco.impratio", 1.0)}
    for key, count in MUJOCO_KEYS.items():
        f = f"mujoco.{key}"
        if count == 1:
            out[key] = r.number(mj[key], f, 0.0, low_open=True)
        else:
            items = r.sequence(mj[key], f, length=count)
            out[key] = tuple(r.number(v, f"{f}[{i}]") for i, v in enumerate(items))
    return out
