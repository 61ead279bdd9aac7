"""What a motion or a scenario says about itself, without solving: static balance (``statics``), the reach of
the boundary targets (``reach``) and the motion's realism figures against human norms (``realism``)."""
