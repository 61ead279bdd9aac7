"""The optimization problem of the paper (Eq. 8-21; docs/method.md): design vector, cost, constraints.

Modules, one concept each:

- ``options``: the formulation choices (scenario key ``formulation``);
- ``layout``: the design vector's layout, its sparsity and the samples (Eq. 8-9, 14);
- ``evaluation``: everything one design vector implies, shared by all terms;
- ``term``: the contract of a term (``Cost``, ``ResidualCost``, ``CoordinateResidualCost``, ``Constraint``) and the
  one ``REGISTRY``;
- ``catalog``: the built-in terms, listed and registered in one place;
- ``dense``: the motion on a dense time grid, where each constraint checks itself between the samples;
- ``costs``: stability (Eq. 15-16) and the regularizations;
- ``effort``: joint torques over strength, as a cost and an optional limit;
- ``support``: ZMP in the base of support (Eq. 18), normal force, friction;
- ``contact``: stance height (Eq. 20), no slip (Eq. 19), clearance;
- ``carry``: a carried object held clear of the trunk (optional);
- ``handle``: a force applied at a handle, held at its height (optional);
- ``boundary``: start/end positions (Eq. 21), total time, stage durations, end states;
- ``integral``: the paper's aggregated form of a constraint (Eq. 10);
- ``derivcheck``: analytical Jacobians against central differences;
- ``problem``: the NLP of one scenario, built from the registry.

Every term computes its value and its Jacobian with respect to ``x`` from one
shared ``Evaluation`` and states its bounds ``lower <= g(x) <= upper``;
constants live in the bounds.
"""

from pipeline.formulation.boundary import Boundary, SingleSupportDurations, StageDurations, TaskStates, TotalTime
from pipeline.formulation.carry import TrunkClearance
from pipeline.formulation.catalog import BUILT_IN, formulation_keys
from pipeline.formulation.contact import Clearance, NoSlip, StanceHeight
from pipeline.formulation.costs import ComAccelerationCost, PostureCost, SmoothnessCost, StabilityCost
from pipeline.formulation.effort import EffortCost, StrengthLimit
from pipeline.formulation.evaluation import DegenerateStages, Evaluation
from pipeline.formulation.handle import HandleGrip
from pipeline.formulation.integral import Integral
from pipeline.formulation.layout import Layout, Samples, samples_per_stage
from pipeline.formulation.options import CONSTRAINT_FORMS, Options, options_from
from pipeline.formulation.passive import PassiveTorque
from pipeline.formulation.problem import BOUNDS_TOLERANCE, Problem
from pipeline.formulation.support import MARGIN_RAMP, Friction, NormalForce, ZMPSupport
from pipeline.formulation.term import (
    PHASES,
    REGISTRY,
    Constraint,
    CoordinateResidualCost,
    Cost,
    NonFiniteError,
    ResidualCost,
    Term,
    TermValue,
    register,
    terms,
    time_integral,
    unregister,
)

__all__ = ["Boundary", "BOUNDS_TOLERANCE", "BUILT_IN", "Clearance", "ComAccelerationCost", "Constraint",
           "CONSTRAINT_FORMS", "CoordinateResidualCost", "Cost", "DegenerateStages", "EffortCost", "Evaluation",
           "formulation_keys", "Friction", "HandleGrip", "Integral", "Layout", "MARGIN_RAMP", "NonFiniteError",
           "NormalForce", "NoSlip", "Options", "options_from", "PassiveTorque", "PHASES", "PostureCost", "Problem",
           "register", "REGISTRY", "ResidualCost", "Samples", "samples_per_stage", "SingleSupportDurations",
           "SmoothnessCost", "StabilityCost", "StageDurations", "StanceHeight", "StrengthLimit", "TaskStates",
           "Term", "terms", "TermValue", "time_integral", "TotalTime", "TrunkClearance", "unregister", "ZMPSupport"]
