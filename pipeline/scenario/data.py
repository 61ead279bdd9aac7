"""The resolved scenario: every default filled in, every value checked (``pipeline.scenario.reader`` makes it)."""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import cached_property

from pipeline.model.body import Body, load_body
from pipeline.model.stepping import Footstep, Stage, footsteps, stages
from pipeline.model.zmp import AppliedLoad, carried_objects


@dataclass(frozen=True)
class BoundaryCondition:
    """A named point's prescribed position at the start or end of the motion (Eq. 21) [m]."""

    point: str
    at: str
    x: float | None = None
    y: float | None = None


@dataclass(frozen=True)
class Scenario:
    """A fully resolved scenario (all defaults filled in)."""

    name: str
    source: str
    body_model: str
    mass: float
    height: float
    slope: float
    friction: float
    loads: tuple[AppliedLoad, ...] = ()
    pattern: tuple[str, ...] = ()
    duration_bounds: dict = field(default_factory=dict)
    total_time: float | None = None
    boundary: tuple[BoundaryCondition, ...] = ()
    boundary_states: tuple[str, str] = ("free", "free")
    samples_per_stage: int = 10
    optimizer: dict = field(default_factory=dict)
    formulation: dict = field(default_factory=dict)
    validation: dict = field(default_factory=dict)
    #: on a body with toes, whether each single support rolls over the foot (a flat part, then a heel-off
    #: part on the forefoot; ``stepping.ROLL_STAGES``); a rigid foot ignores it
    roll: bool = True

    def body(self) -> Body:
        """The body model scaled to this scenario's mass and height."""
        return load_body(self.body_model, self.mass, self.height)

    @cached_property
    def rolls(self) -> bool:
        """Whether the stages roll over the feet: ``roll`` on a body with toes."""
        return self.roll and self.body().toes

    @cached_property
    def stages(self) -> tuple[Stage, ...]:
        """The stages of the problem: one per pattern stage, or, when the feet roll (``rolls``), a single
        support's two parts (``stepping.stages``)."""
        return stages(self.pattern, roll=self.rolls)

    @cached_property
    def footsteps(self) -> tuple[Footstep, ...]:
        """The foot placements, their first and last stages indices into ``stages``."""
        return footsteps(self.stages)


def describe_loads(loads) -> str:
    """One line for people: forces as ``shoulder -250,+0 N``, objects as ``box 25.5 kg at r_hand+l_hand``."""
    parts = [f"{ld.point} {ld.force[0]:+g},{ld.force[1]:+g} N" + (f" {ld.moment:+g} N m" if ld.moment else "")
             + (f" on a handle {ld.handle:g} m high" if ld.handle is not None else "") for ld in loads if not ld.mass]
    parts += [f"{name} {sum(ld.mass for ld in shares):g} kg at {'+'.join(ld.point for ld in shares)}"
              for name, shares in carried_objects(loads).items()]
    return ", ".join(parts) or "none"
