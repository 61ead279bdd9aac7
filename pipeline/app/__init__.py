"""The command line's library: the calls behind ``gaitzmp run`` and ``gaitzmp sweep`` (may import the physics)."""
