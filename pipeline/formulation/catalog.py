"""The built-in terms, listed in one place and registered here (``pipeline.formulation.term.register``).

A term module only defines its classes; importing this one puts them in
``REGISTRY``, and ``Problem`` imports it, so every problem, the scenario
schema (weight options), the derivative tests and the result files see the
same list.  A term of one's own is one class and one ``register(cls)`` line.
"""

from __future__ import annotations

from pipeline.formulation.boundary import Boundary, SingleSupportDurations, StageDurations, TaskStates, TotalTime
from pipeline.formulation.carry import TrunkClearance
from pipeline.formulation.contact import Clearance, NoSlip, StanceHeight
from pipeline.formulation.costs import ComAccelerationCost, PostureCost, SmoothnessCost, StabilityCost
from pipeline.formulation.effort import EffortCost, StrengthLimit
from pipeline.formulation.handle import HandleGrip
from pipeline.formulation.options import OPTION_RANGES, WEIGHT_RANGE
from pipeline.formulation.passive import PassiveTorque
from pipeline.formulation.support import Friction, NormalForce, ZMPSupport
from pipeline.formulation.term import register, terms

#: The costs (Eq. 15-16 and the regularizations) and the constraints (Eq. 18-21 and their companions).
BUILT_IN = (StabilityCost, SmoothnessCost, ComAccelerationCost, EffortCost, PostureCost,
            ZMPSupport, NormalForce, Friction, StanceHeight, NoSlip, Clearance, Boundary, StrengthLimit,
            TotalTime, StageDurations, TrunkClearance, HandleGrip, TaskStates, PassiveTorque,
            SingleSupportDurations)

for _cls in BUILT_IN:
    register(_cls)


def formulation_keys() -> dict:
    """Every ``formulation`` key a scenario may set, with its type and range (the options and every cost weight)."""
    return {**OPTION_RANGES, **{cls.weight_option: WEIGHT_RANGE for cls in terms("cost")}}
