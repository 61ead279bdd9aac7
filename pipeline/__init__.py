"""gaitzmp prediction pipeline: body model, kinematics, B-splines, modified ZMP."""

__version__ = "0.1.0"
